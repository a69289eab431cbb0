#include "ops/op_kernels.hpp"

#include <gtest/gtest.h>

namespace sceneflow::ops::detail {
namespace {

// The CPU kernels register themselves from static initialisers; if the linker dropped their object files the
// ops would silently run the slow fallbacks. These fail in that case.
TEST(OpsRegistration, EveryOpHasACpuKernel) {
  const auto cpu = c10::DeviceType::CPU;
  EXPECT_NE(farthest_point_sample_kernels().find(cpu), nullptr);
  EXPECT_NE(ball_query_kernels().find(cpu), nullptr);
  EXPECT_NE(knn_kernels().find(cpu), nullptr);
  EXPECT_NE(gather_points_kernels().find(cpu), nullptr);
  EXPECT_NE(gather_points_backward_kernels().find(cpu), nullptr);
  EXPECT_NE(three_interpolate_kernels().find(cpu), nullptr);
  EXPECT_NE(three_interpolate_backward_kernels().find(cpu), nullptr);
  EXPECT_NE(inverse_distance_weights_kernels().find(cpu), nullptr);
}

TEST(OpsRegistration, DevicesWithoutKernelsHaveEmptySlots) {
  EXPECT_EQ(knn_kernels().find(c10::DeviceType::CUDA), nullptr);
  EXPECT_EQ(gather_points_kernels().find(c10::DeviceType::Meta), nullptr);
}

}  // namespace
}  // namespace sceneflow::ops::detail
