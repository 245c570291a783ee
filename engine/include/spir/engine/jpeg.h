#pragma once
// JPEG validation, decoding and encoding on TurboJPEG (libjpeg-turbo).
//
// Images come from outside over a link, so nothing is trusted: the magic bytes
// and the header's dimensions are checked before any pixel buffer is
// allocated, and decoding stops at the first libjpeg warning, so a truncated
// or corrupt stream is a rejection, not a grey or garbled image.
//
// Thread safety: all functions are safe to call concurrently (each thread
// keeps its own TurboJPEG handles).

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace spir {

struct JpegLimits {
  int max_width = 4096;   ///< pixels
  int max_height = 4096;  ///< pixels
};

enum class JpegError {
  kNone,
  kEmpty,                   ///< no bytes
  kNotJpeg,                 ///< does not start with the JPEG SOI marker FF D8 FF
  kBadHeader,               ///< the header cannot be parsed, or declares no size
  kDimensionsTooLarge,      ///< header declares a size beyond JpegLimits
  kCorruptData,             ///< decoding failed or libjpeg warned (truncated, corrupt)
  kUnsupportedColourSpace,  ///< CMYK or YCCK: not a camera frame, and no BGR decode
};
const char* toString(JpegError error);

struct JpegHeader {
  int width = 0;
  int height = 0;
  bool grayscale = false;
  bool cmyk = false;  ///< CMYK or YCCK (refused by readJpegHeader)
};

struct JpegHeaderResult {
  JpegError error = JpegError::kNone;
  JpegHeader header;
  std::string detail;  ///< libjpeg's message, when it gave one
  bool ok() const { return error == JpegError::kNone; }
};

struct JpegDecodeResult {
  JpegError error = JpegError::kNone;
  JpegHeader header;
  cv::Mat image;  ///< CV_8UC3 BGR, owned by the result; empty on error
  std::string detail;
  bool ok() const { return error == JpegError::kNone; }
};

/// Checks magic and header, the colour space (grey or YCbCr/RGB; CMYK and
/// YCCK are refused) and the declared size against limits, without
/// allocating pixel memory.
JpegHeaderResult readJpegHeader(std::span<const std::uint8_t> bytes, const JpegLimits& limits);

/// readJpegHeader(), then a full decode to BGR that fails on any warning.
JpegDecodeResult decodeJpeg(std::span<const std::uint8_t> bytes, const JpegLimits& limits);

/// Encodes an 8-bit BGR (CV_8UC3) or grey (CV_8UC1) image at quality 1..100,
/// 4:2:0 chroma for colour. Throws std::invalid_argument for other inputs and
/// std::runtime_error if TurboJPEG fails.
std::vector<std::uint8_t> encodeJpeg(const cv::Mat& image, int quality);

}  // namespace spir
