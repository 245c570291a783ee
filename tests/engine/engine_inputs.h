#pragma once
// Inputs shared by the Engine and FrameSource tests: the onboard camera and
// one camera frame as the robot sends it.

#include "spir/engine/jpeg.h"
#include "spir/raster/camera.h"

#include "test_support.h"

#include <cmath>
#include <cstdint>
#include <vector>

namespace spir::test {

inline const CameraModel kCamera = CameraModel::fromVerticalFov(640, 480, 60.0 * M_PI / 180.0);

/// A 640x480 test card as JPEG quality 50, encoded once.
inline const std::vector<std::uint8_t>& frameJpeg() {
  static const std::vector<std::uint8_t> jpeg = encodeJpeg(testCard(640, 480), 50);
  return jpeg;
}

}  // namespace spir::test
