#include "live/clock_sync.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace spir::live {

bool ClockSync::add(std::uint64_t session, double t1, double t2, double t3, double t4) {
  const bool finite =
      std::isfinite(t1) && std::isfinite(t2) && std::isfinite(t3) && std::isfinite(t4);
  const double delay = (t4 - t1) - (t3 - t2);
  if (!finite || t4 < t1 || t3 < t2 || delay < -1e-3) {
    ++refused_;
    return false;
  }
  if (session_ != session) {
    session_ = session;
    samples_.clear();
    ++sessions_;
  }
  samples_.push_back({((t2 - t1) + (t3 - t4)) / 2.0, std::max(delay, 0.0)});
  if (samples_.size() > window_) samples_.pop_front();
  ++accepted_;
  return true;
}

std::optional<ClockSample> ClockSync::best() const {
  if (samples_.empty()) return std::nullopt;
  return *std::min_element(
      samples_.begin(), samples_.end(),
      [](const ClockSample& a, const ClockSample& b) { return a.delay < b.delay; });
}

std::optional<ClockOffset> ClockSync::offset() const {
  const std::optional<ClockSample> b = best();
  if (!b) return std::nullopt;
  return ClockOffset(Seconds(b->offset));
}

ClockPolicy clockPolicyNamed(const std::string& name) {
  if (name == "auto") return ClockPolicy::kAuto;
  if (name == "synced") return ClockPolicy::kSynced;
  if (name == "probe") return ClockPolicy::kProbe;
  throw std::invalid_argument("--clock '" + name + "': auto, synced or probe");
}

const char* toString(ClockPolicy policy) {
  switch (policy) {
    case ClockPolicy::kAuto:
      return "auto";
    case ClockPolicy::kSynced:
      return "synced";
    case ClockPolicy::kProbe:
      return "probe";
  }
  return "?";
}

ClockOffset wallClockOffset() {
  const double wall =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const double steady = toSeconds(StationClock::now());
  return ClockOffset(Seconds(wall - steady));
}

void DelayEnvelope::add(double arrival, double stamp_on_station) {
  const double delay = arrival - stamp_on_station;
  if (!std::isfinite(delay)) return;
  ++samples_;
  while (!window_samples_.empty() && window_samples_.back().second >= delay) {
    window_samples_.pop_back();
  }
  window_samples_.emplace_back(arrival, delay);
  while (window_samples_.front().first < arrival - window_ ||
         window_samples_.size() > kMaxSamples) {
    window_samples_.pop_front();
  }
}

std::optional<double> DelayEnvelope::lowest() const {
  if (window_samples_.empty()) return std::nullopt;
  return window_samples_.front().second;
}

std::string clockWarning(std::optional<double> lowest, double max_delay, double tolerance) {
  if (!lowest) return {};
  char text[160];
  if (*lowest < -tolerance) {
    std::snprintf(text, sizeof text,
                  "clock: robot stamps %.3f s ahead of arrival (robot clock ahead?)", -*lowest);
    return text;
  }
  if (*lowest > max_delay) {
    std::snprintf(text, sizeof text,
                  "clock: data %.2f s old at best (slow link, or robot clock behind?)", *lowest);
    return text;
  }
  return {};
}

}  // namespace spir::live
