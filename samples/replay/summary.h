#pragma once
// What a run of display frames reports in its summary.json: spir_replay's
// conditions and spir_station write these figures through this one part, so
// the same key means the same statistic in both.
//
//   frames, frames_with_background
//   stale_frames    frames with a background that the HUD marked STALE (the
//                   waiting screen before any is not counted here)
//   frame_ms        distribution() of the frames' render times
//   background      switches, fallback_frames, mean_age_s (the shown image's
//                   age at the frame: pose stamp minus capture stamp)
//   robot_height    HeightSteadiness over frames where the robot is drawn
//                   and not cut by the border
//
// Plain values; not thread-safe (the caller serialises, as the station's
// mutex does).

#include <spir/engine/engine.h>
#include <spir/engine/zoom.h>
#include <spir/log/log_player.h>

#include <nlohmann/json.hpp>
#include <opencv2/core/types.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace spir::samples {

/// A set of values as summary.json gives them: {count, mean, p50, p95, p99,
/// max}, the percentiles by spir::percentile's nearest rank
/// (spir/util/percentile.h); {count: 0} for none.
nlohmann::json distribution(const std::vector<double>& values);

/// The frames of one run, as they were shown.
class FrameMetrics {
 public:
  /// An engine frame of `size` pixels: its render time, whether it had a
  /// background (and which), STALE, the robot's drawn height.
  void addEngineFrame(const FrameInfo& info, cv::Size size);
  /// A frame drawn without the engine (condition A's front view): its time
  /// and the shown image's id and age (s), if any.
  void addOtherFrame(double ms, std::optional<std::uint64_t> shown_id, double age_s);

  std::uint64_t frames() const { return frames_; }
  std::uint64_t framesWithBackground() const { return shown_; }

  /// Sets the keys above in `summary`.
  void writeTo(nlohmann::json& summary) const;

 private:
  void countShown(std::uint64_t id, double age_s);

  std::uint64_t frames_ = 0;
  std::uint64_t shown_ = 0;
  std::uint64_t stale_ = 0;
  std::uint64_t switches_ = 0;
  std::uint64_t fallbacks_ = 0;
  double age_sum_ = 0.0;
  std::optional<std::uint64_t> last_record_;
  std::vector<double> frame_ms_;
  HeightSteadiness heights_;
};

/// The drawn-minus-true pose of frames with a background (docs/spec.md §9):
/// position in the ground plane (m), heading (rad), and the on-screen
/// distance between the drawn and true origins (px, where both project).
class TruthErrors {
 public:
  void add(double position_m, double heading_rad, std::optional<double> screen_px);
  /// {frames, position_m, heading_rad, screen_px (distributions), note}.
  nlohmann::json toJson() const;

 private:
  std::vector<double> position_;
  std::vector<double> heading_;
  std::vector<double> screen_px_;
};

/// What a log played through a link delivered, into `summary`: records and
/// poses received and rejected by reason (the engine's refusals and those
/// of the log's own bytes), link_stats per stream, clock_jump, commands.
void writePlaybackSummary(const PlaybackCounts& counts, const LogPlayer& player,
                          std::uint64_t clock_jumps_followed, std::size_t commands_in_log,
                          nlohmann::json& summary);

/// Writes `summary` (indented) to `file` whole, through a temporary name
/// (spir::writeFileAtomically); throws std::runtime_error naming the file.
void writeSummaryJson(const std::filesystem::path& file, const nlohmann::json& summary);

}  // namespace spir::samples
