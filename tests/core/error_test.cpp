#include "sceneflow/core/error.hpp"

#include <gtest/gtest.h>

namespace sceneflow::core {
namespace {

TEST(FileError, MessageNamesPathAndReason) {
  const FileError error("scans/0001.npz", "array 'pos1' has shape [5,2], expected [N,3]");
  EXPECT_STREQ(error.what(), "scans/0001.npz: array 'pos1' has shape [5,2], expected [N,3]");
  EXPECT_EQ(error.path(), "scans/0001.npz");
}

TEST(ConfigError, MessageNamesKey) {
  const ConfigError error("train.batch_size", "must be positive, got 0");
  EXPECT_STREQ(error.what(), "train.batch_size: must be positive, got 0");
  EXPECT_EQ(error.key(), "train.batch_size");
}

}  // namespace
}  // namespace sceneflow::core
