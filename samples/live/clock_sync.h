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

namespace spir::live {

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
