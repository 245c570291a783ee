#pragma once
// The soak behind spir_soak: the simulator's robot drives lap after lap
// (stamps running on), its states and images go through a faulty link to an
// Engine that renders display frames, with hostile messages mixed in, for a
// given time at a multiple of real time. Resident memory and frame times are
// sampled as it goes; the stores are bounded by count and bytes, so memory
// must be flat once they are full.
//
// Hostile messages, on the station side: every 7 s of robot time a corrupt
// JPEG and a state with a NaN; every 60 s a state stamped 1e9 s. The default
// link is soakLink(): the paper's SPIR link with 10 % loss, Gilbert bursts,
// 5 % reordering and duplicates, and a 10 s outage every 5 minutes.
//
// Single-threaded driver (the engine's own loops use TBB); not thread-safe.

#include <spir/log/link_model.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace spir::samples {

/// The record store's bound may be set up to this many records.
inline constexpr std::size_t kMaxSoakRecords = 100000;

/// Each option's bound is checked before the run; runSoak throws
/// std::invalid_argument naming spir_soak's option, its rule and the value.
struct SoakOptions {
  double duration = 3600.0;  ///< s of robot time to drive (at most)
  double wall_limit = 0.0;   ///< s of wall time to stop after (0: none)
  double speedup = 0.0;      ///< run at most this multiple of real time (0: as fast as it goes)
  double fps = 30.0;         ///< display frames per second of robot time
  int width = 640;           ///< display frame size
  int height = 480;
  std::size_t max_records = 300;     ///< the record store's bound (fills in minutes at 1.4 s)
  double sample_every = 10.0;        ///< s of robot time between samples
  std::optional<LinkScenario> link;  ///< instead of soakLink() (its clock jump is applied too)
  std::uint64_t seed = 11;
};

/// One sample of the run.
struct SoakSample {
  double robot_s = 0.0;  ///< robot (= station) time reached
  double wall_s = 0.0;   ///< since the start
  double rss_mib = 0.0;  ///< resident memory
  std::uint64_t frames = 0;
  double window_p99_ms = 0.0;  ///< frame time p99 since the previous sample
  std::size_t records = 0;     ///< held by the store
  std::size_t record_bytes = 0;
  std::size_t cache_bytes = 0;  ///< decoded images held
  std::size_t poses = 0;        ///< held by the pose history
  std::uint64_t rejected = 0;   ///< images, states and commands refused so far
};

struct SoakReport {
  std::vector<SoakSample> samples;
  std::uint64_t frames = 0;
  double robot_s = 0.0;
  double wall_s = 0.0;
  double p50_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;  ///< every frame's render time
  std::size_t warm_sample = 0;  ///< index of the first sample after the stores filled
  double rss_warm_mib = 0.0;    ///< at warm_sample
  double rss_end_mib = 0.0;
  bool flat = false;  ///< end - warm <= max(8 MiB, 3 % of warm)
  std::uint64_t images_rejected = 0, states_rejected = 0, commands_rejected = 0;
  std::uint64_t clock_jumps = 0;
};

/// The soak's default link (above).
LinkScenario soakLink(double duration);

/// Resident memory of this process, MiB (Linux /proc/self/statm).
double residentMiB();

/// Runs the soak; `on_sample` (optional) sees each sample as it is taken.
/// Throws std::invalid_argument for options out of range.
SoakReport runSoak(const SoakOptions& options,
                   const std::function<void(const SoakSample&)>& on_sample = {});

}  // namespace spir::samples
