#pragma once
// The robot-minus-station clock offset, estimated over the link by a round
// trip (NTP's on-wire exchange, RFC 5905 §8): the station sends a probe at t1
// (station clock); the robot stamps its arrival t2 and its reply t3 (robot
// clock); the reply arrives at t4 (station clock). Then
//   offset = ((t2 - t1) + (t3 - t4)) / 2     (robot minus station)
//   delay  = (t4 - t1) - (t3 - t2)           (the round trip's time on the wire)
// and the estimate is the offset of the sample with the least delay among the
// last `window` (the one least disturbed by queueing). Its error is at most
// half that delay, and is exactly (downlink - uplink) / 2 when the two
// directions' delays differ: an exchange cannot see an asymmetric link.
//
// A reply from another robot session (a restarted robot process, whose clock
// may differ) starts the window afresh.
//
// Not thread-safe: one thread feeds and reads it.
#include <spir/engine/time.h>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <utility>

namespace spir::live {

/// How the station places the robot's stamps on its own clock
/// (docs/live-link.md, "The clock"):
///   kSynced  the robot's stamps are wall-clock time, its clock kept in step
///            with the station's by NTP/chrony or PTP, as ROS 2 deployments
///            do: the offset is the station's own wall clock minus its steady
///            clock, and the DelayEnvelope checks the assumption;
///   kProbe   spir's round-trip exchange (ClockSync), which only spir_robot
///            answers;
///   kAuto    kProbe once a reply comes; kSynced when none has come
///            kAutoWait s after the robot's first data (and kProbe again if
///            one comes later).
enum class ClockPolicy { kAuto, kSynced, kProbe };
inline constexpr double kAutoWait = 1.5;  ///< s
/// "auto", "synced", "probe"; throws std::invalid_argument otherwise.
ClockPolicy clockPolicyNamed(const std::string& name);
const char* toString(ClockPolicy policy);

/// kSynced's offset (robot minus station): the station's wall clock minus
/// its steady clock, read now.
ClockOffset wallClockOffset();

/// The passive check of a clock offset: the lower envelope, over the last
/// `window` seconds, of (arrival - stamp) with the stamp placed on the
/// station clock. The least-delayed sample bounds the error: a negative
/// lowest delay means the robot's clock runs ahead of the offset by at least
/// that much; one beyond a threshold means a slow link or a robot clock
/// behind. Not thread-safe.
class DelayEnvelope {
 public:
  explicit DelayEnvelope(double window = 10.0) : window_(window) {}
  /// The most samples kept (a flood of ever larger delays keeps them all).
  static constexpr std::size_t kMaxSamples = 10000;
  /// One arrival at station time `arrival` (s) of a stamp that the offset
  /// places at `stamp_on_station` (s).
  void add(double arrival, double stamp_on_station);
  /// The lowest delay in the window; empty before any sample.
  std::optional<double> lowest() const;
  std::uint64_t samples() const { return samples_; }
  void clear() { window_samples_.clear(); }

 private:
  double window_;
  // (arrival, delay), delays increasing: the window's minimum is the front.
  std::deque<std::pair<double, double>> window_samples_;
  std::uint64_t samples_ = 0;
};

/// What the operator is told about a lowest delay: empty when it lies in
/// [-tolerance, max_delay], else a one-line warning.
std::string clockWarning(std::optional<double> lowest, double max_delay, double tolerance = 0.005);

struct ClockSample {
  double offset = 0.0;  ///< s, robot minus station
  double delay = 0.0;   ///< s, the round trip without the robot's hold
};

class ClockSync {
 public:
  explicit ClockSync(std::size_t window = 16) : window_(window == 0 ? 1 : window) {}

  /// One exchange; false (and counted in refused()) when the stamps cannot
  /// be a round trip: non-finite, the reply before the probe on either clock,
  /// or a delay below -1 ms.
  bool add(std::uint64_t session, double t1, double t2, double t3, double t4);

  /// The estimate; empty until a first exchange.
  std::optional<ClockOffset> offset() const;
  /// The least-delay sample the estimate comes from.
  std::optional<ClockSample> best() const;
  std::uint64_t accepted() const { return accepted_; }
  std::uint64_t refused() const { return refused_; }
  /// Robot sessions seen (a new one restarts the window).
  std::uint64_t sessions() const { return sessions_; }

 private:
  std::size_t window_;
  std::deque<ClockSample> samples_;
  std::optional<std::uint64_t> session_;
  std::uint64_t accepted_ = 0;
  std::uint64_t refused_ = 0;
  std::uint64_t sessions_ = 0;
};

}  // namespace spir::live
