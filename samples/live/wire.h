#pragma once
// The wire part of the live link that both nodes stand on: which link a
// --link value names and which DDS domain a node joins. (The message forms
// are messages.h, the DDS endpoints dds.h, the clock exchange clock_sync.h.)
// Pure functions of their arguments and the environment; thread-safe.

#include <spir/log/link_model.h>

#include <cstdint>
#include <optional>
#include <string>

namespace spir::live {

/// The link a --link value names: a preset, else a scenario file (its clock
/// jump is not applied live). Throws std::invalid_argument / ConfigError.
LinkSettings liveLink(const std::string& preset_or_file);

/// --domain, else $ROS_DOMAIN_ID, else 0. Throws std::invalid_argument for a
/// ROS_DOMAIN_ID that is not a whole number in 0..232.
std::uint32_t domainId(const std::optional<std::uint32_t>& option);

/// CPU time this process has used so far (user + system, all threads), s.
double processCpuSeconds();

}  // namespace spir::live
