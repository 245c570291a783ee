#include "spir/engine/image_cache.h"

namespace spir {

ImageCache::ImageCache(std::size_t max_bytes) : max_bytes_(max_bytes) {}

DecodedImage ImageCache::find(std::uint64_t key) {
  std::lock_guard lock(mutex_);
  auto it = index_.find(key);
  if (it == index_.end()) {
    ++misses_;
    return nullptr;
  }
  ++hits_;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->image;
}

void ImageCache::put(std::uint64_t key, DecodedImage image) {
  if (!image) return;
  const std::size_t size = imageBytes(*image);
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(key); it != index_.end()) eraseLocked(it);
  if (size > max_bytes_) return;
  lru_.push_front({key, std::move(image), size});
  index_[key] = lru_.begin();
  bytes_ += size;
  while (bytes_ > max_bytes_) eraseLocked(index_.find(lru_.back().key));
}

void ImageCache::erase(std::uint64_t key) {
  std::lock_guard lock(mutex_);
  if (auto it = index_.find(key); it != index_.end()) eraseLocked(it);
}

void ImageCache::eraseLocked(
    std::unordered_map<std::uint64_t, std::list<Entry>::iterator>::iterator it) {
  bytes_ -= it->second->bytes;
  lru_.erase(it->second);
  index_.erase(it);
}

std::size_t ImageCache::bytes() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

std::size_t ImageCache::size() const {
  std::lock_guard lock(mutex_);
  return index_.size();
}

std::uint64_t ImageCache::hits() const {
  std::lock_guard lock(mutex_);
  return hits_;
}

std::uint64_t ImageCache::misses() const {
  std::lock_guard lock(mutex_);
  return misses_;
}

}  // namespace spir
