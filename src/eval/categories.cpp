#include "sceneflow/eval/categories.hpp"

#include "sceneflow/io/av2_categories.hpp"
#include "sceneflow/sim/world.hpp"

namespace sceneflow::eval {

std::string to_string(MetaClass c) {
  switch (c) {
    case MetaClass::kBackground: return "BACKGROUND";
    case MetaClass::kCar: return "CAR";
    case MetaClass::kOtherVehicles: return "OTHER_VEHICLES";
    case MetaClass::kPedestrian: return "PEDESTRIAN";
    case MetaClass::kWheeledVru: return "WHEELED_VRU";
  }
  return "?";
}

const std::vector<std::string>& av2_category_names() { return io::av2_category_names(); }

std::optional<MetaClass> av2_meta_class(std::int32_t category) {
  if (category == -1) return MetaClass::kBackground;
  const auto& names = av2_category_names();
  if (category < 0 || category >= static_cast<std::int32_t>(names.size())) return std::nullopt;
  const std::string& name = names[static_cast<std::size_t>(category)];
  if (name == "REGULAR_VEHICLE") return MetaClass::kCar;
  for (const char* n : {"BOX_TRUCK", "LARGE_VEHICLE", "RAILED_VEHICLE", "TRUCK", "TRUCK_CAB", "VEHICULAR_TRAILER",
                        "ARTICULATED_BUS", "BUS", "SCHOOL_BUS"}) {
    if (name == n) return MetaClass::kOtherVehicles;
  }
  for (const char* n : {"PEDESTRIAN", "STROLLER", "WHEELCHAIR", "OFFICIAL_SIGNALER"}) {
    if (name == n) return MetaClass::kPedestrian;
  }
  for (const char* n : {"BICYCLE", "BICYCLIST", "MOTORCYCLE", "MOTORCYCLIST", "WHEELED_DEVICE", "WHEELED_RIDER"}) {
    if (name == n) return MetaClass::kWheeledVru;
  }
  return std::nullopt;
}

std::optional<MetaClass> simulator_meta_class(std::int32_t semantic) {
  using sim::SemanticClass;
  switch (static_cast<SemanticClass>(semantic)) {
    case SemanticClass::kCar: return MetaClass::kCar;
    case SemanticClass::kVan: return MetaClass::kOtherVehicles;
    case SemanticClass::kCyclist: return MetaClass::kWheeledVru;
    case SemanticClass::kPedestrian: return MetaClass::kPedestrian;
    case SemanticClass::kFlyingObject: return std::nullopt;
    default: return MetaClass::kBackground;
  }
}

std::vector<std::int8_t> meta_classes(const core::FramePair& pair) {
  const auto n = static_cast<std::size_t>(pair.pos1.rows());
  const auto to_ints = [n](const std::vector<std::int32_t>& labels, auto&& map) {
    std::vector<std::int8_t> out(n);
    for (std::size_t i = 0; i < n; ++i) {
      const std::optional<MetaClass> c = map(labels[i]);
      out[i] = c ? static_cast<std::int8_t>(*c) : std::int8_t{-1};
    }
    return out;
  };
  if (const auto it = pair.labels.find("av2_category"); it != pair.labels.end() && it->second.size() == n) {
    return to_ints(it->second, av2_meta_class);
  }
  if (const auto it = pair.labels.find("class"); it != pair.labels.end() && it->second.size() == n) {
    return to_ints(it->second, simulator_meta_class);
  }
  return {};
}

}  // namespace sceneflow::eval
