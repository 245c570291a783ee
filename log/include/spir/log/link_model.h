#pragma once
// A deterministic, seeded model of the robot-to-operator link (docs/spec.md §7).
//
// Each stream (images, poses) is a channel: the robot offers messages at robot
// times; the channel sends at most one every `interval`, serialises them at a
// bit rate, delays them, and may lose (independently and in Gilbert bursts),
// reorder, duplicate or black them out. It answers what the operator side
// receives and when, on the station clock (robot time minus the clock
// offset). Random draws come from a 64-bit Mersenne Twister with a fixed seed
// and are turned into numbers by this file's own arithmetic, so a seed gives
// the same deliveries on every platform.
//
// Thread safety: a channel or model is not safe for concurrent use; each is
// driven by one thread (the simulator's). Presets are pure functions.

#include "spir/engine/time.h"

#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace spir {

/// Gilbert two-state burst loss, one step per sent message: everything sent
/// in the bad state is lost. Mean burst length 1 / p_leave; long-run share of
/// bad messages p_enter / (p_enter + p_leave).
struct BurstLoss {
  double p_enter = 0.0;  ///< good -> bad
  double p_leave = 1.0;  ///< bad -> good
};

/// Everything offered in [begin, end) is lost.
struct OutageWindow {
  RobotTime begin;
  RobotTime end;
};

/// s: the longest interval, latency, jitter or extra delay a channel takes.
inline constexpr double kMaxLinkSeconds = 86400.0;

struct StreamSettings {
  Seconds interval{0.0};          ///< least time between two sent messages (0: send all)
  Seconds latency{0.0};           ///< fixed one-way delay after transmission
  double bit_rate = 0.0;          ///< bit/s; > 0 adds bytes * 8 / bit_rate, queued FIFO
  Seconds jitter{0.0};            ///< extra delay, uniform in [0, jitter]
  double loss = 0.0;              ///< independent loss probability per sent message
  BurstLoss burst;                ///< burst loss on top
  double reorder = 0.0;           ///< probability that a message is held back...
  Seconds reorder_delay{0.3};     ///< ...by this much more, so later ones overtake it
  double duplicate = 0.0;         ///< probability of a second copy...
  Seconds duplicate_delay{0.05};  ///< ...arriving up to this much after the first
  std::vector<OutageWindow> outages;
};

struct LinkSettings {
  std::string name = "custom";
  StreamSettings images;
  StreamSettings poses;
  int jpeg_quality = 50;  ///< images are re-encoded at this quality before sending
  ClockOffset clock;      ///< robot = station + offset
  /// The uplink: how long an operator command takes to reach the robot (fixed,
  /// lossless). The paper gives none; its presets assume the data delay.
  Seconds command_delay{0.0};
};

/// A fault of the robot's clock, not the link's: every message the robot
/// stamps at or after `at` (its time before the step) carries a stamp `by`
/// seconds later. The link model does not apply it; whoever makes the
/// messages does (the replay, the soak).
struct ClockJump {
  RobotTime at;
  Seconds by{0.0};
  RobotTime apply(RobotTime stamp) const { return stamp >= at ? stamp + by : stamp; }
};

/// A link with faults, as a scenario file gives it (link_scenario.h,
/// parseLinkScenario).
struct LinkScenario {
  LinkSettings link;
  std::optional<ClockJump> clock_jump;
};

/// "paper-spir" and "paper-front" (the paper's Table 1: image interval 1.4 s /
/// 0.7 s, image delay 1.9 s / 1.2 s, JPEG quality 50 / 15, poses every 0.02 s
/// delayed 0.5 s; commands delayed 0.5 s) and "ideal" (everything, at once,
/// quality 90). Throws
/// std::invalid_argument naming the known presets for any other name.
LinkSettings linkPreset(std::string_view name);
std::vector<std::string> linkPresetNames();

enum class Stream { kImages, kPoses };

struct Delivery {
  RobotTime sent;       ///< when the robot sent it (its offer time)
  StationTime arrival;  ///< when the operator station receives it
  bool duplicate = false;
};

struct ChannelStats {
  std::uint64_t offered = 0;     ///< messages the robot had
  std::uint64_t sent = 0;        ///< passed the interval gate
  std::uint64_t lost = 0;        ///< sent but never delivered (loss, burst or outage)
  std::uint64_t duplicated = 0;  ///< extra copies delivered
  std::uint64_t reordered = 0;   ///< arrived before an earlier-sent message
  std::uint64_t delivered = 0;   ///< deliveries, copies included
};

class LinkChannel {
 public:
  /// Throws std::invalid_argument for probabilities outside [0, 1], times
  /// outside [0, kMaxLinkSeconds], a negative or non-finite bit rate, or an
  /// outage that does not end after it begins.
  LinkChannel(const StreamSettings& settings, std::uint64_t seed, ClockOffset clock = {});

  /// The robot offers a message of `bytes` at robot time `t` (non-decreasing
  /// across calls). Returns its deliveries: none (not sent, or lost), one, or
  /// two (a duplicate).
  std::vector<Delivery> offer(RobotTime t, std::size_t bytes);

  const ChannelStats& stats() const { return stats_; }
  const StreamSettings& settings() const { return settings_; }

 private:
  double uniform();  // [0, 1), from 53 random bits

  StreamSettings settings_;
  ClockOffset clock_;
  std::mt19937_64 rng_;
  bool have_sent_ = false;
  RobotTime last_sent_;
  RobotTime channel_free_;
  bool bad_state_ = false;
  bool any_arrival_ = false;
  StationTime latest_arrival_;
  ChannelStats stats_;
};

/// Both streams of one link, with independent random streams from one seed.
class LinkModel {
 public:
  LinkModel(const LinkSettings& settings, std::uint64_t seed);

  LinkChannel& channel(Stream stream) { return stream == Stream::kImages ? images_ : poses_; }
  const LinkChannel& channel(Stream stream) const {
    return stream == Stream::kImages ? images_ : poses_;
  }
  const LinkSettings& settings() const { return settings_; }

  /// The image as the robot would send it: JPEG at the link's quality.
  std::vector<std::uint8_t> encodeImage(const cv::Mat& image) const;

 private:
  LinkSettings settings_;
  LinkChannel images_;
  LinkChannel poses_;
};

/// One message reaching the operator.
struct Arrival {
  StationTime at;
  Stream stream;
  std::size_t index;  ///< index of the message in the source list of its stream
  bool duplicate;
};

/// What the operator receives, in arrival order (ties: poses before images,
/// then by index), for pose and image sources given by their robot stamps (and
/// sizes in bytes for images). Stamps in each list must be non-decreasing.
std::vector<Arrival> simulateLink(LinkModel& link, const std::vector<RobotTime>& pose_stamps,
                                  const std::vector<RobotTime>& image_stamps,
                                  const std::vector<std::size_t>& image_bytes);

}  // namespace spir
