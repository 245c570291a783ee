#pragma once
// Messages on their way over a modelled link (link_model.h gives each its
// arrival), handed over when their arrival time comes. Used by the programs
// that run the robot and the station in one process (spir_view, the study's
// trials). Station time; not thread-safe.

#include <spir/engine/time.h>

#include <algorithm>
#include <deque>
#include <utility>

namespace spir::samples {

template <class Message>
class InFlight {
 public:
  /// A message that arrives at `at` (any order; equal times keep theirs).
  void add(StationTime at, Message m) {
    auto it = std::upper_bound(queue_.begin(), queue_.end(), at,
                               [](StationTime t, const auto& e) { return t < e.first; });
    queue_.insert(it, {at, std::move(m)});
  }
  /// Hands every message that has arrived by `now` to f, in arrival order.
  template <class F>
  void deliver(StationTime now, F&& f) {
    while (!queue_.empty() && queue_.front().first <= now) {
      f(queue_.front().second);
      queue_.pop_front();
    }
  }
  std::size_t size() const { return queue_.size(); }

 private:
  std::deque<std::pair<StationTime, Message>> queue_;  // sorted by arrival
};

}  // namespace spir::samples
