#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "sceneflow/core/error.hpp"
#include "sceneflow/sim/dataset.hpp"
#include "sceneflow/sim/flying.hpp"
#include "sceneflow/sim/sensor_config.hpp"
#include "sceneflow/sim/world_config.hpp"

namespace sceneflow::sim {
namespace {

using nlohmann::json;

// The message of the ConfigError `f` throws, or "" if it throws none.
template <typename F>
std::string config_error(F&& f) {
  try {
    f();
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SimConfig, NegativeCountNamesTheKey) {
  EXPECT_EQ(config_error([] { WorldConfig::from_json(json{{"parked_cars", -2}}); }),
            "world.parked_cars: count must be >= 0, got -2");
  EXPECT_EQ(config_error([] { WorldConfig::from_json(json{{"moving_cars", json::array({-1, 4})}}); }),
            "world.moving_cars: count must be >= 0, got -1");
}

TEST(SimConfig, ZeroBeamsIsRejected) {
  EXPECT_EQ(config_error([] { SensorConfig::from_json(json{{"beams", 0}}); }), "sensor.beams: must be >= 1, got 0");
}

TEST(SimConfig, UnknownPresetsAreRejected) {
  EXPECT_EQ(config_error([] { lidar_preset("vlp16"); }),
            "sensor.preset: unknown LiDAR preset 'vlp16' (expected hdl64 or hdl32)");
  EXPECT_EQ(config_error([] { SensorConfig::from_json(json{{"preset", "os1"}}); }),
            "sensor.preset: unknown LiDAR preset 'os1' (expected hdl64 or hdl32)");
  EXPECT_EQ(config_error([] { parse_dataset_preset("waymo-like"); }),
            "preset: unknown dataset preset 'waymo-like' (expected kitti-like, nuscenes-like or flying)");
}

TEST(SimConfig, NonPositiveDtIsRejected) {
  DatasetSpec spec = DatasetSpec::defaults(DatasetPreset::kKittiLike);
  EXPECT_EQ(config_error([&] { spec.apply_json(json{{"dt", 0.0}}); }), "dt: must be in (0, 10] seconds, got 0");
  EXPECT_EQ(config_error([&] { spec.apply_json(json{{"dt", -0.05}}); }), "dt: must be in (0, 10] seconds, got -0.05");
}

TEST(SimConfig, UnknownAndMistypedKeysNameTheKey) {
  EXPECT_EQ(config_error([] { WorldConfig::from_json(json{{"poles_per_km", 3}}); }), "world.poles_per_km: unknown key");
  EXPECT_EQ(config_error([] { SensorConfig::from_json(json{{"beams", "many"}}); }),
            "sensor.beams: expected an integer, got string");
  EXPECT_EQ(config_error([] { WorldConfig::from_json(json{{"grade", json::array({0.1, -0.1})}}); }),
            "world.grade: lower bound 0.1 exceeds upper bound -0.1");
  DatasetSpec spec = DatasetSpec::defaults(DatasetPreset::kKittiLike);
  EXPECT_EQ(config_error([&] { spec.apply_json(json{{"world", {{"trees", 1.5}}}}); }),
            "world.trees: expected an integer, got 1.5");
  EXPECT_EQ(config_error([&] { spec.apply_json(json{{"val", 3}}); }),
            "val: kitti-like has a 'test' split, not 'val'");
  EXPECT_EQ(config_error([&] { spec.apply_json(json{{"sweeps", 3}}); }), "sweeps: only applies to nuscenes-like");
}

TEST(SimConfig, OtherBadValuesAreRejected) {
  EXPECT_NE(config_error([] { SensorConfig::from_json(json{{"azimuth_step_deg", 0}}); }), "");
  EXPECT_NE(config_error([] { SensorConfig::from_json(json{{"dropout", 1.5}}); }), "");
  EXPECT_NE(config_error([] { SensorConfig::from_json(json{{"max_range_m", -1}}); }), "");
  EXPECT_NE(config_error([] { SensorConfig::from_json(json{{"scan_order", "random"}}); }), "");
  EXPECT_NE(config_error([] { FlyingConfig::from_json(json{{"points", 0}}); }), "");
  EXPECT_NE(config_error([] { FlyingConfig::from_json(json{{"sampling", "lidar"}}); }), "");
  DatasetSpec nu = DatasetSpec::defaults(DatasetPreset::kNuscenesLike);
  EXPECT_EQ(config_error([&] { nu.apply_json(json{{"sweeps", 1}}); }),
            "sweeps: need 2 to 100000 sweeps per sequence, got 1");
  EXPECT_EQ(config_error([&] { nu.apply_json(json{{"train", -3}}); }), "train: count must be >= 0, got -3");
}

TEST(SimConfig, ScenesLongerThanTheWorldAreRejected) {
  DatasetSpec nu = DatasetSpec::defaults(DatasetPreset::kNuscenesLike);
  const std::string e = config_error([&] { nu.apply_json(json{{"sweeps", 2000}}); });
  EXPECT_EQ(e.rfind("sweeps: the ego vehicle would drive", 0), 0u) << e;
  EXPECT_NE(config_error([] { SensorConfig::from_json(json{{"beams", 1024}, {"azimuth_step_deg", 0.01}}); }), "");
}

TEST(SimConfig, ToJsonRoundTripsThroughFromJson) {
  WorldConfig w;
  w.parked_cars = {3, 9};
  w.grade = {-0.01, 0.02};
  EXPECT_EQ(WorldConfig::from_json(w.to_json()).to_json(), w.to_json());
  for (const char* preset : {"hdl64", "hdl32"}) {
    const SensorConfig s = lidar_preset(preset);
    EXPECT_EQ(SensorConfig::from_json(s.to_json()).to_json(), s.to_json());
    EXPECT_EQ(SensorConfig::from_json(s.to_json()).beam_elevations_deg(), s.beam_elevations_deg());
  }
  FlyingConfig f;
  f.points = 4096;
  EXPECT_EQ(FlyingConfig::from_json(f.to_json()).to_json(), f.to_json());
  for (DatasetPreset p : {DatasetPreset::kKittiLike, DatasetPreset::kNuscenesLike, DatasetPreset::kFlying}) {
    DatasetSpec a = DatasetSpec::defaults(p);
    a.seed = 77;
    DatasetSpec b = DatasetSpec::defaults(p);
    b.apply_json(a.to_json());
    EXPECT_EQ(b.to_json(), a.to_json());
  }
}

TEST(SimConfig, SensorPresetKeyStartsFromThatPreset) {
  const SensorConfig s = SensorConfig::from_json(json{{"preset", "hdl32"}, {"max_range_m", 60}});
  EXPECT_EQ(s.beam_count(), 32);
  EXPECT_DOUBLE_EQ(s.max_range_m, 60);
  // A uniform spread replaces a preset's measured elevations.
  const SensorConfig u = SensorConfig::from_json(json{{"preset", "hdl64"}, {"beams", 8}});
  EXPECT_EQ(u.beam_count(), 8);
}

TEST(SimConfig, PresetDefaultsFollowThePaper) {
  const DatasetSpec k = DatasetSpec::defaults(parse_dataset_preset("kitti-like"));
  EXPECT_EQ(k.train, 100);
  EXPECT_EQ(k.eval, 50);
  EXPECT_DOUBLE_EQ(k.dt, 0.1);
  EXPECT_EQ(k.sensor.name, "hdl64");
  EXPECT_EQ(k.eval_split(), "test");
  const DatasetSpec n = DatasetSpec::defaults(parse_dataset_preset("nuscenes-like"));
  EXPECT_EQ(n.train, 140);
  EXPECT_EQ(n.eval, 30);
  EXPECT_EQ(n.sweeps, 20);
  EXPECT_DOUBLE_EQ(n.dt, 0.05);
  EXPECT_EQ(n.sensor.name, "hdl32");
  EXPECT_EQ(n.eval_split(), "val");
}

TEST(SimConfig, ShippedConfigsListEveryKeyWithItsDefault) {
  for (const char* name : {"kitti-like", "nuscenes-like", "flying"}) {
    std::ifstream in(std::string(SCENEFLOW_CONFIG_DIR) + "/sim/" + name + ".json");
    ASSERT_TRUE(in) << name;
    const json shipped = json::parse(in);
    const DatasetSpec defaults = DatasetSpec::defaults(parse_dataset_preset(name));
    DatasetSpec loaded = defaults;
    loaded.apply_json(shipped);
    EXPECT_EQ(loaded.to_json(), defaults.to_json()) << name;
    EXPECT_EQ(shipped, defaults.to_json()) << name << ": regenerate configs/sim from DatasetSpec::defaults";
  }
}

}  // namespace
}  // namespace sceneflow::sim
