#include "spir/engine/jpeg.h"

#include <turbojpeg.h>

#include <memory>
#include <stdexcept>

namespace spir {
namespace {

struct HandleDeleter {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using Handle = std::unique_ptr<void, HandleDeleter>;

// One decompressor and one compressor per thread: TurboJPEG handles are not
// thread-safe, and creating one per call would cost more than a small decode.
Handle& decompressorSlot() {
  thread_local Handle handle;
  return handle;
}

tjhandle decompressor() {
  Handle& handle = decompressorSlot();
  if (!handle) handle.reset(tjInitDecompress());
  if (!handle) throw std::runtime_error("TurboJPEG: tjInitDecompress failed");
  return handle.get();
}

// After a failed call TurboJPEG can leave the handle in a state where every
// later call fails ("Improper call to JPEG library in state ..."): a hostile
// packet must cost that packet only, so the handle is dropped and the next
// call makes a fresh one.
void discardDecompressor() {
  decompressorSlot().reset();
}

tjhandle compressor() {
  thread_local Handle handle(tjInitCompress());
  if (!handle) throw std::runtime_error("TurboJPEG: tjInitCompress failed");
  return handle.get();
}

}  // namespace

const char* toString(JpegError error) {
  switch (error) {
    case JpegError::kNone:
      return "ok";
    case JpegError::kEmpty:
      return "empty image data";
    case JpegError::kNotJpeg:
      return "not a JPEG (no SOI marker)";
    case JpegError::kBadHeader:
      return "unreadable JPEG header";
    case JpegError::kDimensionsTooLarge:
      return "JPEG dimensions beyond the limit";
    case JpegError::kCorruptData:
      return "corrupt or truncated JPEG data";
    case JpegError::kUnsupportedColourSpace:
      return "unsupported JPEG colour space (CMYK or YCCK)";
  }
  return "unknown";
}

JpegHeaderResult readJpegHeader(std::span<const std::uint8_t> bytes, const JpegLimits& limits) {
  JpegHeaderResult result;
  if (bytes.empty()) {
    result.error = JpegError::kEmpty;
    return result;
  }
  if (bytes.size() < 4 || bytes[0] != 0xFF || bytes[1] != 0xD8 || bytes[2] != 0xFF) {
    result.error = JpegError::kNotJpeg;
    return result;
  }
  tjhandle handle = decompressor();
  int width = 0;
  int height = 0;
  int subsampling = 0;
  int colorspace = 0;
  // The header read parses markers only; no pixel buffer exists yet.
  if (tjDecompressHeader3(handle, bytes.data(), static_cast<unsigned long>(bytes.size()), &width,
                          &height, &subsampling, &colorspace) != 0) {
    result.error = JpegError::kBadHeader;
    result.detail = tjGetErrorStr2(handle);
    discardDecompressor();
    return result;
  }
  result.header = {width, height, colorspace == TJCS_GRAY,
                   colorspace == TJCS_CMYK || colorspace == TJCS_YCCK};
  if (width <= 0 || height <= 0) {
    result.error = JpegError::kBadHeader;
    result.detail = "header declares no image size";
  } else if (width > limits.max_width || height > limits.max_height) {
    result.error = JpegError::kDimensionsTooLarge;
    result.detail = "declared " + std::to_string(width) + "x" + std::to_string(height) +
                    ", limit " + std::to_string(limits.max_width) + "x" +
                    std::to_string(limits.max_height);
  } else if (result.header.cmyk) {
    result.error = JpegError::kUnsupportedColourSpace;
    result.detail = colorspace == TJCS_CMYK ? "CMYK" : "YCCK";
  }
  return result;
}

JpegDecodeResult decodeJpeg(std::span<const std::uint8_t> bytes, const JpegLimits& limits) {
  JpegDecodeResult result;
  const JpegHeaderResult header = readJpegHeader(bytes, limits);
  result.header = header.header;
  if (!header.ok()) {
    result.error = header.error;
    result.detail = header.detail;
    return result;
  }
  cv::Mat image(header.header.height, header.header.width, CV_8UC3);
  tjhandle handle = decompressor();
  // STOPONWARNING turns libjpeg's "premature end" / "corrupt data" warnings
  // into errors; LIMITSCANS bounds progressive scans (a known CPU-time attack).
  const int flags = TJFLAG_STOPONWARNING | TJFLAG_LIMITSCANS;
  if (tjDecompress2(handle, bytes.data(), static_cast<unsigned long>(bytes.size()), image.data,
                    image.cols, static_cast<int>(image.step[0]), image.rows, TJPF_BGR,
                    flags) != 0) {
    result.error = JpegError::kCorruptData;
    result.detail = tjGetErrorStr2(handle);
    discardDecompressor();
    return result;
  }
  result.image = std::move(image);
  return result;
}

std::vector<std::uint8_t> encodeJpeg(const cv::Mat& image, int quality) {
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 3 && image.channels() != 1)) {
    throw std::invalid_argument("encodeJpeg: need a non-empty CV_8UC3 or CV_8UC1 image");
  }
  if (quality < 1 || quality > 100) {
    throw std::invalid_argument("encodeJpeg: quality must be in 1..100");
  }
  const bool grey = image.channels() == 1;
  tjhandle handle = compressor();
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (tjCompress2(handle, image.data, image.cols, static_cast<int>(image.step[0]), image.rows,
                  grey ? TJPF_GRAY : TJPF_BGR, &buffer, &size, grey ? TJSAMP_GRAY : TJSAMP_420,
                  quality, 0) != 0) {
    tjFree(buffer);
    throw std::runtime_error(std::string("TurboJPEG: ") + tjGetErrorStr2(handle));
  }
  std::vector<std::uint8_t> bytes(buffer, buffer + size);
  tjFree(buffer);
  return bytes;
}

}  // namespace spir
