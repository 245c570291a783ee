#pragma once
// Time on two named clocks (docs/spec.md §2).
//
//  * RobotClock: the robot's clock. Every stamp that arrives over the link (an
//    image's capture time, a pose sample) is a RobotTime. It has no now(): the
//    operator station cannot read the robot's clock.
//  * StationClock: the operator station's monotonic clock (std::chrono's
//    steady_clock, in double seconds). Display frames are scheduled on it.
//
// The two time_point types do not convert into each other; crossing clocks
// takes an explicit ClockOffset. Durations on either clock are `Seconds`.
// All types here are plain values and thread-safe to copy.

#include <chrono>
#include <cmath>

namespace spir {

/// A duration in seconds (double), valid on either clock.
using Seconds = std::chrono::duration<double>;

/// The robot's clock; stamps are seconds since an epoch the robot chose.
struct RobotClock {
  using rep = double;
  using period = std::ratio<1>;
  using duration = Seconds;
  using time_point = std::chrono::time_point<RobotClock, Seconds>;
  static constexpr bool is_steady = false;
};

/// The operator station's monotonic clock, in double seconds.
struct StationClock {
  using rep = double;
  using period = std::ratio<1>;
  using duration = Seconds;
  using time_point = std::chrono::time_point<StationClock, Seconds>;
  static constexpr bool is_steady = true;
  /// Current station time (steady_clock since its epoch). Thread-safe.
  static time_point now() {
    return time_point(
        std::chrono::duration_cast<Seconds>(std::chrono::steady_clock::now().time_since_epoch()));
  }
};

using RobotTime = RobotClock::time_point;
using StationTime = StationClock::time_point;

/// A robot-clock stamp from seconds since the robot's epoch.
constexpr RobotTime robotTime(double seconds) {
  return RobotTime(Seconds(seconds));
}
/// A station-clock time from seconds since the station clock's epoch.
constexpr StationTime stationTime(double seconds) {
  return StationTime(Seconds(seconds));
}
/// Seconds since the clock's epoch.
template <class Clock>
constexpr double toSeconds(std::chrono::time_point<Clock, Seconds> t) {
  return t.time_since_epoch().count();
}
/// True when the stamp is a finite number of seconds.
template <class Clock>
bool isFinite(std::chrono::time_point<Clock, Seconds> t) {
  return std::isfinite(toSeconds(t));
}

/// The explicit link between the two clocks: robot = station + offset.
/// Estimating it (NTP-like exchange, or a fixed value in a simulation) is the
/// caller's job; this type only makes the conversion visible.
class ClockOffset {
 public:
  constexpr ClockOffset() = default;
  constexpr explicit ClockOffset(Seconds robot_minus_station)
      : robot_minus_station_(robot_minus_station) {}

  constexpr RobotTime toRobot(StationTime t) const {
    return RobotTime(t.time_since_epoch() + robot_minus_station_);
  }
  constexpr StationTime toStation(RobotTime t) const {
    return StationTime(t.time_since_epoch() - robot_minus_station_);
  }
  constexpr Seconds robotMinusStation() const { return robot_minus_station_; }

 private:
  Seconds robot_minus_station_{0.0};
};

}  // namespace spir
