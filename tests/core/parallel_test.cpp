#include "sceneflow/core/parallel.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

namespace sceneflow::core {
namespace {

TEST(RunBoth, RunsBothStagesAtOnceWhereTwoThreadsMayRun) {
  if (omp_get_max_threads() < 2) GTEST_SKIP() << "one thread: nothing runs at once";
  // Each stage waits (5 s at most) until the other has started: both see it only if they run at the same time.
  std::atomic<bool> first_started{false}, second_started{false};
  const auto wait_for = [](const std::atomic<bool>& other) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!other && std::chrono::steady_clock::now() < until) {
    }
    return other.load();
  };
  bool first_saw = false, second_saw = false;
  run_both(
      [&] {
        first_started = true;
        first_saw = wait_for(second_started);
      },
      [&] {
        second_started = true;
        second_saw = wait_for(first_started);
      });
  EXPECT_TRUE(first_saw);
  EXPECT_TRUE(second_saw);
}

TEST(RunBoth, RunsThemInTurnOnOneThread) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  std::vector<std::string> order;
  run_both([&] { order.push_back("first"); }, [&] { order.push_back("second"); });
  omp_set_num_threads(threads);
  EXPECT_EQ(order, (std::vector<std::string>{"first", "second"}));
}

TEST(RunBoth, EndsBothAndRethrowsWhatAStageThrew) {
  bool other_ran = false;
  try {
    run_both([] { throw std::runtime_error("first failed"); }, [&] { other_ran = true; });
    FAIL() << "nothing was thrown";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "first failed");
  }
  EXPECT_TRUE(other_ran);
  other_ran = false;
  try {
    run_both([&] { other_ran = true; }, [] { throw std::invalid_argument("second failed"); });
    FAIL() << "nothing was thrown";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "second failed");
  }
  EXPECT_TRUE(other_ran);
}

}  // namespace
}  // namespace sceneflow::core
