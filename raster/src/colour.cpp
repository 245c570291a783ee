#include "spir/raster/colour.h"

#include <cmath>

namespace spir {
namespace {

float clamp01(float v) {
  return v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;  // NaN -> 0
}

}  // namespace

float srgbToLinear(float encoded) {
  const double v = clamp01(encoded);
  return static_cast<float>(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
}

float linearToSrgb(float linear) {
  const double l = clamp01(linear);
  return static_cast<float>(l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055);
}

Eigen::Vector3f srgbToLinear(const Eigen::Vector3f& encoded) {
  return {srgbToLinear(encoded.x()), srgbToLinear(encoded.y()), srgbToLinear(encoded.z())};
}

SrgbTables::SrgbTables() {
  for (int i = 0; i < 256; ++i) to_linear_[i] = srgbToLinear(i / 255.0f);
  for (int i = 0; i < kLevels; ++i) {
    to_srgb8_[i] = static_cast<std::uint8_t>(
        std::lround(255.0 * linearToSrgb(static_cast<float>(i) / (kLevels - 1))));
  }
}

}  // namespace spir
