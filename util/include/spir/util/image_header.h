#pragma once
// An image file's size from its header, before anything is decoded, so that
// a decoder is never asked for more pixels than a budget allows (a 30000 x
// 30000 PNG header in a few hundred bytes costs 2.6 GB once decoded). Pure
// functions of the bytes; thread-safe.

#include <cstdint>
#include <optional>
#include <span>
#include <string>

namespace spir {

struct ImageHeader {
  std::string format;  ///< "png", "jpeg" or "bmp"
  int width = 0;       ///< pixels
  int height = 0;      ///< pixels
};

/// The format and size a PNG (IHDR), JPEG (its first start-of-frame marker)
/// or BMP (BITMAPINFOHEADER) header declares; nullopt for any other bytes or
/// a header cut short. Only the header is read.
std::optional<ImageHeader> readImageHeader(std::span<const std::uint8_t> bytes);

/// Why an image of `bytes` may not be decoded within `max_pixels` and
/// `max_side`, or "" when it may: "not a PNG, JPEG or BMP image", "WxH
/// pixels, beyond the budget of ...".
std::string imageBudgetRefusal(std::span<const std::uint8_t> bytes, std::int64_t max_pixels,
                               int max_side);

}  // namespace spir
