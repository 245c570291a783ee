#include "spir/engine/command.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spir {

const char* toString(CommandInsert outcome) {
  switch (outcome) {
    case CommandInsert::kStored:
      return "stored";
    case CommandInsert::kNonFiniteStamp:
      return "non-finite stamp";
    case CommandInsert::kNonFiniteValue:
      return "non-finite speed or steering";
    case CommandInsert::kOutOfRange:
      return "speed or steering out of range";
    case CommandInsert::kNotNewer:
      return "not newer than the newest command";
    case CommandInsert::kCount:
      break;
  }
  return "unknown";
}

CommandHistory::CommandHistory() : CommandHistory(Options{}) {}

CommandHistory::CommandHistory(const Options& options) : options_(options) {
  if (options_.capacity < 1 || !(options_.max_abs_speed > 0.0) ||
      !(options_.max_abs_steering > 0.0)) {
    throw std::invalid_argument("CommandHistory: capacity must be >= 1 and limits positive");
  }
}

CommandInsert CommandHistory::insert(const OperatorCommand& command) {
  const CommandInsert outcome = [&] {
    if (!isFinite(command.stamp)) return CommandInsert::kNonFiniteStamp;
    if (!std::isfinite(command.speed) || !std::isfinite(command.steering)) {
      return CommandInsert::kNonFiniteValue;
    }
    if (std::abs(command.speed) > options_.max_abs_speed ||
        std::abs(command.steering) > options_.max_abs_steering) {
      return CommandInsert::kOutOfRange;
    }
    std::lock_guard lock(mutex_);
    if (!commands_.empty() && command.stamp <= commands_.back().stamp) {
      return CommandInsert::kNotNewer;
    }
    commands_.push_back(command);
    if (commands_.size() > options_.capacity) commands_.pop_front();
    return CommandInsert::kStored;
  }();
  ++counts_[static_cast<std::size_t>(outcome)];
  return outcome;
}

void CommandHistory::window(StationTime from, StationTime to,
                            std::vector<OperatorCommand>& out) const {
  out.clear();
  std::lock_guard lock(mutex_);
  // First command after `from`; the one before it is in force at `from`.
  auto it = std::upper_bound(commands_.begin(), commands_.end(), from,
                             [](StationTime t, const OperatorCommand& c) { return t < c.stamp; });
  if (it != commands_.begin()) --it;
  for (; it != commands_.end() && it->stamp <= to; ++it) out.push_back(*it);
}

std::optional<OperatorCommand> CommandHistory::newest() const {
  std::lock_guard lock(mutex_);
  if (commands_.empty()) return std::nullopt;
  return commands_.back();
}

std::size_t CommandHistory::size() const {
  std::lock_guard lock(mutex_);
  return commands_.size();
}

std::uint64_t CommandHistory::count(CommandInsert outcome) const {
  return counts_[static_cast<std::size_t>(outcome)].load();
}

std::uint64_t CommandHistory::rejected() const {
  std::uint64_t total = 0;
  for (std::size_t i = 1; i < kCommandInsertCount; ++i) total += counts_[i].load();
  return total;
}

}  // namespace spir
