#include "sceneflow/core/machine.hpp"

#include <gtest/gtest.h>

namespace sceneflow::core {
namespace {

TEST(CpuInfo, ReadsTheModelAndTheVectorExtensionsOfTheFirstProcessor) {
  const std::string text =
      "processor\t: 0\nvendor_id\t: GenuineIntel\nmodel name\t: Intel(R) Xeon(R) CPU @ 2.20GHz\n"
      "flags\t\t: fpu sse4_2 avx avx2 fma avx512f\n\nprocessor\t: 1\nmodel name\t: Other\nflags\t\t: fpu\n";
  const CpuInfo info = parse_cpuinfo(text);
  EXPECT_EQ(info.model, "Intel(R) Xeon(R) CPU @ 2.20GHz");
  EXPECT_EQ(info.features, (std::vector<std::string>{"sse4_2", "avx", "avx2", "fma", "avx512f"}));
}

TEST(CpuInfo, UnreadableTextGivesUnknown) {
  const CpuInfo info = parse_cpuinfo("garbage without colons");
  EXPECT_EQ(info.model, "unknown");
  EXPECT_TRUE(info.features.empty());
}

}  // namespace
}  // namespace sceneflow::core
