#include "spir/util/image_header.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace spir {
namespace {

std::vector<std::uint8_t> encoded(const char* extension, int width, int height) {
  std::vector<std::uint8_t> bytes;
  cv::imencode(extension, cv::Mat(height, width, CV_8UC3, cv::Scalar(10, 20, 30)), bytes);
  return bytes;
}

// The sizes OpenCV's own encoders wrote, read back from the headers alone.
TEST(ImageHeader, ReadsPngJpegAndBmpSizesFromTheHeaderOnly) {
  for (const char* extension : {".png", ".jpg", ".bmp"}) {
    const std::vector<std::uint8_t> bytes = encoded(extension, 37, 21);
    const std::optional<ImageHeader> h = readImageHeader(bytes);
    ASSERT_TRUE(h) << extension;
    EXPECT_EQ(h->width, 37) << extension;
    EXPECT_EQ(h->height, 21) << extension;
    // The header is enough: the pixels cut away change nothing.
    const std::size_t header = std::string(extension) == ".jpg" ? bytes.size() / 2 : 40;
    EXPECT_TRUE(readImageHeader({bytes.data(), header})) << extension;
  }
  EXPECT_EQ(readImageHeader(encoded(".jpg", 8, 8))->format, "jpeg");
}

TEST(ImageHeader, RefusesOtherBytesCutShortHeadersAndSizesBeyondTheBudget) {
  const std::vector<std::uint8_t> png = encoded(".png", 64, 48);
  EXPECT_FALSE(readImageHeader({png.data(), 20}));  // IHDR cut short
  const std::string text = "not an image";
  EXPECT_FALSE(readImageHeader({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()}));
  EXPECT_FALSE(readImageHeader({}));
  EXPECT_EQ(imageBudgetRefusal(png, 64 * 48, 64), "");
  EXPECT_EQ(imageBudgetRefusal(png, 64 * 48 - 1, 64),
            "64x48 pixels (png header), beyond the budget of 3071 pixels and 64 per side");
  EXPECT_NE(imageBudgetRefusal(png, 1 << 20, 32).find("beyond the budget"), std::string::npos);
  EXPECT_EQ(imageBudgetRefusal({reinterpret_cast<const std::uint8_t*>(text.data()), text.size()},
                               1 << 20, 100),
            "not a PNG, JPEG or BMP image (or its header is cut short)");
  // A JPEG whose markers run past the end before any frame: no size.
  std::vector<std::uint8_t> jpeg = encoded(".jpg", 16, 16);
  jpeg.resize(6);
  EXPECT_FALSE(readImageHeader(jpeg));
}

}  // namespace
}  // namespace spir
