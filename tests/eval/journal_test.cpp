#include "sceneflow/eval/journal.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "sceneflow/core/error.hpp"

namespace sceneflow::eval {
namespace {

metrics::FlowErrorSums sums(std::int64_t count, double epe_sum, std::int64_t hits) {
  metrics::FlowErrorSums s;
  s.count = count;
  s.epe_sum = epe_sum;
  s.acc_strict = hits;
  s.acc_relaxed = hits + 1;
  s.outliers = count - hits - 1;
  return s;
}

// Sums with digits a decimal printout to 6 places would lose.
SceneResult scene(const std::string& name, double epe_sum, bool with_three_way) {
  SceneResult s;
  s.name = name;
  s.motion = MotionSource::kEgoResidual;
  s.all = sums(1000, epe_sum, 600);
  s.moving = sums(100, epe_sum / 3.0, 20);
  s.statics = sums(900, epe_sum * 2.0 / 3.0, 580);
  if (with_three_way) {
    ThreeWayResult t;
    t.full.foreground_dynamic = sums(40, 0.1 / 7.0, 10);
    t.full.background_static = sums(700, 1.0 / 3.0, 500);
    t.close.foreground_static = sums(30, 2.0 / 9.0, 5);
    s.three_way = t;
    s.moving_by_motion = {sums(10, 1.0 / 7.0, 2), metrics::FlowErrorSums{}, sums(50, epe_sum / 11.0, 5),
                          sums(30, 0.3, 3), sums(10, 2.0 / 3.0, 0)};
    BucketedSums b(BucketedOptions{}.edges().size());
    b.cells[1][0] = {7, 0.1 / 3.0, 0.01 / 7.0};
    b.cells[1][50] = {2, 1.0 / 9.0, 5.0 / 3.0};
    b.cells[3][4] = {1, epe_sum / 13.0, 0.17};
    b.three_way[1][1] = {2, 1.0 / 9.0, 5.0 / 3.0};
    s.bucketed = b;
  }
  return s;
}

bool same(const metrics::FlowErrorSums& a, const metrics::FlowErrorSums& b) {
  return a.count == b.count && a.epe_sum == b.epe_sum && a.acc_strict == b.acc_strict &&
         a.acc_relaxed == b.acc_relaxed && a.outliers == b.outliers;
}

bool same(const ThreeWaySums& a, const ThreeWaySums& b) {
  return same(a.foreground_dynamic, b.foreground_dynamic) && same(a.foreground_static, b.foreground_static) &&
         same(a.background_static, b.background_static) && same(a.background_dynamic, b.background_dynamic);
}

bool same(const BucketCell& a, const BucketCell& b) {
  return a.count == b.count && a.error_sum == b.error_sum && a.speed_sum == b.speed_sum;
}

bool same(const BucketedSums& a, const BucketedSums& b) {
  for (std::size_t c = 0; c < kMetaClassCount; ++c) {
    if (a.cells[c].size() != b.cells[c].size()) return false;
    for (std::size_t k = 0; k < a.cells[c].size(); ++k) {
      if (!same(a.cells[c][k], b.cells[c][k])) return false;
    }
    if (!same(a.three_way[c][0], b.three_way[c][0]) || !same(a.three_way[c][1], b.three_way[c][1])) return false;
  }
  return true;
}

bool same(const EgoMotionCheck& a, const EgoMotionCheck& b) {
  if (a.poor != b.poor || a.error != b.error || a.fit.has_value() != b.fit.has_value()) return false;
  return !a.fit || (a.fit->inlier_share == b.fit->inlier_share && a.fit->rmse == b.fit->rmse &&
                    a.fit->constraint == b.fit->constraint && a.fit->weakest == b.fit->weakest &&
                    a.fit->source_points == b.fit->source_points);
}

bool same(const SceneResult& a, const SceneResult& b) {
  if (a.ego.has_value() != b.ego.has_value() || (a.ego && !same(*a.ego, *b.ego))) return false;
  if (a.bucketed.has_value() != b.bucketed.has_value() || (a.bucketed && !same(*a.bucketed, *b.bucketed))) {
    return false;
  }
  if (a.name != b.name || a.motion != b.motion || !same(a.all, b.all) || !same(a.moving, b.moving) ||
      !same(a.statics, b.statics) || a.three_way.has_value() != b.three_way.has_value() ||
      a.moving_by_motion.size() != b.moving_by_motion.size()) {
    return false;
  }
  for (std::size_t k = 0; k < a.moving_by_motion.size(); ++k) {
    if (!same(a.moving_by_motion[k], b.moving_by_motion[k])) return false;
  }
  return !a.three_way || (same(a.three_way->full, b.three_way->full) && same(a.three_way->close, b.three_way->close));
}

JournalRecord record(const std::string& file, double epe_sum) {
  return {file, {scene(file, epe_sum, true), scene(file, epe_sum * 0.5, false)}, {0.25, 1.0 / 3.0}};
}

nlohmann::json header() { return {{"files", {"a.npz", "b.npz", "c.npz"}}, {"methods", {"zero flow", "ICP rigid"}}}; }

std::string temp_path(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/sceneflow_journal_" + name;
  std::filesystem::remove(path);
  return path;
}

std::string contents(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(EvalJournal, EgoMotionChecksRoundTripExactly) {
  SceneResult s = scene("000007.npz", 1.0, false);
  registration::RegistrationFit fit;
  fit.inlier_share = 0.123456789012345;
  fit.rmse = 0.0871;
  fit.constraint = Eigen::Vector3d(0.3, 0.6, 0.1);
  fit.weakest = 0.0999;
  fit.source_points = 12345;
  s.ego = EgoMotionCheck{fit, true, 1.25};
  EXPECT_TRUE(same(scene_from_json(nlohmann::json::parse(scene_to_json(s).dump())), s));
  s.ego = EgoMotionCheck{std::nullopt, false, std::nullopt};  // poses: no fit, no error
  EXPECT_TRUE(same(scene_from_json(nlohmann::json::parse(scene_to_json(s).dump())), s));
  nlohmann::json broken = scene_to_json(s);
  broken["ego_motion"].erase("poor");
  EXPECT_THROW(scene_from_json(broken), core::Error);
}

TEST(EvalJournal, SceneRecordsRoundTripExactly) {
  for (bool three_way : {true, false}) {
    const SceneResult s = scene("000123.npz", 123.456789012345678, three_way);
    EXPECT_TRUE(same(scene_from_json(nlohmann::json::parse(scene_to_json(s).dump())), s));
  }
}

TEST(EvalJournal, RefusesImpossibleSums) {
  nlohmann::json j = scene_to_json(scene("x", 1.0, false));
  j["all"][2] = 5000;  // more ACC hits than points
  EXPECT_THROW(scene_from_json(j), core::Error);
  j = scene_to_json(scene("x", 1.0, false));
  j["moving"] = "many";
  EXPECT_THROW(scene_from_json(j), core::Error);
  j = scene_to_json(scene("x", 1.0, false));
  j["motion"] = "telepathy";
  EXPECT_THROW(scene_from_json(j), core::Error);
  j = scene_to_json(scene("x", 1.0, true));
  j["moving_by_motion"].erase(0);  // bins other than this version's
  EXPECT_THROW(scene_from_json(j), core::Error);
  j = scene_to_json(scene("x", 1.0, true));
  j["bucketed"][1].erase(0);  // speed buckets other than this version's
  EXPECT_THROW(scene_from_json(j), core::Error);
  j = scene_to_json(scene("x", 1.0, true));
  j["bucketed"][1][0][0] = -3;  // a negative count
  EXPECT_THROW(scene_from_json(j), core::Error);
}

TEST(EvalJournal, ReopenedJournalHoldsTheRecordsInOrder) {
  const std::string path = temp_path("reopen.jsonl");
  {
    EvalJournal journal(path, header());
    EXPECT_TRUE(journal.records().empty());
    journal.append(record("a.npz", 10.0 / 3.0));
    journal.append(record("b.npz", 20.0 / 7.0));
  }
  const EvalJournal again(path, header());
  ASSERT_EQ(again.records().size(), 2u);
  const JournalRecord expected = record("b.npz", 20.0 / 7.0);
  const JournalRecord& got = again.records()[1];
  EXPECT_EQ(got.file, "b.npz");
  ASSERT_EQ(got.scenes.size(), 2u);
  EXPECT_TRUE(same(got.scenes[0], expected.scenes[0]));
  EXPECT_TRUE(same(got.scenes[1], expected.scenes[1]));
  EXPECT_EQ(got.seconds, expected.seconds);
}

TEST(EvalJournal, RefusesAJournalOfAnotherRun) {
  const std::string path = temp_path("other.jsonl");
  { EvalJournal journal(path, header()); }
  nlohmann::json other = header();
  other["methods"].push_back("NSFP");
  try {
    EvalJournal journal(path, other);
    FAIL() << "a journal of other methods was continued";
  } catch (const core::FileError& e) {
    EXPECT_EQ(e.path(), path);
    EXPECT_NE(std::string(e.what()).find("other pairs, methods or options"), std::string::npos) << e.what();
  }
}

TEST(EvalJournal, DropsARecordTornByAKillAndAppendsAfterTheLastWholeOne) {
  const std::string path = temp_path("torn.jsonl");
  {
    EvalJournal journal(path, header());
    journal.append(record("a.npz", 1.0));
  }
  const std::string whole = contents(path);
  {
    std::ofstream out(path, std::ios::app | std::ios::binary);
    out << R"({"file":"b.npz","scores":[{"scene":{"name")";  // the kill came mid-line
  }
  {
    EvalJournal journal(path, header());
    ASSERT_EQ(journal.records().size(), 1u);
    EXPECT_EQ(contents(path), whole);  // the torn tail is gone
    journal.append(record("b.npz", 2.0));
  }
  const EvalJournal again(path, header());
  ASSERT_EQ(again.records().size(), 2u);
  EXPECT_EQ(again.records()[1].file, "b.npz");
}

TEST(EvalJournal, ADamagedRecordInTheMiddleIsAnErrorNamingItsLine) {
  const std::string path = temp_path("damaged.jsonl");
  {
    EvalJournal journal(path, header());
    journal.append(record("a.npz", 1.0));
  }
  {
    std::ofstream out(path, std::ios::app | std::ios::binary);
    out << "{\"file\":\"b.npz\",\"scores\":[]}\n";  // whole JSON, but no scores
  }
  for (const char* text : {"", "not json\n"}) {
    if (*text != '\0') {
      std::ofstream out(path, std::ios::trunc | std::ios::binary);
      out << text;
    }
    try {
      EvalJournal journal(path, header());
      FAIL() << "a damaged journal was read";
    } catch (const core::FileError& e) {
      EXPECT_EQ(e.path(), path);
      EXPECT_NE(std::string(e.what()).find("line"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace sceneflow::eval
