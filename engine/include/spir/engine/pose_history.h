#pragma once
// PoseHistory: the robot's recent states on the robot clock (docs/spec.md §2, §3).
//
// Samples arrive over a delayed, lossy link: late, out of order, duplicated,
// sometimes garbage. The history keeps a bounded time span of them sorted by
// stamp, rejects what it cannot trust with a reason, counts every rejection,
// is not frozen by one far-future stamp (a sample more than max_jump ahead of
// the newest, or of the receiver's estimate of the robot's time now when that
// is later, is refused; a run of switch_after consistent samples ahead of
// the held timeline is a clock jump and replaces it, and so does a run behind
// a timeline that holds fewer samples than that),
// and answers queries inside the span by SE(3) interpolation. A query outside
// the held span returns an explicit out-of-range status, never an
// extrapolation.
//
// Thread safety: every member function is safe to call concurrently (a
// reader-writer lock inside; readers do not block each other).

#include "spir/engine/pose.h"
#include "spir/engine/time.h"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <limits>
#include <optional>
#include <shared_mutex>

namespace spir {

/// One sample of the robot's state.
struct RobotState {
  RobotTime stamp;                          ///< robot clock
  Pose3 world_T_robot = Pose3::Identity();  ///< R to W
  double speed = 0.0;                       ///< m/s along robot x (negative when reversing)
  double steering = 0.0;                    ///< rad, bicycle-model front wheel angle, left positive
  double yaw_rate = 0.0;                    ///< rad/s about robot z (skid-steer robots report this)
};

/// The state at `stamp` between two samples a and b (a.stamp < b.stamp):
/// SE(3) (screw) interpolation of the pose, linear interpolation of speed,
/// steering and yaw rate; `stamp` outside [a, b] extrapolates. Pure.
RobotState interpolateState(const RobotState& a, const RobotState& b, RobotTime stamp);

/// Why a sample was not stored. kStored is success.
enum class StateInsert {
  kStored,
  kDuplicate,        ///< same stamp and same values as a stored sample: dropped
  kConflict,         ///< same stamp as a stored sample but different values
  kTooOld,           ///< older than (newest stamp - span)
  kNonFiniteStamp,   ///< stamp is NaN or infinite
  kNonFinitePose,    ///< pose has a NaN or infinity
  kNonUnitRotation,  ///< rotation not orthonormal (or bad homogeneous row)
  kNonFiniteValue,   ///< speed, steering or yaw rate is NaN or infinite
  kOutOfRange,       ///< position beyond 1e6 m, or |speed|, |steering|, |yaw rate| beyond 1e3
  kFarFuture,        ///< after aheadLimit(): max_jump past the newest sample or expectNow()
};
inline constexpr std::size_t kStateInsertCount = 10;
static_assert(static_cast<std::size_t>(StateInsert::kFarFuture) + 1 == kStateInsertCount,
              "kStateInsertCount counts StateInsert's outcomes");
const char* toString(StateInsert outcome);

/// Status of a query.
enum class StateLookup {
  kOk,
  kEmpty,         ///< nothing stored
  kBeforeOldest,  ///< earlier than the oldest stored sample
  kAfterNewest,   ///< later than the newest stored sample (would need extrapolation)
};
const char* toString(StateLookup status);

struct StateQuery {
  StateLookup status = StateLookup::kEmpty;
  RobotState state;  ///< valid only when ok()
  bool ok() const { return status == StateLookup::kOk; }
};

class PoseHistory {
 public:
  struct Options {
    /// Samples older than (newest - span) are dropped and refused.
    Seconds span{60.0};
    /// A sample more than this ahead of the newest stored one is refused
    /// (kFarFuture): one stamp of 1e9 s must not make every later one "too old".
    Seconds max_jump{10.0};
    /// This many consecutive samples far ahead of the held timeline, each
    /// within max_jump of the one before, are a clock jump: the history is
    /// replaced by them (switches() counts it). A run older than the span
    /// replaces only a history of fewer samples than that (a far-future
    /// first sample); a held history is never rewound by a flush of old
    /// data, so a robot clock that goes back needs a new history. Any sample
    /// on the held timeline breaks a run. >= 1.
    std::size_t switch_after = 25;
  };

  PoseHistory();
  explicit PoseHistory(const Options& options);

  /// Validates and stores a sample in stamp order. Returns why it was not
  /// stored, if it was not; the history is then unchanged.
  StateInsert insert(const RobotState& state);

  /// The state at `stamp`: SE(3) (screw) interpolation of the pose between the
  /// two neighbouring samples, linear interpolation of speed, steering and yaw
  /// rate. Exact at sample stamps and at the ends of the span.
  StateQuery at(RobotTime stamp) const;

  /// The receiver's estimate of the robot's time now: its station clock
  /// through the clock offset (Engine::renderFrame gives it every frame).
  /// A sample is far-future only beyond max_jump after the later of this and
  /// the newest sample: after an outage longer than max_jump the robot's
  /// clock has moved on with the station's, and its first sample is no jump.
  void expectNow(RobotTime robot_now);
  /// The latest stamp insert() now takes as on the held timeline (empty
  /// while the history is empty: any stamp).
  std::optional<RobotTime> aheadLimit() const;

  std::optional<RobotState> newest() const;
  std::optional<RobotState> oldest() const;
  std::size_t size() const;

  /// How many inserts ended with each outcome (kStored included).
  std::uint64_t count(StateInsert outcome) const;
  /// Total of all rejections (every outcome except kStored).
  std::uint64_t rejected() const;
  const Options& options() const { return options_; }
  /// How many times a clock jump replaced the held samples.
  std::uint64_t switches() const { return switches_.load(); }

 private:
  // Under the writer lock: true when `state` lies off the held timeline
  // (outcome says why, or kStored when it completed a clock jump).
  bool offTimeline(const RobotState& state, StateInsert& outcome);
  RobotTime aheadLimitLocked() const;  // under either lock, samples_ not empty

  Options options_;
  mutable std::shared_mutex mutex_;
  std::deque<RobotState> samples_;  // sorted by stamp, unique stamps
  std::deque<RobotState> jumped_;   // a run of samples off the held timeline, in arrival order
  std::atomic<std::uint64_t> switches_{0};
  std::atomic<double> expected_now_{-std::numeric_limits<double>::infinity()};  // s, robot time
  std::array<std::atomic<std::uint64_t>, kStateInsertCount> counts_{};
};

}  // namespace spir
