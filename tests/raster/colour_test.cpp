#include "spir/raster/colour.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace spir {
namespace {

// Values of the sRGB curve (IEC 61966-2-1) at points either side of the
// linear segment's end, worked from its definition.
TEST(Colour, SrgbCurveMatchesTheStandardsValues) {
  EXPECT_FLOAT_EQ(srgbToLinear(0.0f), 0.0f);
  EXPECT_FLOAT_EQ(srgbToLinear(1.0f), 1.0f);
  EXPECT_NEAR(srgbToLinear(0.04045f), 0.04045 / 12.92, 1e-7);  // the linear segment's end
  EXPECT_NEAR(srgbToLinear(0.5f), 0.2140411, 1e-6);            // ((0.555) / 1.055)^2.4
  EXPECT_NEAR(srgbToLinear(0.2f), 0.0331048, 1e-6);
  EXPECT_NEAR(linearToSrgb(0.0031308f), 0.0404499, 1e-6);
  EXPECT_NEAR(linearToSrgb(0.18f), 0.4613561, 1e-6);  // mid grey
  // A 2.2 gamma, which this replaced, is 0.7 % off at mid grey and 7x off
  // in the darks.
  EXPECT_GT(std::abs(srgbToLinear(0.5f) - std::pow(0.5f, 2.2f)), 1e-3);
}

TEST(Colour, SrgbCurveIsContinuousAndMonotonicAndInvertible) {
  float previous = -1.0f;
  for (int i = 0; i <= 10000; ++i) {
    const float v = i / 10000.0f;
    const float l = srgbToLinear(v);
    EXPECT_GT(l, previous) << v;
    previous = l;
    EXPECT_NEAR(linearToSrgb(l), v, 2e-6) << v;
  }
  EXPECT_NEAR(srgbToLinear(0.04045f), srgbToLinear(0.04046f), 1e-6);  // no jump at the join
}

TEST(Colour, ClampsOutOfRangeAndNaN) {
  EXPECT_EQ(srgbToLinear(-3.0f), 0.0f);
  EXPECT_EQ(srgbToLinear(7.0f), 1.0f);
  EXPECT_EQ(linearToSrgb(std::numeric_limits<float>::quiet_NaN()), 0.0f);
  const SrgbTables tables;
  EXPECT_EQ(tables.toSrgb8(std::numeric_limits<float>::quiet_NaN()), 0);
  EXPECT_EQ(tables.toSrgb8(-1.0f), 0);
  EXPECT_EQ(tables.toSrgb8(2.0f), 255);
}

TEST(Colour, TablesRoundTripEvery8BitValue) {
  const SrgbTables tables;
  for (int i = 0; i < 256; ++i) {
    const auto v = static_cast<std::uint8_t>(i);
    EXPECT_NEAR(tables.toLinear(v), srgbToLinear(i / 255.0f), 1e-7) << i;
    // 4096 linear levels resolve every 8-bit step but the darkest (whose
    // linear spacing is 1 / 3295): those come back within one.
    EXPECT_NEAR(tables.toSrgb8(tables.toLinear(v)), i, i < 8 ? 1 : 0) << i;
  }
}

}  // namespace
}  // namespace spir
