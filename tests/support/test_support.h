#pragma once
// Helpers shared by the test suites: synthetic images and the real-data path.

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <filesystem>
#include <string>

namespace spir::test {

/// ../shared/data, or an empty path when it is absent.
inline std::filesystem::path sharedData() {
  const std::filesystem::path dir = SPIR_SHARED_DATA_DIR;
  return std::filesystem::is_directory(dir) ? dir : std::filesystem::path();
}

/// A path in the test temporary directory that no other test process uses:
/// `name` with this process's id before its extension ("a.csv" -> "a_123.csv").
/// CTest runs the tests of one suite as parallel processes, so a fixed name
/// would be shared between them.
inline std::filesystem::path scratchPath(const std::string& name) {
  const std::filesystem::path file(name);
  return std::filesystem::path(testing::TempDir()) /
         (file.stem().string() + "_" + std::to_string(::getpid()) + file.extension().string());
}

/// Skips the calling test, saying what is missing, when shared data is absent.
#define SPIR_REQUIRE_SHARED_DATA(relative)                                         \
  do {                                                                             \
    if (::spir::test::sharedData().empty() ||                                      \
        !std::filesystem::exists(::spir::test::sharedData() / (relative))) {       \
      GTEST_SKIP() << "shared data '" << (relative) << "' is absent (looked in "   \
                   << SPIR_SHARED_DATA_DIR << "); this real-data test is skipped"; \
    }                                                                              \
  } while (0)

/// A deterministic BGR test card: gradients, a grid and seeded noise, so that
/// JPEG has real texture to code.
inline cv::Mat testCard(int width, int height, unsigned seed = 1) {
  cv::Mat image(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const bool grid = (x % 32 < 2) || (y % 32 < 2);
      image.at<cv::Vec3b>(y, x) =
          grid ? cv::Vec3b(20, 20, 20)
               : cv::Vec3b(static_cast<uchar>(255 * x / width),
                           static_cast<uchar>(255 * y / height), static_cast<uchar>((x + y) % 256));
    }
  }
  cv::Mat noise(height, width, CV_8UC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 8);
  image += noise;
  cv::circle(image, {width / 2, height / 2}, std::min(width, height) / 4, {0, 0, 255}, 3);
  return image;
}

}  // namespace spir::test
