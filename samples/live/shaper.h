#pragma once
// The robot's side of a narrow link, shaped in the robot process (this
// kernel has no netem): what the robot publishes leaves DDS when the
// project's link model (spir/engine/link_model.h) says it would arrive, so a
// station on loopback receives it as it would over that link.
//
//   states   a LinkChannel with the link's pose settings (interval, bit rate,
//            delay, jitter, loss, bursts, reordering, duplicates, outages).
//   images   captured no more often than the link's image interval, JPEG at
//            its quality, then one at a time onto a transmitter at the link's
//            bit rate. The transmitter holds at most one waiting image: a
//            newer capture replaces it (counted as superseded), as the DDS
//            writer's keep-last-1 does, so a saturated link delivers the
//            newest image late rather than a queue of old ones. What leaves
//            the transmitter takes the image channel's delay, jitter, loss
//            and outages.
//   replies  the clock exchange's replies take the pose channel's fixed
//            delay, without its interval, loss or jitter.
//   inbound  commands and clock probes from the station take the link's
//            command delay before the robot acts on them (Downlink).
//
// Times are seconds of the robot's run (0 at its start), not wire stamps.
// Not thread-safe: the robot's loop drives it.
#include <spir/log/link_model.h>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>

namespace spir::live {

/// Something to publish when its time comes.
using Send = std::function<void()>;

struct ShaperStats {
  ChannelStats states;
  ChannelStats images;               ///< after the transmitter
  std::uint64_t images_offered = 0;  ///< captures handed to the transmitter
  std::uint64_t images_superseded = 0;
  std::uint64_t replies = 0;
};

class Uplink {
 public:
  /// Throws std::invalid_argument for a link the channels refuse.
  Uplink(const LinkSettings& link, std::uint64_t seed);

  /// A state of `bytes` offered at run time t (non-decreasing).
  void offerState(double t, std::size_t bytes, Send send);
  /// True when an image captured at t would pass the link's image interval.
  bool wantsImage(double t) const;
  /// A captured image of `bytes` at t (after wantsImage said yes).
  void offerImage(double t, std::size_t bytes, Send send);
  /// A clock reply at t.
  void offerReply(double t, Send send);

  /// Runs the transmitter to t and every send due by t, in arrival order.
  void run(double t);
  /// The earliest time something is due (for the loop's sleep).
  std::optional<double> nextDue() const;

  const ShaperStats& stats() const;

 private:
  void schedule(double at, Send send);

  LinkSettings link_;
  LinkChannel states_;
  LinkChannel images_;  // delay, loss and outages; the transmitter does interval and rate
  std::optional<double> last_capture_;
  struct Waiting {
    double t = 0.0;
    std::size_t bytes = 0;
    Send send;
  };
  std::optional<Waiting> waiting_;  // the one image waiting for the transmitter
  double transmitter_free_ = 0.0;
  std::multimap<double, Send> due_;  // by arrival; equal times keep their order
  mutable ShaperStats stats_;
};

/// What the robot does with a message from the station, at its arrival (s).
using Act = std::function<void(double arrival)>;

/// Messages from the station held for the link's command delay.
class Downlink {
 public:
  explicit Downlink(double delay_s) : delay_(delay_s) {}
  void received(double t, Act act) { held_.emplace_back(t + delay_, std::move(act)); }
  /// Acts on everything whose delay has passed by t, in order, each at its
  /// own arrival time.
  void run(double t);

 private:
  double delay_;
  std::deque<std::pair<double, Act>> held_;
};

}  // namespace spir::live
