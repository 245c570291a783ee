#include "spir/raster/check.h"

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

}  // namespace
}  // namespace spir
