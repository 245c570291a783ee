#pragma once
// A small least-recently-used cache of decoded images, bounded in bytes.
//
// Images are handed out as shared pointers to const cv::Mat: a caller may keep
// one as long as it likes (eviction only drops the cache's reference) but must
// not write into it; clone() it first.
//
// Thread safety: every member function is safe to call concurrently (one
// mutex; no decoding or copying of pixels happens under it).

#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>

namespace spir {

using DecodedImage = std::shared_ptr<const cv::Mat>;

class ImageCache {
 public:
  explicit ImageCache(std::size_t max_bytes);

  /// The image stored under key, marked as most recently used; null if absent.
  DecodedImage find(std::uint64_t key);
  /// Stores (or replaces) an image, then drops least recently used images
  /// until the total is within the budget. An image larger than the whole
  /// budget is not kept.
  void put(std::uint64_t key, DecodedImage image);
  void erase(std::uint64_t key);

  std::size_t bytes() const;
  std::size_t size() const;
  std::uint64_t hits() const;
  std::uint64_t misses() const;

  /// Pixel bytes of an image (what the budget counts).
  static std::size_t imageBytes(const cv::Mat& image) { return image.total() * image.elemSize(); }

 private:
  struct Entry {
    std::uint64_t key;
    DecodedImage image;
    std::size_t bytes;
  };
  void eraseLocked(std::unordered_map<std::uint64_t, std::list<Entry>::iterator>::iterator it);

  const std::size_t max_bytes_;
  mutable std::mutex mutex_;
  std::list<Entry> lru_;  // front = most recently used
  std::unordered_map<std::uint64_t, std::list<Entry>::iterator> index_;
  std::size_t bytes_ = 0;
  std::uint64_t hits_ = 0;
  std::uint64_t misses_ = 0;
};

}  // namespace spir
