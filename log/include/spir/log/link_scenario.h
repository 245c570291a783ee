#pragma once
// Link scenario files (docs/link-faults.md): a link preset with its settings
// changed and faults added, for the replay, the soak and the live robot's
// shaping. Loaders are pure functions of their input and thread-safe.

#include <spir/engine/config.h>
#include <spir/log/link_model.h>

#include <cstddef>
#include <filesystem>
#include <string>

namespace spir {

/// A scenario's name is shown on every frame: at most this many bytes.
inline constexpr std::size_t kMaxLinkNameBytes = 64;

/// Parses a link scenario (docs/link-faults.md); every key is optional:
///
///   name: outage-10s              # 1..64 bytes of printable UTF-8
///   base: paper-spir              # the preset to start from (default: ideal)
///   jpeg_quality: 50              # 1..100
///   clock_offset: 0.0             # s, robot = station + offset
///   command_delay: 0.5            # s, the uplink
///   images:                       # and the same keys for poses:
///     interval: 1.4               # s between sent messages
///     latency: 1.9                # s
///     bit_rate: 0                 # bit/s; 0: none
///     jitter: 0                   # s
///     loss: 0.3                   # independent loss per sent message
///     burst: {p_enter: 0, p_leave: 1}
///     reorder: 0                  # held back by reorder_delay (s)
///     reorder_delay: 0.3
///     duplicate: 0                # a copy up to duplicate_delay (s) later
///     duplicate_delay: 0.05
///     outages: [[15, 25]]         # robot-time windows [begin, end) that lose all
///   clock_jump: {at: 20, by: 3600}  # the robot's clock steps (ClockJump)
///
/// Throws ConfigError naming the key for an unknown key, a value that is not
/// finite, or one the link model refuses (probabilities in [0, 1], times in
/// [0, kMaxLinkSeconds]; offsets and jumps within 1e9 s).
LinkScenario parseLinkScenario(const std::string& yaml_text, const std::string& source);
LinkScenario loadLinkScenario(const std::filesystem::path& path);

/// What a --link value names: a link preset (linkPresetNames(), as a
/// scenario with no faults beyond the preset's), else a scenario file.
/// Throws ConfigError for a file it refuses, std::invalid_argument naming
/// the presets when the value is neither.
LinkScenario linkNamed(const std::string& preset_or_file);

}  // namespace spir
