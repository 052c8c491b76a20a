#include "bldc/core/check.hpp"

#include <gtest/gtest.h>

#include <string>

namespace bldc::core {
namespace {

// Each helper is one line, so the line of its macro is known here.
constexpr int kCheckLine = __LINE__ + 1;
void CheckPositive(int value) noexcept { BLDC_CHECK(value > 0, "value must be positive"); }
constexpr int kAbortLine = __LINE__ + 1;
[[noreturn]] void Unreachable() noexcept { BLDC_ABORT("reached a branch no state reaches"); }

TEST(Check, PassesSilentlyWhenTheConditionHolds) {
  CheckPositive(1);
  SUCCEED();
}

TEST(Check, AbortsWithFileLineConditionAndMessage) {
  const std::string expected = "check_test\\.cpp:" + std::to_string(kCheckLine) +
                               ": check failed: value > 0: value must be positive";
  EXPECT_DEATH(CheckPositive(-1), expected);
}

TEST(Check, AbortPrintsFileLineAndMessage) {
  const std::string expected =
      "check_test\\.cpp:" + std::to_string(kAbortLine) + ": reached a branch no state reaches";
  EXPECT_DEATH(Unreachable(), expected);
}

TEST(Check, EvaluatesTheMessageOnlyWhenTheCheckFails) {
  int evaluated = 0;
  const auto message = [&evaluated] {
    ++evaluated;
    return "never shown";
  };
  BLDC_CHECK(evaluated == 0, message());
  EXPECT_EQ(evaluated, 0);
}

}  // namespace
}  // namespace bldc::core
