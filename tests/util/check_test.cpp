#include "spir/util/check.h"

#include <gtest/gtest.h>

#include <string>

namespace spir {
namespace {

int three() {
  return 3;
}

TEST(CheckDeathTest, ABrokenInvariantPrintsBothSidesAndStops) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(SPIR_CHECK_EQ(three(), 4),
               "check_test.cpp:[0-9]+: check failed: three\\(\\) == 4 \\(3 vs 4\\)");
  EXPECT_DEATH(SPIR_CHECK(three() > 5), "check failed: three\\(\\) > 5\n");
  EXPECT_DEATH(SPIR_CHECK_LT(std::string("b"), std::string("a")), "\\(b vs a\\)");
}

TEST(Check, AHeldInvariantCostsNothingVisible) {
  SPIR_CHECK(three() == 3);
  SPIR_CHECK_EQ(three(), 3);
  SPIR_CHECK_NE(three(), 4);
  SPIR_CHECK_LE(three(), 3);
  SPIR_CHECK_GE(three(), 3);
  SPIR_CHECK_GT(three(), 2);
  SUCCEED();
}

TEST(CheckDeathTest, AFailingCheckEvaluatesEachOperandOnce) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  // The printed sides are the values the comparison saw: 1 and 5, not a
  // second call's 2 and 6.
  EXPECT_DEATH(
      {
        int calls = 0;
        const auto next = [&calls] { return ++calls; };
        int b = 4;
        SPIR_CHECK_EQ(next(), ++b);
      },
      "\\(1 vs 5\\)");
}

TEST(Check, AHoldingCheckEvaluatesEachOperandOnce) {
  int a = 0;
  int b = 10;
  SPIR_CHECK_LT(++a, ++b);
  SPIR_CHECK(++a == 2);
  EXPECT_EQ(a, 2);
  EXPECT_EQ(b, 11);
}

TEST(Check, ADebugCheckRunsOnlyWithoutNdebug) {
  int evaluated = 0;
  SPIR_DCHECK(++evaluated > 0);
  SPIR_DCHECK_EQ(++evaluated, evaluated);
#if defined(NDEBUG)
  EXPECT_EQ(evaluated, 0) << "a Release build evaluated a SPIR_DCHECK";
#else
  EXPECT_EQ(evaluated, 2);
#endif
}

}  // namespace
}  // namespace spir
