#include "spir/engine/pose_history.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

namespace spir {
namespace {

bool sameValues(const RobotState& a, const RobotState& b) {
  return a.world_T_robot.matrix() == b.world_T_robot.matrix() && a.speed == b.speed &&
         a.steering == b.steering && a.yaw_rate == b.yaw_rate;
}

StateInsert validate(const RobotState& s) {
  if (!isFinite(s.stamp)) return StateInsert::kNonFiniteStamp;
  switch (checkPose(s.world_T_robot)) {
    case PoseDefect::kNone:
      break;
    case PoseDefect::kNonFinite:
      return StateInsert::kNonFinitePose;
    case PoseDefect::kNonUnitRotation:
    case PoseDefect::kBadBottomRow:
      return StateInsert::kNonUnitRotation;
    case PoseDefect::kOutOfRange:
      return StateInsert::kOutOfRange;
  }
  if (!std::isfinite(s.speed) || !std::isfinite(s.steering) || !std::isfinite(s.yaw_rate)) {
    return StateInsert::kNonFiniteValue;
  }
  constexpr double kMaxValue = 1e3;  // m/s, rad, rad/s: no robot drives like that
  if (std::abs(s.speed) > kMaxValue || std::abs(s.steering) > kMaxValue ||
      std::abs(s.yaw_rate) > kMaxValue) {
    return StateInsert::kOutOfRange;
  }
  return StateInsert::kStored;
}

}  // namespace

const char* toString(StateInsert outcome) {
  switch (outcome) {
    case StateInsert::kStored:
      return "stored";
    case StateInsert::kDuplicate:
      return "duplicate sample (same stamp and values)";
    case StateInsert::kConflict:
      return "conflicting sample (same stamp, other values)";
    case StateInsert::kTooOld:
      return "sample older than the held span";
    case StateInsert::kNonFiniteStamp:
      return "stamp is NaN or infinite";
    case StateInsert::kNonFinitePose:
      return "pose has a NaN or infinite value";
    case StateInsert::kNonUnitRotation:
      return "pose rotation is not a unit rotation";
    case StateInsert::kNonFiniteValue:
      return "speed, steering or yaw rate is not finite";
    case StateInsert::kOutOfRange:
      return "position beyond 1e6 m or speed, steering or yaw rate beyond 1e3";
    case StateInsert::kFarFuture:
      return "stamp far ahead of the newest sample";
  }
  return "unknown";
}

const char* toString(StateLookup status) {
  switch (status) {
    case StateLookup::kOk:
      return "ok";
    case StateLookup::kEmpty:
      return "no pose samples";
    case StateLookup::kBeforeOldest:
      return "before the oldest pose sample";
    case StateLookup::kAfterNewest:
      return "after the newest pose sample";
  }
  return "unknown";
}

PoseHistory::PoseHistory() : PoseHistory(Options{}) {}
PoseHistory::PoseHistory(const Options& options) : options_(options) {
  if (options_.switch_after < 1 || !(options_.max_jump.count() > 0.0) ||
      !(options_.span.count() > 0.0)) {
    throw std::invalid_argument(
        "PoseHistory: span and max_jump must be positive, switch_after >= 1");
  }
}

void PoseHistory::expectNow(RobotTime robot_now) {
  if (isFinite(robot_now)) expected_now_.store(toSeconds(robot_now), std::memory_order_relaxed);
}

std::optional<RobotTime> PoseHistory::aheadLimit() const {
  std::shared_lock lock(mutex_);
  if (samples_.empty()) return std::nullopt;
  return aheadLimitLocked();
}

RobotTime PoseHistory::aheadLimitLocked() const {
  const RobotTime expected = robotTime(expected_now_.load(std::memory_order_relaxed));
  return std::max(samples_.back().stamp, expected) + options_.max_jump;
}

bool PoseHistory::offTimeline(const RobotState& state, StateInsert& outcome) {
  if (samples_.empty()) return false;
  const RobotTime newest = samples_.back().stamp;
  if (state.stamp < newest - options_.span) {
    outcome = StateInsert::kTooOld;
  } else if (state.stamp > aheadLimitLocked()) {
    outcome = StateInsert::kFarFuture;
  } else {
    jumped_.clear();  // the held timeline goes on: no clock jump
    return false;
  }
  // A run of consistent samples ahead of the timeline is a clock jump; a run
  // behind it replaces only a timeline of fewer samples than a run (a lone
  // far-future first sample), so a flush of old data never rewinds a held
  // history.
  const bool behind = outcome == StateInsert::kTooOld;
  if (behind && samples_.size() >= options_.switch_after) return true;
  if (!jumped_.empty() && !(abs(state.stamp - jumped_.back().stamp) <= options_.max_jump)) {
    jumped_.clear();
  }
  jumped_.push_back(state);
  if (jumped_.size() >= options_.switch_after) {
    samples_.clear();
    for (const RobotState& s : jumped_) {
      auto it = std::lower_bound(samples_.begin(), samples_.end(), s.stamp,
                                 [](const RobotState& a, RobotTime t) { return a.stamp < t; });
      if (it == samples_.end() || it->stamp != s.stamp) samples_.insert(it, s);
    }
    jumped_.clear();
    ++switches_;
    outcome = StateInsert::kStored;
  }
  return true;
}

StateInsert PoseHistory::insert(const RobotState& state) {
  StateInsert outcome = validate(state);
  if (outcome == StateInsert::kStored) {
    std::unique_lock lock(mutex_);
    if (offTimeline(state, outcome)) {
      // Refused (kTooOld, kFarFuture), or the clock jump that replaced the samples.
    } else {
      auto it = std::lower_bound(samples_.begin(), samples_.end(), state.stamp,
                                 [](const RobotState& s, RobotTime t) { return s.stamp < t; });
      if (it != samples_.end() && it->stamp == state.stamp) {
        outcome = sameValues(*it, state) ? StateInsert::kDuplicate : StateInsert::kConflict;
      } else {
        samples_.insert(it, state);
        const RobotTime cutoff = samples_.back().stamp - options_.span;
        while (samples_.front().stamp < cutoff) samples_.pop_front();
      }
    }
  }
  counts_[static_cast<std::size_t>(outcome)].fetch_add(1, std::memory_order_relaxed);
  return outcome;
}

StateQuery PoseHistory::at(RobotTime stamp) const {
  std::shared_lock lock(mutex_);
  if (samples_.empty()) return {StateLookup::kEmpty, {}};
  if (!(stamp >= samples_.front().stamp)) return {StateLookup::kBeforeOldest, {}};
  if (stamp > samples_.back().stamp) return {StateLookup::kAfterNewest, {}};
  auto hi = std::lower_bound(samples_.begin(), samples_.end(), stamp,
                             [](const RobotState& s, RobotTime t) { return s.stamp < t; });
  if (hi->stamp == stamp) return {StateLookup::kOk, *hi};
  const RobotState& b = *hi;
  const RobotState& a = *(hi - 1);
  return {StateLookup::kOk, interpolateState(a, b, stamp)};
}

RobotState interpolateState(const RobotState& a, const RobotState& b, RobotTime stamp) {
  const double alpha = (stamp - a.stamp) / (b.stamp - a.stamp);
  RobotState s;
  s.stamp = stamp;
  s.world_T_robot = interpolate(a.world_T_robot, b.world_T_robot, alpha);
  s.speed = a.speed + alpha * (b.speed - a.speed);
  s.steering = a.steering + alpha * (b.steering - a.steering);
  s.yaw_rate = a.yaw_rate + alpha * (b.yaw_rate - a.yaw_rate);
  return s;
}

std::optional<RobotState> PoseHistory::newest() const {
  std::shared_lock lock(mutex_);
  if (samples_.empty()) return std::nullopt;
  return samples_.back();
}

std::optional<RobotState> PoseHistory::oldest() const {
  std::shared_lock lock(mutex_);
  if (samples_.empty()) return std::nullopt;
  return samples_.front();
}

std::size_t PoseHistory::size() const {
  std::shared_lock lock(mutex_);
  return samples_.size();
}

std::uint64_t PoseHistory::count(StateInsert outcome) const {
  return counts_[static_cast<std::size_t>(outcome)].load(std::memory_order_relaxed);
}

std::uint64_t PoseHistory::rejected() const {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < kStateInsertCount; ++i) total += counts_[i].load();
  return total;
}

}  // namespace spir
