#pragma once
// The operator's commands (docs/spec.md §9) and the bounded history the engine keeps
// of them for prediction.
//
// A command is stamped on the station clock when the operator station sends
// it. It reaches the robot an uplink delay later (robot clock: plus the clock
// offset) and acts through the robot's response model (config.h, Dynamics).
//
// Thread safety: every CommandHistory member function is safe to call
// concurrently (a mutex inside; pushes and the per-frame window copy are
// short).

#include "spir/engine/time.h"

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <optional>
#include <vector>

namespace spir {

/// What the operator asks of the robot.
struct OperatorCommand {
  StationTime stamp;   ///< station clock, when it was sent
  double speed = 0.0;  ///< m/s along robot x (negative: reverse)
  /// Ackermann: bicycle-model front-wheel angle (rad, left positive);
  /// skid-steer: yaw rate (rad/s, counter-clockwise positive).
  double steering = 0.0;
};

/// Why a command was not stored. kStored is success.
enum class CommandInsert {
  kStored,
  kNonFiniteStamp,  ///< stamp is NaN or infinite
  kNonFiniteValue,  ///< speed or steering is NaN or infinite
  kOutOfRange,      ///< |speed| or |steering| beyond the history's limits
  kNotNewer,        ///< stamp not after the newest stored command's
  kCount,           ///< (the number of outcomes, not an outcome)
};
inline constexpr std::size_t kCommandInsertCount = static_cast<std::size_t>(CommandInsert::kCount);
const char* toString(CommandInsert outcome);

class CommandHistory {
 public:
  struct Options {
    std::size_t capacity = 4096;     ///< newest commands kept (>= 1); older ones drop out
    double max_abs_speed = 50.0;     ///< m/s
    double max_abs_steering = 20.0;  ///< rad (Ackermann) or rad/s (skid-steer)
  };

  CommandHistory();
  /// Throws std::invalid_argument for a zero capacity or non-positive limits.
  explicit CommandHistory(const Options& options);

  /// Validates and stores a command; stamps must increase. Returns why it was
  /// not stored, if it was not; the history is then unchanged.
  CommandInsert insert(const OperatorCommand& command);

  /// The commands with stamps in (from, to], preceded by the newest one at or
  /// before `from` (the command in force at `from`), in stamp order, into
  /// `out` (its storage reused).
  void window(StationTime from, StationTime to, std::vector<OperatorCommand>& out) const;

  std::optional<OperatorCommand> newest() const;
  std::size_t size() const;
  /// How many inserts ended with each outcome (kStored included).
  std::uint64_t count(CommandInsert outcome) const;
  /// Total of all rejections (every outcome except kStored).
  std::uint64_t rejected() const;

 private:
  Options options_;
  mutable std::mutex mutex_;
  std::deque<OperatorCommand> commands_;  // by strictly increasing stamp
  std::array<std::atomic<std::uint64_t>, kCommandInsertCount> counts_{};
};

}  // namespace spir
