#include "sceneflow/train/batch.hpp"

#include <ATen/ATen.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <set>

#include "sceneflow/train/batch_loader.hpp"
#include "train_fixtures.hpp"

namespace sceneflow::train {
namespace {

core::FramePair numbered_pair(std::int64_t n1, std::int64_t n2) {
  // Point i of frame 1 is (i, 0, 0) and of frame 2 (i, 1, 0): indices can be read back from coordinates.
  core::FramePair pair;
  pair.pos1 = core::Points::Zero(n1, 3);
  pair.pos2 = core::Points::Zero(n2, 3);
  for (std::int64_t i = 0; i < n1; ++i) pair.pos1(i, 0) = static_cast<float>(i);
  for (std::int64_t i = 0; i < n2; ++i) pair.pos2.row(i) << static_cast<float>(i), 1.f, 0.f;
  return pair;
}

DataConfig window_config(std::int64_t n, WindowStart start = WindowStart::kRandom) {
  DataConfig d;
  d.num_points = n;
  d.sampling = PointSampling::kWindow;
  d.window_start = start;
  return d;
}

TEST(PrepareExample, WindowIsTheSameConsecutiveRangeInBothFramesCentredOnFrameOne) {
  const core::FramePair pair = numbered_pair(100, 90);
  const float mean_x = 49.5f;  // mean of 0..99
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    std::mt19937_64 rng(seed);
    const Example e = prepare_example(pair, window_config(16), false, rng);
    const float start = e.pos1(0, 0) + mean_x;
    EXPECT_GE(start, 0.f);
    EXPECT_LE(start, 90.f - 16.f);  // window within the shorter frame
    for (int i = 0; i < 16; ++i) {
      EXPECT_FLOAT_EQ(e.pos1(i, 0) + mean_x, start + static_cast<float>(i));
      EXPECT_FLOAT_EQ(e.pos2(i, 0) + mean_x, start + static_cast<float>(i));
      EXPECT_FLOAT_EQ(e.pos2(i, 1), 1.f);
    }
  }
}

// A cloud with no symmetry, and a flow, to check the similarity against.
Example asymmetric_example() {
  Example e;
  e.pos1 = core::Points(5, 3);
  e.pos1 << 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 2.f, 0.f, 0.f, 0.f, 3.f, 1.f, 1.f, 1.f;
  e.pos2 = e.pos1.array() + 0.5f;
  e.flow = core::Points(5, 3);
  *e.flow << 0.1f, 0.2f, 0.3f, -0.1f, 0.f, 0.f, 0.f, 0.4f, 0.f, 0.f, 0.f, -0.2f, 0.3f, 0.3f, 0.f;
  return e;
}

TEST(AugmentExample, IsOneSimilarityOfBothFramesAndTheFlow) {
  AugmentConfig a;
  a.rotate_z_deg = 180.0;
  a.mirror_prob = 0.5;
  a.scale_min = 0.9;
  a.scale_max = 1.1;
  int mirrored = 0;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    const Example before = asymmetric_example();
    Example after = before;
    std::mt19937_64 rng(seed);
    augment_example(after, a, rng);
    // Distances scale by one factor in [0.9, 1.1], the same for frame 1, frame 2 and the moved points.
    const float s = (after.pos1.row(1) - after.pos1.row(0)).norm() / (before.pos1.row(1) - before.pos1.row(0)).norm();
    EXPECT_GE(s, 0.9f - 1e-5f);
    EXPECT_LE(s, 1.1f + 1e-5f);
    const core::Points moved_before = before.pos1 + *before.flow;
    const core::Points moved_after = after.pos1 + *after.flow;
    for (int i = 0; i < 5; ++i) {
      for (int j = 0; j < 5; ++j) {
        EXPECT_NEAR((after.pos1.row(i) - after.pos2.row(j)).norm(), s * (before.pos1.row(i) - before.pos2.row(j)).norm(), 1e-4);
        EXPECT_NEAR((moved_after.row(i) - after.pos2.row(j)).norm(),
                    s * (moved_before.row(i) - before.pos2.row(j)).norm(), 1e-4);
      }
      // Rotation about z (and the mirror in y) leave heights alone, up to the scale.
      EXPECT_NEAR(after.pos1(i, 2), s * before.pos1(i, 2), 1e-5);
    }
    // Orientation: the signed volume of three edges flips exactly when the example was mirrored.
    const auto volume = [](const core::Points& p) {
      const Eigen::Vector3f a1 = (p.row(1) - p.row(0)).transpose(), a2 = (p.row(2) - p.row(0)).transpose(),
                            a3 = (p.row(3) - p.row(0)).transpose();
      return a1.dot(a2.cross(a3));
    };
    const bool flipped = volume(after.pos1) * volume(before.pos1) < 0;
    mirrored += flipped;
  }
  EXPECT_GT(mirrored, 8);
  EXPECT_LT(mirrored, 32);
}

TEST(AugmentExample, AMirrorAloneNegatesYAndNothingDisabledDrawsOrChanges) {
  AugmentConfig mirror;
  mirror.mirror_prob = 1.0;
  const Example before = asymmetric_example();
  Example after = before;
  std::mt19937_64 rng(3);
  augment_example(after, mirror, rng);
  for (int i = 0; i < 5; ++i) {
    EXPECT_FLOAT_EQ(after.pos1(i, 0), before.pos1(i, 0));
    EXPECT_FLOAT_EQ(after.pos1(i, 1), -before.pos1(i, 1));
    EXPECT_FLOAT_EQ((*after.flow)(i, 1), -(*before.flow)(i, 1));
  }
  // The augmentation draws after the sampling: the same window, rotated (its points' spacing kept).
  const core::FramePair pair = numbered_pair(100, 90);
  std::mt19937_64 a(5), b(5);
  DataConfig plain = window_config(16), rotated = window_config(16);
  rotated.augment.rotate_z_deg = 90.0;
  const Example e1 = prepare_example(pair, plain, false, a);
  const Example e2 = prepare_example(pair, rotated, false, b);
  EXPECT_NEAR(e1.pos1.row(0).norm(), e2.pos1.row(0).norm(), 1e-4);
  EXPECT_NEAR((e1.pos1.row(15) - e1.pos1.row(0)).norm(), (e2.pos1.row(15) - e2.pos1.row(0)).norm(), 1e-4);
  EXPECT_FALSE(e1.pos1.isApprox(e2.pos1, 1e-3f));
}

TEST(UnexplainedPoints, MarkThePointsFarFromFrameTwoWithinRange) {
  core::Points pos1(4, 3), pos2(3, 3);
  pos1 << 1.f, 0.f, 0.f,   // on a frame-2 point
      5.f, 0.f, 0.f,       // 0.3 m from one
      10.f, 0.f, 0.f,      // 0.1 m from one
      50.f, 0.f, 0.f;      // 2 m from one, but beyond 35 m
  pos2 << 1.f, 0.f, 0.f, 5.3f, 0.f, 0.f, 10.1f, 0.f, 0.f;
  EXPECT_EQ(unexplained_points(pos1, pos2, 0.25, 35.0), (std::vector<std::int32_t>{0, 1, 0, 0}));
  EXPECT_EQ(unexplained_points(pos1, pos2, 0.05, 100.0), (std::vector<std::int32_t>{0, 1, 1, 1}));
}

TEST(PrepareExample, UnexplainedPatchesAreCentredOnAMarkedPointOfAnUnlabeledPair) {
  // Point i of frame 1 lies at (i, i²/100, 0): after the patch is centred, the y step between its two points
  // of lowest x, (2k + 1)/100, still tells their index k. Only point 150 is marked.
  core::FramePair plain;
  plain.pos1 = core::Points::Zero(200, 3);
  for (int i = 0; i < 200; ++i) plain.pos1.row(i) << static_cast<float>(i), static_cast<float>(i * i) / 100.f, 0.f;
  plain.pos2 = plain.pos1;
  plain.pos2.col(2).array() += 1.f;
  core::FramePair pair = plain;
  pair.labels[kUnexplainedLabel] = std::vector<std::int32_t>(200, 0);
  pair.labels[kUnexplainedLabel][150] = 1;
  DataConfig d;
  d.num_points = 8;
  d.sampling = PointSampling::kPatch;
  d.patch_unexplained_share = 1.0;
  const auto first_index = [](const Example& e) {
    std::vector<std::pair<float, float>> xy;
    for (Eigen::Index i = 0; i < e.pos1.rows(); ++i) xy.emplace_back(e.pos1(i, 0), e.pos1(i, 1));
    std::sort(xy.begin(), xy.end());
    return std::lround(((xy[1].second - xy[0].second) * 100.f - 1.f) / 2.f);
  };
  std::set<long> plain_starts;
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    std::mt19937_64 a(seed), b(seed), c(seed);
    EXPECT_NEAR(first_index(prepare_example(pair, d, false, a)), 150, 8) << seed;
    plain_starts.insert(first_index(prepare_example(plain, d, false, b)));
    // A flipped pair is centred anywhere too (its frame 1 is the pair's frame 2).
    EXPECT_NO_THROW(prepare_example(pair, d, true, c));
  }
  EXPECT_GT(*plain_starts.rbegin() - *plain_starts.begin(), 50);
}

TEST(PrepareExample, AlignedWindowsAreTheEvaluationChunks) {
  const core::FramePair pair = numbered_pair(70, 80);
  std::set<int> starts;
  for (std::uint64_t seed = 0; seed < 40; ++seed) {
    std::mt19937_64 rng(seed);
    const Example e = prepare_example(pair, window_config(16, WindowStart::kAligned), false, rng);
    starts.insert(static_cast<int>(std::lround(e.pos1(0, 0) + 34.5f)));
  }
  EXPECT_EQ(starts, (std::set<int>{0, 16, 32, 48}));  // 70 / 16 = 4 full chunks
}

TEST(PrepareExample, MatchedPairingFindsTheFrameTwoWindowWhoseOrderDrifted) {
  // Frame 2 holds the same line of points, but its indices run 37 ahead: x = j - 37 at index j.
  core::FramePair pair = numbered_pair(200, 260);
  for (int j = 0; j < 260; ++j) pair.pos2.row(j) << static_cast<float>(j - 37), 0.5f, 0.f;
  DataConfig d = window_config(32);
  d.window_pairing = WindowPairing::kMatched;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    std::mt19937_64 rng(seed);
    const Example matched = prepare_example(pair, d, false, rng);
    for (int i = 0; i < 32; ++i) ASSERT_FLOAT_EQ(matched.pos2(i, 0), matched.pos1(i, 0)) << "seed " << seed;
    std::mt19937_64 same_rng(seed);
    const Example same = prepare_example(pair, window_config(32), false, same_rng);
    EXPECT_FLOAT_EQ(same.pos2(0, 0), same.pos1(0, 0) - 37.f);
  }
}

TEST(PrepareExample, ShortCloudsRepeatTheirIndicesCyclically) {
  const core::FramePair pair = numbered_pair(5, 7);
  std::mt19937_64 rng(1);
  const Example e = prepare_example(pair, window_config(8), false, rng);
  for (int i = 0; i < 8; ++i) {
    EXPECT_FLOAT_EQ(e.pos1(i, 0) + 2.f, static_cast<float>(i % 5));
    EXPECT_FLOAT_EQ(e.pos2(i, 0) + 2.f, static_cast<float>(i % 7));
  }
}

TEST(PrepareExample, FlipSwapsTheFramesAndRefusesLabeledPairs) {
  const core::FramePair pair = numbered_pair(20, 20);
  std::mt19937_64 rng(3);
  const Example e = prepare_example(pair, window_config(20), true, rng);
  EXPECT_TRUE(e.flipped);
  EXPECT_FLOAT_EQ(e.pos1(0, 1) - e.pos2(0, 1), 1.f);  // frame 1 now holds the y = 1 points
  core::FramePair labeled = pair;
  labeled.flow = core::Points::Zero(20, 3);
  EXPECT_THROW(prepare_example(labeled, window_config(20), true, rng), core::Error);
}

TEST(PrepareExample, RandomSubsetsAreDistinctPointsOfEachWholeFrameWithFlowFollowing) {
  core::FramePair pair = numbered_pair(50, 60);
  pair.flow = core::Points::Zero(50, 3);
  for (int i = 0; i < 50; ++i) (*pair.flow)(i, 2) = static_cast<float>(i);
  DataConfig d;
  d.num_points = 30;
  d.sampling = PointSampling::kRandom;
  std::mt19937_64 rng(5);
  const Example e = prepare_example(pair, d, false, rng);
  std::set<int> seen;
  for (int i = 0; i < 30; ++i) {
    const int index = static_cast<int>(std::lround(e.pos1(i, 0) + 24.5f));
    seen.insert(index);
    EXPECT_FLOAT_EQ((*e.flow)(i, 2), static_cast<float>(index));
  }
  EXPECT_EQ(seen.size(), 30u);
}

TEST(PrepareExample, ColourFeaturesFollowTheirPointsThroughSamplingAndFlip) {
  // Colour (i / 100, 0.1, 0) on frame-1 point i and (i / 100, 0.9, 0) on frame-2 point i.
  core::FramePair pair = numbered_pair(50, 60);
  pair.color1 = core::Points::Zero(50, 3);
  pair.color2 = core::Points::Zero(60, 3);
  for (int i = 0; i < 50; ++i) pair.color1->row(i) << static_cast<float>(i) / 100.f, 0.1f, 0.f;
  for (int i = 0; i < 60; ++i) pair.color2->row(i) << static_cast<float>(i) / 100.f, 0.9f, 0.f;
  DataConfig d;
  d.num_points = 30;
  d.sampling = PointSampling::kRandom;
  d.features = data::InputFeatures::kColor;
  for (const bool flip : {false, true}) {
    std::mt19937_64 rng(7);
    const Example e = prepare_example(pair, d, flip, rng);
    ASSERT_TRUE(e.color1 && e.color2);
    // Centred on the mean of the whole frame presented first: x = index - 24.5 (frame 1) or 29.5 (frame 2).
    const float mean_x = flip ? 29.5f : 24.5f;
    for (int i = 0; i < 30; ++i) {
      EXPECT_NEAR((*e.color1)(i, 0) * 100.f, e.pos1(i, 0) + mean_x, 1e-3f) << i;
      EXPECT_NEAR((*e.color2)(i, 0) * 100.f, e.pos2(i, 0) + mean_x, 1e-3f) << i;
      EXPECT_FLOAT_EQ((*e.color1)(i, 1), flip ? 0.9f : 0.1f);
      EXPECT_FLOAT_EQ((*e.color2)(i, 1), flip ? 0.1f : 0.9f);
    }
  }
  // Without colours asked for, none are carried; asked for, a pair without them is an error.
  d.features = data::InputFeatures::kNone;
  std::mt19937_64 rng(7);
  EXPECT_FALSE(prepare_example(pair, d, false, rng).color1);
  d.features = data::InputFeatures::kColor;
  pair.color1.reset();
  EXPECT_THROW(prepare_example(pair, d, false, rng), core::Error);
}

TEST(PrepareExample, TheValidMaskFollowsTheLabeledPointsAndNothingElse) {
  // Frame-1 point i is valid (its ground truth visible in frame 2) when i is not a multiple of 3.
  core::FramePair pair = numbered_pair(50, 60);
  pair.flow = core::Points::Zero(50, 3);
  pair.labels["valid"].resize(50);
  for (int i = 0; i < 50; ++i) pair.labels["valid"][static_cast<std::size_t>(i)] = i % 3 != 0 ? 1 : 0;
  DataConfig d;
  d.num_points = 30;
  d.sampling = PointSampling::kRandom;
  std::mt19937_64 rng(5);
  const Example e = prepare_example(pair, d, false, rng);
  ASSERT_EQ(e.valid.size(), 30u);
  int invalid = 0;
  for (int i = 0; i < 30; ++i) {
    const int index = static_cast<int>(std::lround(e.pos1(i, 0) + 24.5f));
    EXPECT_EQ(e.valid[static_cast<std::size_t>(i)], index % 3 != 0 ? 1 : 0) << index;
    invalid += e.valid[static_cast<std::size_t>(i)] == 0;
  }
  EXPECT_GT(invalid, 0);
  // Unlabeled (so also flipped) pairs have no ground truth to mask.
  pair.flow.reset();
  EXPECT_TRUE(prepare_example(pair, d, true, rng).valid.empty());
  EXPECT_TRUE(prepare_example(pair, d, false, rng).valid.empty());
}

TEST(PrepareExample, PatchesCentreOnMovingPointsAtTheConfiguredShare) {
  // 1,000 points one metre apart on a line; the last ten move 0.2 m, the rest 0.01 m (below the 0.05 m limit).
  core::FramePair pair = numbered_pair(1000, 1000);
  pair.flow = core::Points::Zero(1000, 3);
  for (int i = 0; i < 1000; ++i) (*pair.flow)(i, 2) = i >= 990 ? 0.2f : 0.01f;
  DataConfig d;
  d.num_points = 20;
  d.sampling = PointSampling::kPatch;
  const auto patches_with_motion = [&](double share) {
    d.patch_moving_share = share;
    int with_motion = 0;
    for (std::uint64_t s = 0; s < 200; ++s) {
      std::mt19937_64 rng(s);
      const Example e = prepare_example(pair, d, false, rng);
      with_motion += (e.flow->col(2).array() > 0.1f).any() ? 1 : 0;
    }
    return with_motion;
  };
  // Uniform centres: a patch of 20 reaches the moving end from 29 of the 1,000 centres (about 6 of 200).
  EXPECT_LT(patches_with_motion(0.0), 20);
  EXPECT_EQ(patches_with_motion(1.0), 200);
  const int half = patches_with_motion(0.5);
  EXPECT_GT(half, 70);
  EXPECT_LT(half, 135);
}

TEST(PrepareExample, LabelWarpMovesFrameOnePartOfTheWayAndLeavesTheRestAsTarget) {
  // Point i moves (0, 0, i / 10): a warp by the fraction a puts it at z = a·i/10 and leaves (1 − a)·i/10.
  core::FramePair pair = numbered_pair(40, 40);
  pair.flow = core::Points::Zero(40, 3);
  for (int i = 0; i < 40; ++i) (*pair.flow)(i, 2) = static_cast<float>(i) / 10.f;
  DataConfig d = window_config(40);
  int warped = 0;
  for (std::uint64_t seed = 0; seed < 200; ++seed) {
    d.label_warp_share = 0.0;
    std::mt19937_64 plain_rng(seed);
    const Example plain = prepare_example(pair, d, false, plain_rng);
    d.label_warp_share = 0.5;
    std::mt19937_64 rng(seed);
    const Example e = prepare_example(pair, d, false, rng);
    ASSERT_TRUE(e.flow);
    // Same points, same frame 2, same destination pos1 + flow.
    EXPECT_TRUE(e.pos2.isApprox(plain.pos2));
    for (int i = 0; i < 40; ++i) {
      EXPECT_FLOAT_EQ(e.pos1(i, 0), plain.pos1(i, 0));
      EXPECT_NEAR(e.pos1(i, 2) + (*e.flow)(i, 2), plain.pos1(i, 2) + (*plain.flow)(i, 2), 1e-5);
    }
    // One fraction for the whole example, in [0, 1).
    const float a = e.pos1(39, 2) / (*plain.flow)(39, 2);
    EXPECT_GE(a, 0.f);
    EXPECT_LT(a, 1.f);
    for (int i = 1; i < 40; ++i) EXPECT_NEAR((*e.flow)(i, 2), (1.f - a) * (*plain.flow)(i, 2), 1e-5);
    warped += a > 0.f ? 1 : 0;
  }
  EXPECT_GT(warped, 70);  // about half of 200
  EXPECT_LT(warped, 130);

  // An unlabeled pair has nothing to warp by.
  core::FramePair unlabeled = numbered_pair(40, 40);
  d.label_warp_share = 1.0;
  std::mt19937_64 rng(3);
  const Example e = prepare_example(unlabeled, d, false, rng);
  EXPECT_TRUE(e.pos1.col(2).isZero());
}

TEST(TrainingPlan, VisitsEveryPairOncePerEpochAndIsAPureFunctionOfItsInputs) {
  const test::TempDir dir("plan");
  test::write_sequences(dir.path() / "s", 1, 8, 70, 1);
  const PairDataset d = PairDataset::open({{dir.str("s")}}, false, "data.train");  // 7 pairs
  ObjectiveConfig objective;
  std::multiset<std::int64_t> first_epoch;
  for (std::int64_t step = 1; step <= 7; ++step) {  // batch 1: seven steps are one epoch
    const auto plan = training_plan(step, 1, d, 9, objective);
    first_epoch.insert(plan[0].item);
    EXPECT_TRUE(plan[0].may_flip);
    EXPECT_EQ(training_plan(step, 1, d, 9, objective)[0].seed, plan[0].seed);
  }
  EXPECT_EQ(first_epoch, (std::multiset<std::int64_t>{0, 1, 2, 3, 4, 5, 6}));
  const auto a = training_plan(3, 4, d, 9, objective);
  const auto b = training_plan(3, 4, d, 10, objective);
  EXPECT_NE(a[0].seed, a[1].seed);
  EXPECT_NE(a[0].seed, b[0].seed);
  objective.type = ObjectiveType::kSupervised;
  EXPECT_FALSE(training_plan(1, 2, d, 9, objective)[0].may_flip);
}

TEST(ExampleSource, FlipsAboutTheConfiguredShareOfUnlabeledPairs) {
  const test::TempDir dir("flip");
  test::write_sequences(dir.path() / "s", 1, 3, 70, 2);
  const PairDataset d = PairDataset::open({{dir.str("s")}}, false, "data.train");
  DataConfig data;
  data.num_points = 64;
  data.ground.method = data::GroundRemoval::kNone;
  const ExampleSource source(d, data, 0.5);
  ObjectiveConfig objective;
  int flipped = 0, total = 0;
  for (std::int64_t step = 1; step <= 50; ++step) {
    const Batch b = source.batch(training_plan(step, 4, d, 1, objective), step);
    for (auto f : b.flipped) flipped += f;
    total += 4;
    EXPECT_FALSE(b.flow.defined());
  }
  EXPECT_NEAR(static_cast<double>(flipped) / total, 0.5, 0.1);
  const ExampleSource never(d, data, 0.0);
  const Batch b = never.batch(training_plan(1, 4, d, 1, objective), 1);
  for (auto f : b.flipped) EXPECT_EQ(f, 0);
}

TEST(BatchLoader, BackgroundBatchesEqualTheSynchronousOnesWhateverTheWorkerCount) {
  const test::TempDir dir("loader");
  test::write_pairs(dir.path() / "p", 5, 90, 3);
  const PairDataset d = PairDataset::open({{dir.str("p")}}, true, "data.train");
  DataConfig data;
  data.num_points = 64;
  data.ground.method = data::GroundRemoval::kLabels;
  const ExampleSource source(d, data, 0.5);
  ObjectiveConfig objective;
  objective.type = ObjectiveType::kSupervised;
  for (std::int64_t workers : {1, 3}) {
    BatchLoader loader(source, objective, 3, 4, 2, 9, workers);
    for (std::int64_t step = 2; step <= 9; ++step) {
      const Batch got = loader.next();
      const Batch want = source.batch(training_plan(step, 3, d, 4, objective), step);
      EXPECT_EQ(got.step, step);
      EXPECT_TRUE(at::equal(got.pos1, want.pos1));
      EXPECT_TRUE(at::equal(got.pos2, want.pos2));
      EXPECT_TRUE(at::equal(got.flow, want.flow));
      EXPECT_EQ(got.items, want.items);
    }
    EXPECT_THROW(loader.next(), core::Error);
  }
}

TEST(BatchLoader, AReadErrorSurfacesAtItsStepNamingTheFile) {
  const test::TempDir dir("loader_error");
  test::write_pairs(dir.path() / "p", 2, 90, 5);
  const PairDataset d = PairDataset::open({{dir.str("p")}}, true, "data.train");
  std::FILE* f = std::fopen(dir.str("p/000001.npz").c_str(), "wb");
  std::fputs("garbage", f);
  std::fclose(f);
  DataConfig data;
  data.num_points = 64;
  data.ground.method = data::GroundRemoval::kNone;
  const ExampleSource source(d, data, 0.0);
  ObjectiveConfig objective;
  BatchLoader loader(source, objective, 2, 1, 1, 3, 2);
  try {
    loader.next();
    FAIL() << "expected an error";
  } catch (const core::FileError& e) {
    EXPECT_EQ(e.path(), dir.str("p/000001.npz"));
  }
}

}  // namespace
}  // namespace sceneflow::train
