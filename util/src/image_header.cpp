#include "spir/util/image_header.h"

#include <algorithm>
#include <array>
#include <cstdint>

namespace spir {

namespace {

std::uint32_t bigEndian(std::span<const std::uint8_t> b, std::size_t at, int bytes) {
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return v;
}

std::int32_t littleEndian32(std::span<const std::uint8_t> b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | b[at + static_cast<std::size_t>(i)];
  return static_cast<std::int32_t>(v);
}

std::optional<ImageHeader> png(std::span<const std::uint8_t> b) {
  static constexpr std::array<std::uint8_t, 8> kSignature = {0x89, 'P',  'N',  'G',
                                                             '\r', '\n', 0x1A, '\n'};
  if (b.size() < 24 || !std::equal(kSignature.begin(), kSignature.end(), b.begin())) return {};
  if (b[12] != 'I' || b[13] != 'H' || b[14] != 'D' || b[15] != 'R') return {};
  const std::uint32_t w = bigEndian(b, 16, 4), h = bigEndian(b, 20, 4);
  if (w == 0 || h == 0 || w > 0x7FFFFFFF || h > 0x7FFFFFFF) return {};
  return ImageHeader{"png", static_cast<int>(w), static_cast<int>(h)};
}

// The markers before the first start of frame, each skipped by its length.
std::optional<ImageHeader> jpeg(std::span<const std::uint8_t> b) {
  if (b.size() < 4 || b[0] != 0xFF || b[1] != 0xD8) return {};
  std::size_t at = 2;
  while (at + 4 <= b.size()) {
    if (b[at] != 0xFF) return {};
    const std::uint8_t marker = b[at + 1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    const bool standalone = marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7);
    if (standalone) {
      at += 2;
      continue;
    }
    const std::uint32_t length = bigEndian(b, at + 2, 2);
    if (length < 2) return {};
    const bool frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (frame) {
      if (at + 9 > b.size() || length < 7) return {};
      const int h = static_cast<int>(bigEndian(b, at + 5, 2));
      const int w = static_cast<int>(bigEndian(b, at + 7, 2));
      if (w == 0 || h == 0) return {};
      return ImageHeader{"jpeg", w, h};
    }
    if (marker == 0xDA || marker == 0xD9) return {};  // scan or end before any frame
    at += 2 + length;
  }
  return {};
}

std::optional<ImageHeader> bmp(std::span<const std::uint8_t> b) {
  if (b.size() < 26 || b[0] != 'B' || b[1] != 'M') return {};
  const std::int32_t w = littleEndian32(b, 18), h = littleEndian32(b, 22);
  if (w <= 0 || h == 0 || h == INT32_MIN) return {};
  return ImageHeader{"bmp", w, h < 0 ? -h : h};
}

}  // namespace

std::optional<ImageHeader> readImageHeader(std::span<const std::uint8_t> bytes) {
  if (auto h = png(bytes)) return h;
  if (auto h = jpeg(bytes)) return h;
  return bmp(bytes);
}

std::string imageBudgetRefusal(std::span<const std::uint8_t> bytes, std::int64_t max_pixels,
                               int max_side) {
  const std::optional<ImageHeader> h = readImageHeader(bytes);
  if (!h) return "not a PNG, JPEG or BMP image (or its header is cut short)";
  const std::int64_t pixels = static_cast<std::int64_t>(h->width) * h->height;
  if (h->width > max_side || h->height > max_side || pixels > max_pixels) {
    return std::to_string(h->width) + "x" + std::to_string(h->height) + " pixels (" + h->format +
           " header), beyond the budget of " + std::to_string(max_pixels) + " pixels and " +
           std::to_string(max_side) + " per side";
  }
  return "";
}

}  // namespace spir
