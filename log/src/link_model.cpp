#include "spir/log/link_model.h"

#include "spir/engine/jpeg.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spir {
namespace {

bool probability(double p) {
  return p >= 0.0 && p <= 1.0;
}

void validate(const StreamSettings& s) {
  if (!probability(s.loss) || !probability(s.reorder) || !probability(s.duplicate) ||
      !probability(s.burst.p_enter) || !probability(s.burst.p_leave)) {
    throw std::invalid_argument("link: probabilities must lie in [0, 1]");
  }
  const auto time = [](Seconds t) { return t.count() >= 0.0 && t.count() <= kMaxLinkSeconds; };
  if (!time(s.interval) || !time(s.latency) || !time(s.jitter) || !time(s.reorder_delay) ||
      !time(s.duplicate_delay) || !(s.bit_rate >= 0.0 && std::isfinite(s.bit_rate))) {
    throw std::invalid_argument("link: times must lie in [0, 86400] s and the bit rate be >= 0");
  }
  for (const OutageWindow& w : s.outages) {
    if (!std::isfinite(toSeconds(w.begin)) || !std::isfinite(toSeconds(w.end)) ||
        !(w.begin < w.end)) {
      throw std::invalid_argument("link: an outage needs finite begin < end");
    }
  }
}

StreamSettings paperPoses() {
  StreamSettings poses;
  poses.interval = Seconds(0.02);
  poses.latency = Seconds(0.5);
  return poses;
}

}  // namespace

std::vector<std::string> linkPresetNames() {
  return {"paper-spir", "paper-front", "ideal"};
}

LinkSettings linkPreset(std::string_view name) {
  LinkSettings link;
  link.name = std::string(name);
  if (name == "paper-spir") {
    link.images.interval = Seconds(1.4);
    link.images.latency = Seconds(1.9);
    link.poses = paperPoses();
    link.command_delay = Seconds(0.5);
    link.jpeg_quality = 50;
  } else if (name == "paper-front") {
    link.images.interval = Seconds(0.7);
    link.images.latency = Seconds(1.2);
    link.poses = paperPoses();
    link.command_delay = Seconds(0.5);
    link.jpeg_quality = 15;
  } else if (name == "ideal") {
    link.jpeg_quality = 90;
  } else {
    std::string known;
    for (const std::string& n : linkPresetNames()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown link preset '" + std::string(name) + "' (known: " + known +
                                ")");
  }
  return link;
}

LinkChannel::LinkChannel(const StreamSettings& settings, std::uint64_t seed, ClockOffset clock)
    : settings_(settings), clock_(clock), rng_(seed) {
  validate(settings_);
}

double LinkChannel::uniform() {
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

std::vector<Delivery> LinkChannel::offer(RobotTime t, std::size_t bytes) {
  ++stats_.offered;
  // A small tolerance so that a 10 Hz camera and a 1.4 s interval meet exactly.
  if (have_sent_ && t - last_sent_ < settings_.interval - Seconds(1e-6)) return {};
  have_sent_ = true;
  last_sent_ = t;
  ++stats_.sent;

  // Draw every random number for this message, lost or not, so that the
  // sequence of draws (and so every later message) does not depend on loss.
  const double u_loss = uniform();
  const double u_burst = uniform();
  const double u_jitter = uniform();
  const double u_reorder = uniform();
  const double u_duplicate = uniform();
  const double u_duplicate_delay = uniform();

  RobotTime done = t;
  if (settings_.bit_rate > 0.0) {
    const RobotTime start = std::max(t, channel_free_);
    done = start + Seconds(static_cast<double>(bytes) * 8.0 / settings_.bit_rate);
    channel_free_ = done;
  }
  bad_state_ =
      bad_state_ ? !(u_burst < settings_.burst.p_leave) : (u_burst < settings_.burst.p_enter);
  bool lost = bad_state_ || u_loss < settings_.loss;
  for (const OutageWindow& w : settings_.outages) {
    if (t >= w.begin && t < w.end) lost = true;
  }
  if (lost) {
    ++stats_.lost;
    return {};
  }
  Seconds delay = settings_.latency + settings_.jitter * u_jitter;
  if (u_reorder < settings_.reorder) delay += settings_.reorder_delay;
  const StationTime arrival = clock_.toStation(done + delay);
  if (any_arrival_ && arrival < latest_arrival_) ++stats_.reordered;
  latest_arrival_ = any_arrival_ ? std::max(latest_arrival_, arrival) : arrival;
  any_arrival_ = true;

  std::vector<Delivery> deliveries{{t, arrival, false}};
  if (u_duplicate < settings_.duplicate) {
    deliveries.push_back({t, arrival + settings_.duplicate_delay * u_duplicate_delay, true});
    ++stats_.duplicated;
  }
  stats_.delivered += deliveries.size();
  return deliveries;
}

LinkModel::LinkModel(const LinkSettings& settings, std::uint64_t seed)
    : settings_(settings),
      images_(settings.images, seed * 2 + 1, settings.clock),
      poses_(settings.poses, seed * 2 + 2, settings.clock) {
  if (settings.jpeg_quality < 1 || settings.jpeg_quality > 100) {
    throw std::invalid_argument("link: jpeg_quality must be in 1..100");
  }
}

std::vector<std::uint8_t> LinkModel::encodeImage(const cv::Mat& image) const {
  return encodeJpeg(image, settings_.jpeg_quality);
}

std::vector<Arrival> simulateLink(LinkModel& link, const std::vector<RobotTime>& pose_stamps,
                                  const std::vector<RobotTime>& image_stamps,
                                  const std::vector<std::size_t>& image_bytes) {
  if (image_bytes.size() != image_stamps.size()) {
    throw std::invalid_argument("simulateLink: one size per image stamp");
  }
  std::vector<Arrival> arrivals;
  for (std::size_t i = 0; i < pose_stamps.size(); ++i) {
    for (const Delivery& d : link.channel(Stream::kPoses).offer(pose_stamps[i], 64)) {
      arrivals.push_back({d.arrival, Stream::kPoses, i, d.duplicate});
    }
  }
  for (std::size_t i = 0; i < image_stamps.size(); ++i) {
    for (const Delivery& d : link.channel(Stream::kImages).offer(image_stamps[i], image_bytes[i])) {
      arrivals.push_back({d.arrival, Stream::kImages, i, d.duplicate});
    }
  }
  std::stable_sort(arrivals.begin(), arrivals.end(), [](const Arrival& a, const Arrival& b) {
    if (a.at != b.at) return a.at < b.at;
    if (a.stream != b.stream) return a.stream == Stream::kPoses;
    return a.index < b.index;
  });
  return arrivals;
}

}  // namespace spir
