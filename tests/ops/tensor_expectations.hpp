#pragma once

// Tensor comparisons shared by the op tests.

#include <ATen/ATen.h>
#include <gtest/gtest.h>

namespace sceneflow::test {

/// Same shape and dtype, and identical values (indices).
inline void expect_equal(const at::Tensor& actual, const at::Tensor& expected) {
  ASSERT_EQ(actual.sizes(), expected.sizes());
  ASSERT_EQ(actual.scalar_type(), expected.scalar_type());
  EXPECT_TRUE(at::equal(actual, expected))
      << "first mismatch at flat index " << (actual.ne(expected)).flatten().nonzero().min().item<long>();
}

/// Same shape and dtype, values within tolerance.
inline void expect_close(const at::Tensor& actual, const at::Tensor& expected, double rtol, double atol) {
  ASSERT_EQ(actual.sizes(), expected.sizes());
  ASSERT_EQ(actual.scalar_type(), expected.scalar_type());
  EXPECT_TRUE(at::allclose(actual, expected, rtol, atol))
      << "max abs difference " << (actual - expected).abs().max().item<double>();
}

}  // namespace sceneflow::test
