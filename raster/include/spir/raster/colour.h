#pragma once
// The sRGB transfer function (IEC 61966-2-1), the one place spir converts
// between display colours (images, mesh and URDF materials, textures) and the
// linear light it shades in.
//
// Values are channel intensities in [0, 1]; inputs outside are clamped, NaN
// gives 0. Every function is pure and thread-safe.

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace spir {

/// sRGB-encoded value to linear light: v / 12.92 up to 0.04045, else
/// ((v + 0.055) / 1.055)^2.4.
float srgbToLinear(float encoded);

/// Linear light to the sRGB encoding: 12.92 l up to 0.0031308, else
/// 1.055 l^(1/2.4) - 0.055. The inverse of srgbToLinear.
float linearToSrgb(float linear);

/// srgbToLinear on each channel.
Eigen::Vector3f srgbToLinear(const Eigen::Vector3f& encoded);

/// The curve as tables for inner loops: an 8-bit channel to linear light,
/// and linear light (quantised to 4096 levels) to an 8-bit channel, rounded.
/// Built once (immutable, share freely).
class SrgbTables {
 public:
  SrgbTables();

  float toLinear(std::uint8_t encoded) const { return to_linear_[encoded]; }
  std::uint8_t toSrgb8(float linear) const {
    const float x = linear > 0.0f ? (linear < 1.0f ? linear : 1.0f) : 0.0f;  // NaN -> 0
    return to_srgb8_[static_cast<std::size_t>(x * (kLevels - 1) + 0.5f)];
  }

  static constexpr int kLevels = 4096;

 private:
  std::array<float, 256> to_linear_{};
  std::array<std::uint8_t, kLevels> to_srgb8_{};
};

}  // namespace spir
