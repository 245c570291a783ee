#include "live/shaper.h"

#include <algorithm>

namespace spir::live {
namespace {

// The image channel after the transmitter: every message passes its gate and
// takes no serialisation time there (the transmitter did both).
StreamSettings afterTransmitter(StreamSettings s) {
  s.interval = Seconds(0.0);
  s.bit_rate = 0.0;
  return s;
}

double seconds(StationTime t) {
  return t.time_since_epoch().count();
}

}  // namespace

Uplink::Uplink(const LinkSettings& link, std::uint64_t seed)
    : link_(link),
      states_(link.poses, seed * 2 + 2),
      images_(afterTransmitter(link.images), seed * 2 + 1) {}

void Uplink::schedule(double at, Send send) {
  due_.emplace(at, std::move(send));
}

void Uplink::offerState(double t, std::size_t bytes, Send send) {
  const std::vector<Delivery> deliveries = states_.offer(robotTime(t), bytes);
  for (std::size_t i = 0; i < deliveries.size(); ++i) {
    schedule(seconds(deliveries[i].arrival), i + 1 < deliveries.size() ? send : std::move(send));
  }
}

bool Uplink::wantsImage(double t) const {
  return !last_capture_ || t - *last_capture_ >= link_.images.interval.count() - 1e-9;
}

void Uplink::offerImage(double t, std::size_t bytes, Send send) {
  last_capture_ = t;
  ++stats_.images_offered;
  if (waiting_) ++stats_.images_superseded;
  waiting_ = Waiting{t, bytes, std::move(send)};
  run(t);
}

void Uplink::offerReply(double t, Send send) {
  ++stats_.replies;
  schedule(t + link_.poses.latency.count(), std::move(send));
}

void Uplink::run(double t) {
  // The transmitter takes the waiting image as soon as it is free.
  if (waiting_) {
    const double start = std::max(waiting_->t, transmitter_free_);
    if (start <= t) {
      const double rate = link_.images.bit_rate;
      const double done = start + (rate > 0.0 ? 8.0 * waiting_->bytes / rate : 0.0);
      transmitter_free_ = done;
      const std::vector<Delivery> deliveries = images_.offer(robotTime(done), waiting_->bytes);
      for (const Delivery& d : deliveries) schedule(seconds(d.arrival), waiting_->send);
      waiting_.reset();
    }
  }
  while (!due_.empty() && due_.begin()->first <= t) {
    Send send = std::move(due_.begin()->second);
    due_.erase(due_.begin());
    send();
  }
}

std::optional<double> Uplink::nextDue() const {
  std::optional<double> next;
  if (!due_.empty()) next = due_.begin()->first;
  if (waiting_) {
    const double start = std::max(waiting_->t, transmitter_free_);
    next = next ? std::min(*next, start) : start;
  }
  return next;
}

const ShaperStats& Uplink::stats() const {
  stats_.states = states_.stats();
  stats_.images = images_.stats();
  return stats_;
}

void Downlink::run(double t) {
  while (!held_.empty() && held_.front().first <= t) {
    const double arrival = held_.front().first;
    Act act = std::move(held_.front().second);
    held_.pop_front();
    act(arrival);
  }
}

}  // namespace spir::live
