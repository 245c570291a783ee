#include "spir/engine/record_store.h"

#include "spir/util/check.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace spir {
namespace {

RecordInsert fromJpeg(JpegError error) {
  switch (error) {
    case JpegError::kNone:
      return RecordInsert::kStored;
    case JpegError::kEmpty:
      return RecordInsert::kEmptyImage;
    case JpegError::kNotJpeg:
      return RecordInsert::kNotJpeg;
    case JpegError::kBadHeader:
      return RecordInsert::kBadHeader;
    case JpegError::kDimensionsTooLarge:
      return RecordInsert::kDimensionsTooLarge;
    case JpegError::kCorruptData:
      return RecordInsert::kCorruptData;
    case JpegError::kUnsupportedColourSpace:
      return RecordInsert::kUnsupportedColourSpace;
  }
  return RecordInsert::kCorruptData;
}

RecordInsert fromPose(PoseDefect defect) {
  switch (defect) {
    case PoseDefect::kNone:
      return RecordInsert::kStored;
    case PoseDefect::kNonFinite:
      return RecordInsert::kNonFinitePose;
    case PoseDefect::kNonUnitRotation:
    case PoseDefect::kBadBottomRow:
      return RecordInsert::kNonUnitRotation;
    case PoseDefect::kOutOfRange:
      return RecordInsert::kPoseOutOfRange;
  }
  return RecordInsert::kNonUnitRotation;
}

}  // namespace

const char* toString(RecordInsert outcome) {
  switch (outcome) {
    case RecordInsert::kStored:
      return "stored";
    case RecordInsert::kEmptyImage:
      return "empty image";
    case RecordInsert::kNotJpeg:
      return "not a JPEG";
    case RecordInsert::kBadHeader:
      return "unreadable JPEG header";
    case RecordInsert::kDimensionsTooLarge:
      return "JPEG dimensions beyond the limit";
    case RecordInsert::kCorruptData:
      return "corrupt or truncated JPEG";
    case RecordInsert::kCameraSizeMismatch:
      return "camera model size differs from the image";
    case RecordInsert::kNonFiniteStamp:
      return "stamp is NaN or infinite";
    case RecordInsert::kNonFinitePose:
      return "pose has a NaN or infinite value";
    case RecordInsert::kNonUnitRotation:
      return "pose rotation is not a unit rotation";
    case RecordInsert::kNoPose:
      return "no robot pose at the capture stamp";
    case RecordInsert::kDuplicate:
      return "duplicate image (same stamp and bytes)";
    case RecordInsert::kConflict:
      return "conflicting image (same stamp, other bytes)";
    case RecordInsert::kTooLarge:
      return "image larger than the store's byte budget";
    case RecordInsert::kOlderThanStore:
      return "store full and the image older than all records";
    case RecordInsert::kPoseOutOfRange:
      return "capture pose or camera mount beyond 1e6 m";
    case RecordInsert::kFarFuture:
      return "stamp far ahead of the newest robot state";
    case RecordInsert::kUnsupportedColourSpace:
      return "unsupported JPEG colour space (CMYK or YCCK)";
  }
  return "unknown";
}

RecordStore::RecordStore() : RecordStore(Options{}) {}

RecordStore::RecordStore(const Options& options)
    : options_(options), cache_(options.decoded_cache_bytes) {
  if (!(options.index_cell_size > 0.0) || !std::isfinite(options.index_cell_size)) {
    throw std::invalid_argument("RecordStore: index_cell_size must be a positive number");
  }
}

RecordStore::InsertResult RecordStore::finish(InsertResult result) {
  counts_[static_cast<std::size_t>(result.outcome)].fetch_add(1, std::memory_order_relaxed);
  if (result.detail.empty()) result.detail = toString(result.outcome);
  return result;
}

namespace {

// The image against its camera model: the decoded size must be the model's.
std::optional<RecordStore::InsertResult> checkDecoded(const ImageMessage& message,
                                                      const JpegDecodeResult& decoded) {
  if (!decoded.ok()) {
    std::string detail = toString(decoded.error);
    if (!decoded.detail.empty()) detail += ": " + decoded.detail;
    return RecordStore::InsertResult{fromJpeg(decoded.error), 0, detail};
  }
  if (message.camera.width() != decoded.header.width ||
      message.camera.height() != decoded.header.height) {
    return RecordStore::InsertResult{RecordInsert::kCameraSizeMismatch, 0,
                                     "camera " + std::to_string(message.camera.width()) + "x" +
                                         std::to_string(message.camera.height()) + ", image " +
                                         std::to_string(decoded.header.width) + "x" +
                                         std::to_string(decoded.header.height)};
  }
  return std::nullopt;
}

}  // namespace

std::optional<RecordStore::InsertResult> RecordStore::checkMessage(const ImageMessage& message,
                                                                   const PoseHistory* poses,
                                                                   Pose3& world_T_robot) const {
  if (!isFinite(message.stamp)) return InsertResult{RecordInsert::kNonFiniteStamp, 0, {}};
  if (message.jpeg.size() > options_.max_bytes) return InsertResult{RecordInsert::kTooLarge, 0, {}};
  // One image stamped 1e9 s would stay the newest, and the background, for good.
  if (const std::optional<RobotTime> limit = poses ? poses->aheadLimit() : std::nullopt;
      limit && message.stamp > *limit) {
    return InsertResult{RecordInsert::kFarFuture, 0, {}};
  }
  if (const PoseDefect d = checkPose(message.robot_T_camera); d != PoseDefect::kNone) {
    return InsertResult{fromPose(d), 0, std::string("camera mount: ") + toString(d)};
  }
  if (message.world_T_robot) {
    if (const PoseDefect d = checkPose(*message.world_T_robot); d != PoseDefect::kNone) {
      return InsertResult{fromPose(d), 0, std::string("world_T_robot: ") + toString(d)};
    }
    world_T_robot = *message.world_T_robot;
    return std::nullopt;
  }
  const StateQuery query = poses ? poses->at(message.stamp) : StateQuery{StateLookup::kEmpty, {}};
  if (!query.ok()) {
    return InsertResult{RecordInsert::kNoPose, 0,
                        std::string("no pose at the capture stamp: ") + toString(query.status)};
  }
  world_T_robot = query.state.world_T_robot;
  return std::nullopt;
}

std::optional<RecordInsert> RecordStore::refusalLocked(const ImageMessage& message) const {
  if (auto it = by_stamp_.find(message.stamp); it != by_stamp_.end()) {
    return it->second->jpeg == message.jpeg ? RecordInsert::kDuplicate : RecordInsert::kConflict;
  }
  // Dry run of the eviction, oldest first, with the new record in its place:
  // if the new record itself would be the first to go, refuse it and keep all.
  Usage usage = usageLocked();
  usage.records += 1;
  usage.bytes += message.jpeg.size();
  for (auto it = by_stamp_.begin(); overBudget(usage); ++it) {
    if (it == by_stamp_.end() || message.stamp < it->first) return RecordInsert::kOlderThanStore;
    if (it->second->id == on_screen_) continue;
    usage.records -= 1;
    usage.bytes -= it->second->bytes();
  }
  return std::nullopt;
}

RecordStore::InsertResult RecordStore::insert(ImageMessage message, const PoseHistory* poses) {
  // Cheap checks first, then the decode, all outside the lock.
  Pose3 world_T_robot;
  if (auto refused = checkMessage(message, poses, world_T_robot)) return finish(*refused);
  JpegDecodeResult decoded = decodeJpeg(message.jpeg, options_.jpeg);
  if (auto refused = checkDecoded(message, decoded)) return finish(*refused);

  std::unique_lock lock(mutex_);
  if (const std::optional<RecordInsert> refused = refusalLocked(message)) {
    return finish({*refused, 0, {}});
  }
  auto record = std::make_shared<PastImageRecord>(
      PastImageRecord{next_id_++, message.stamp, std::move(message.jpeg), decoded.header,
                      message.camera, message.robot_T_camera, world_T_robot});
  const RecordId id = record->id;
  bytes_ += record->bytes();
  by_stamp_.emplace(record->stamp, record);
  indexLocked(record);
  by_id_.emplace(id, std::move(record));
  evictOverBudgetLocked();
  lock.unlock();

  cache_.put(id, std::make_shared<const cv::Mat>(std::move(decoded.image)));
  return finish({RecordInsert::kStored, id, {}});
}

RecordStore::Usage RecordStore::usageLocked() const {
  Usage usage{by_stamp_.size(), bytes_};
  if (on_screen_) {
    // The on-screen record is held in addition to the budgets.
    const auto it = by_id_.find(*on_screen_);
    usage.records -= 1;
    usage.bytes -= it->second->bytes();
  }
  return usage;
}

bool RecordStore::overBudget(const Usage& usage) const {
  return usage.records > options_.max_records || usage.bytes > options_.max_bytes;
}

void RecordStore::evictOverBudgetLocked() {
  Usage usage = usageLocked();
  for (auto it = by_stamp_.begin(); it != by_stamp_.end() && overBudget(usage);) {
    if (it->second->id == on_screen_) {
      ++it;
      continue;
    }
    const RecordId id = it->second->id;
    usage.records -= 1;
    usage.bytes -= it->second->bytes();
    bytes_ -= it->second->bytes();
    unindexLocked(it->second);
    by_id_.erase(id);
    it = by_stamp_.erase(it);
    cache_.erase(id);
    evicted_.fetch_add(1, std::memory_order_relaxed);
  }
}

RecordPtr RecordStore::find(RecordId id) const {
  std::shared_lock lock(mutex_);
  auto it = by_id_.find(id);
  return it == by_id_.end() ? nullptr : it->second;
}

RecordPtr RecordStore::newest() const {
  std::shared_lock lock(mutex_);
  return by_stamp_.empty() ? nullptr : by_stamp_.rbegin()->second;
}

std::vector<RecordPtr> RecordStore::snapshot() const {
  std::shared_lock lock(mutex_);
  std::vector<RecordPtr> records;
  records.reserve(by_stamp_.size());
  for (const auto& [stamp, record] : by_stamp_) records.push_back(record);
  return records;
}

namespace {

Eigen::Vector2d groundPosition(const PastImageRecord& record) {
  return record.world_T_camera().translation().head<2>();
}

std::int64_t packCell(std::int64_t ix, std::int64_t iy) {
  return (ix << 32) ^ (iy & 0xFFFFFFFF);
}

}  // namespace

std::int64_t RecordStore::cellKey(const Eigen::Vector2d& point_W) const {
  const double c = options_.index_cell_size;
  return packCell(static_cast<std::int64_t>(std::floor(point_W.x() / c)),
                  static_cast<std::int64_t>(std::floor(point_W.y() / c)));
}

void RecordStore::indexLocked(const RecordPtr& record) {
  std::vector<RecordPtr>& cell = grid_[cellKey(groundPosition(*record))];
  // Records mostly arrive in stamp order: this is usually a push_back.
  const auto at = std::upper_bound(cell.begin(), cell.end(), record->stamp,
                                   [](RobotTime t, const RecordPtr& r) { return t < r->stamp; });
  cell.insert(at, record);
}

void RecordStore::unindexLocked(const RecordPtr& record) {
  const auto cell_it = grid_.find(cellKey(groundPosition(*record)));
  std::vector<RecordPtr>& cell = cell_it->second;
  cell.erase(std::find(cell.begin(), cell.end(), record));
  if (cell.empty()) grid_.erase(cell_it);
}

std::vector<RecordPtr> RecordStore::near(const Eigen::Vector2d& point_W, double radius,
                                         std::size_t newest_per_cell) const {
  std::vector<RecordPtr> found;
  if (!(radius >= 0.0) || !point_W.allFinite()) return found;
  const double c = options_.index_cell_size;
  const auto lo = ((point_W.array() - radius) / c).floor().cast<std::int64_t>().eval();
  const auto hi = ((point_W.array() + radius) / c).floor().cast<std::int64_t>().eval();
  const double radius2 = radius * radius;
  const auto take = [&](const std::vector<RecordPtr>& cell) {
    std::size_t taken = 0;
    for (auto it = cell.rbegin(); it != cell.rend() && taken < newest_per_cell; ++it) {
      if ((groundPosition(**it) - point_W).squaredNorm() <= radius2) {
        found.push_back(*it);
        ++taken;
      }
    }
  };
  std::shared_lock lock(mutex_);
  const double cells = static_cast<double>(hi.x() - lo.x() + 1) * (hi.y() - lo.y() + 1);
  if (cells > static_cast<double>(grid_.size())) {
    for (const auto& [key, cell] : grid_) take(cell);  // a disc larger than the data
  } else {
    for (std::int64_t iy = lo.y(); iy <= hi.y(); ++iy) {
      for (std::int64_t ix = lo.x(); ix <= hi.x(); ++ix) {
        const auto cell_it = grid_.find(packCell(ix, iy));
        if (cell_it != grid_.end()) take(cell_it->second);
      }
    }
  }
  return found;
}

std::size_t RecordStore::size() const {
  std::shared_lock lock(mutex_);
  return by_stamp_.size();
}

std::size_t RecordStore::bytes() const {
  std::shared_lock lock(mutex_);
  return bytes_;
}

bool RecordStore::setOnScreen(std::optional<RecordId> id) {
  std::unique_lock lock(mutex_);
  if (id && by_id_.find(*id) == by_id_.end()) return false;
  on_screen_ = id;
  evictOverBudgetLocked();
  return true;
}

std::optional<RecordId> RecordStore::onScreen() const {
  std::shared_lock lock(mutex_);
  return on_screen_;
}

DecodedImage RecordStore::decoded(RecordId id) const {
  if (DecodedImage hit = cache_.find(id)) return hit;
  const RecordPtr record = find(id);
  if (!record) return nullptr;
  // Decoding happens outside every lock; the record's bytes are immutable.
  JpegDecodeResult result = decodeJpeg(record->jpeg, options_.jpeg);
  SPIR_CHECK_EQ(toString(result.error),
                std::string(toString(JpegError::kNone)));  // validated at insert
  auto image = std::make_shared<const cv::Mat>(std::move(result.image));
  cache_.put(id, image);
  return image;
}

std::uint64_t RecordStore::count(RecordInsert outcome) const {
  return counts_[static_cast<std::size_t>(outcome)].load(std::memory_order_relaxed);
}

std::uint64_t RecordStore::rejected() const {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < kRecordInsertCount; ++i) total += counts_[i].load();
  return total;
}

}  // namespace spir
