#pragma once
// Past image records and the bounded store that keeps them (docs/spec.md §3).
//
// A past image record is an image exactly as it arrived (JPEG bytes), its
// capture stamp on the robot clock, the camera that took it and the robot's
// pose at that moment. The store validates every image before keeping it
// (see jpeg.h), keeps records in stamp order, evicts the oldest when a count
// or byte budget is exceeded, and never evicts the record on screen. The
// budgets count the records that are not on screen; the on-screen record is
// held on top of them, so a switch of background never starves the store.
//
// Ownership: records are immutable once stored and handed out as
// shared_ptr<const PastImageRecord>; a caller's pointer stays valid after the
// store evicts the record.
//
// Thread safety: every member function is safe to call concurrently. Inserts
// validate and decode outside the store's lock, then take a writer lock only
// to link the record in; readers (find, newest, snapshot, ...) share a
// reader lock and see either the store before an insert or after it, never
// a half-inserted record.

#include "spir/engine/image_cache.h"
#include "spir/engine/jpeg.h"
#include "spir/engine/pose.h"
#include "spir/engine/pose_history.h"
#include "spir/engine/time.h"
#include "spir/raster/camera.h"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <shared_mutex>
#include <string>
#include <unordered_map>
#include <vector>

namespace spir {

/// Identifies a record for the life of a store; assigned by the store, increasing.
using RecordId = std::uint64_t;

struct PastImageRecord {
  RecordId id = 0;
  RobotTime stamp;                 ///< capture time, robot clock
  std::vector<std::uint8_t> jpeg;  ///< the bytes as received
  JpegHeader header;               ///< size read from the JPEG
  CameraModel camera;              ///< intrinsics for header.width x height
  Pose3 robot_T_camera;            ///< camera mount (C to R)
  Pose3 world_T_robot;             ///< robot pose at `stamp` (R to W)

  Pose3 world_T_camera() const { return world_T_robot * robot_T_camera; }
  std::size_t bytes() const { return jpeg.size(); }
};
using RecordPtr = std::shared_ptr<const PastImageRecord>;

/// An image as it arrives from the robot.
struct ImageMessage {
  RobotTime stamp;
  std::vector<std::uint8_t> jpeg;
  CameraModel camera;
  Pose3 robot_T_camera = Pose3::Identity();
  /// The pose at capture when the robot sends it with the image; when empty
  /// the store looks it up in a PoseHistory at `stamp`.
  std::optional<Pose3> world_T_robot;
};

/// Outcome of RecordStore::insert; everything but kStored is a rejection that
/// leaves the store as it was.
enum class RecordInsert {
  kStored,
  kEmptyImage,          ///< no bytes
  kNotJpeg,             ///< no JPEG magic (a PNG, say)
  kBadHeader,           ///< JPEG header unreadable
  kDimensionsTooLarge,  ///< header declares more than the configured maximum
  kCorruptData,         ///< truncated or corrupt JPEG stream
  kCameraSizeMismatch,  ///< camera model size differs from the JPEG's
  kNonFiniteStamp,
  kNonFinitePose,           ///< world_T_robot or robot_T_camera has NaN/inf
  kNonUnitRotation,         ///< world_T_robot or robot_T_camera not a rigid motion
  kNoPose,                  ///< no pose given and none in the history at the stamp
  kDuplicate,               ///< same stamp and same bytes as a stored record: dropped
  kConflict,                ///< same stamp as a stored record, different bytes
  kTooLarge,                ///< the image alone exceeds the byte budget
  kOlderThanStore,          ///< store full and the image older than all it could evict
  kPoseOutOfRange,          ///< world_T_robot or robot_T_camera farther than 1e6 m
  kFarFuture,               ///< stamped after the pose history's aheadLimit()
  kUnsupportedColourSpace,  ///< a CMYK or YCCK JPEG
};
inline constexpr std::size_t kRecordInsertCount = 18;
static_assert(static_cast<std::size_t>(RecordInsert::kUnsupportedColourSpace) + 1 ==
                  kRecordInsertCount,
              "kRecordInsertCount counts RecordInsert's outcomes");
const char* toString(RecordInsert outcome);

class RecordStore {
 public:
  struct Options {
    std::size_t max_records = 2000;
    std::size_t max_bytes = std::size_t{256} << 20;           ///< JPEG bytes kept
    std::size_t decoded_cache_bytes = std::size_t{96} << 20;  ///< decoded pixels kept
    JpegLimits jpeg;
    /// Cell size (metres) of the ground grid that indexes camera positions.
    double index_cell_size = 4.0;
  };

  struct InsertResult {
    RecordInsert outcome = RecordInsert::kStored;
    RecordId id = 0;     ///< the new record's id when stored
    std::string detail;  ///< human-readable reason, for logs
    bool ok() const { return outcome == RecordInsert::kStored; }
  };

  RecordStore();
  /// Throws std::invalid_argument for a non-positive index_cell_size.
  explicit RecordStore(const Options& options);
  /// A store is shared by reference between threads; it neither copies nor moves.
  RecordStore(const RecordStore&) = delete;
  RecordStore& operator=(const RecordStore&) = delete;

  /// Validates the message (JPEG fully decoded, poses checked, pose looked up
  /// in `poses` when the message has none) and stores it. The decoded image
  /// goes into the decoded cache, so the first render does not decode again.
  InsertResult insert(ImageMessage message, const PoseHistory* poses = nullptr);

  RecordPtr find(RecordId id) const;
  /// The record with the latest stamp, or null when empty.
  RecordPtr newest() const;
  /// All records in stamp order (a consistent copy of the pointers).
  std::vector<RecordPtr> snapshot() const;

  /// Records whose camera centre lies within `radius` metres of `point_W` in
  /// the ground plane (world x, y), found through the grid index without
  /// scanning the store. From each grid cell at most `newest_per_cell` records
  /// are returned, the newest first; the order of the result is deterministic
  /// (cells by row, then newest first).
  std::vector<RecordPtr> near(const Eigen::Vector2d& point_W, double radius,
                              std::size_t newest_per_cell) const;
  std::size_t size() const;
  /// Total JPEG bytes held.
  std::size_t bytes() const;

  /// Marks the record on screen: it is never evicted while marked. Returns
  /// false (and changes nothing) for an id the store does not hold. nullopt
  /// clears the mark (and evicts whatever is then over budget).
  bool setOnScreen(std::optional<RecordId> id);
  std::optional<RecordId> onScreen() const;

  /// The decoded BGR image of a record, from the cache or decoded now; null
  /// for an id the store does not hold. Shared, read-only pixels.
  DecodedImage decoded(RecordId id) const;
  const ImageCache& cache() const { return cache_; }

  std::uint64_t count(RecordInsert outcome) const;
  /// Total of all rejections (every outcome except kStored).
  std::uint64_t rejected() const;
  std::uint64_t evicted() const { return evicted_.load(std::memory_order_relaxed); }
  const Options& options() const { return options_; }

 private:
  InsertResult finish(InsertResult result);
  // insert(): the refusals before the decode (setting the capture pose when
  // there is none), and those under the lock (a stamp already held, or a
  // record that would be the first evicted).
  std::optional<InsertResult> checkMessage(const ImageMessage& message, const PoseHistory* poses,
                                           Pose3& world_T_robot) const;
  std::optional<RecordInsert> refusalLocked(const ImageMessage& message) const;
  struct Usage {
    std::size_t records;
    std::size_t bytes;
  };
  Usage usageLocked() const;  // what counts against the budgets
  bool overBudget(const Usage& usage) const;
  void evictOverBudgetLocked();

  Options options_;
  mutable std::shared_mutex mutex_;
  std::map<RobotTime, RecordPtr> by_stamp_;
  std::unordered_map<RecordId, RecordPtr> by_id_;
  // Ground grid over camera centres; each cell holds its records in stamp order.
  std::unordered_map<std::int64_t, std::vector<RecordPtr>> grid_;
  std::int64_t cellKey(const Eigen::Vector2d& point_W) const;
  void indexLocked(const RecordPtr& record);
  void unindexLocked(const RecordPtr& record);
  std::size_t bytes_ = 0;
  RecordId next_id_ = 1;
  std::optional<RecordId> on_screen_;
  mutable ImageCache cache_;
  std::array<std::atomic<std::uint64_t>, kRecordInsertCount> counts_{};
  std::atomic<std::uint64_t> evicted_{0};
};

}  // namespace spir
