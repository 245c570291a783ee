#include "spir/util/format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace spir {
namespace {

TEST(NumberFormat, FixedHasExactlyTheDecimalsAsked) {
  EXPECT_EQ(formatFixed(1.0, 3), "1.000");
  EXPECT_EQ(formatFixed(-2.5, 0), "-2");  // an exact tie goes to even, as printf does
  EXPECT_EQ(formatFixed(0.125, 2), "0.12");
  EXPECT_EQ(formatFixed(3.14159, 4), "3.1416");
  EXPECT_EQ(formatFixed(1e6, 1), "1000000.0");
}

TEST(NumberFormat, NotANumberIsAnEmptyFieldAndInfinitiesAreNamed) {
  EXPECT_EQ(formatFixed(std::nan(""), 3), "");
  EXPECT_EQ(formatFixed(std::numeric_limits<double>::infinity(), 3), "inf");
  EXPECT_EQ(formatFixed(-std::numeric_limits<double>::infinity(), 3), "-inf");
  EXPECT_EQ(formatExact(std::numeric_limits<double>::infinity()), "inf");
}

TEST(NumberFormat, TheLargestDoubleFitsInFixedNotation) {
  const std::string text = formatFixed(std::numeric_limits<double>::max(), 2);
  EXPECT_EQ(text.size(), 309u + 3u);
  EXPECT_EQ(text.substr(0, 6), "179769");
}

TEST(NumberFormat, ExactReadsBackAsTheSameDouble) {
  for (double v : {0.1, 1.0 / 3.0, -1e-300, 123456789.123456789, 2.2250738585072014e-308, 0.0}) {
    const std::string text = formatExact(v);
    EXPECT_EQ(std::stod(text), v) << text;
  }
  EXPECT_EQ(formatExact(0.1), "0.1");
  EXPECT_EQ(formatExact(2.0), "2");
}

}  // namespace
}  // namespace spir
