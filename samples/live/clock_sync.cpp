#include "live/clock_sync.h"

#include <algorithm>
#include <cmath>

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

}  // namespace spir::live
