#include "replay/summary.h"

#include <spir/util/file.h>
#include <spir/util/percentile.h>

namespace spir::samples {

nlohmann::json distribution(const std::vector<double>& values) {
  if (values.empty()) return {{"count", 0}};
  double total = 0.0;
  for (double v : values) total += v;
  return {{"count", values.size()},          {"mean", total / static_cast<double>(values.size())},
          {"p50", percentile(values, 0.50)}, {"p95", percentile(values, 0.95)},
          {"p99", percentile(values, 0.99)}, {"max", percentile(values, 1.0)}};
}

void FrameMetrics::addEngineFrame(const FrameInfo& info, cv::Size size) {
  ++frames_;
  frame_ms_.push_back(info.render_ms);
  if (!info.has_background) return;
  countShown(info.record_id, toSeconds(info.pose_stamp) - toSeconds(info.record_stamp));
  if (info.selection == SelectionKind::kFallback) ++fallbacks_;
  if (info.stale) ++stale_;
  if (info.robot_pixels > 0) {
    const cv::Rect& b = info.robot_bbox;
    const bool inside =
        b.x > 0 && b.y > 0 && b.x + b.width < size.width && b.y + b.height < size.height;
    if (inside) heights_.add(b.height, info.record_id);
  }
}

void FrameMetrics::addOtherFrame(double ms, std::optional<std::uint64_t> shown_id, double age_s) {
  ++frames_;
  frame_ms_.push_back(ms);
  if (shown_id) countShown(*shown_id, age_s);
}

void FrameMetrics::countShown(std::uint64_t id, double age_s) {
  ++shown_;
  if (last_record_ && *last_record_ != id) ++switches_;
  last_record_ = id;
  age_sum_ += age_s;
}

void FrameMetrics::writeTo(nlohmann::json& s) const {
  s["frames"] = frames_;
  s["frames_with_background"] = shown_;
  s["stale_frames"] = stale_;
  s["frame_ms"] = distribution(frame_ms_);
  s["robot_height"] = {
      {"cv", heights_.cv()},
      {"mean_px", heights_.meanPx()},
      {"median_px", heights_.medianPx()},
      {"max_over_median", heights_.maxOverMedian()},
      {"min_over_median", heights_.minOverMedian()},
      {"frames", heights_.frames()},
      {"switch_jump_mean", heights_.meanSwitchJump()},
      {"note",
       "bbox height over frames where the robot is drawn and not cut by the border; "
       "max_over_median and min_over_median: the tallest and shortest such frame against "
       "the median; switch_jump_mean: mean |change| / height where the background switched"}};
  s["background"] = {{"switches", switches_},
                     {"fallback_frames", fallbacks_},
                     {"mean_age_s", shown_ > 0 ? age_sum_ / static_cast<double>(shown_) : 0.0}};
}

void TruthErrors::add(double position_m, double heading_rad, std::optional<double> screen_px) {
  position_.push_back(position_m);
  heading_.push_back(heading_rad);
  if (screen_px) screen_px_.push_back(*screen_px);
}

nlohmann::json TruthErrors::toJson() const {
  return {{"frames", position_.size()},
          {"position_m", distribution(position_)},
          {"heading_rad", distribution(heading_)},
          {"screen_px", distribution(screen_px_)},
          {"note",
           "drawn minus true pose at each frame's display time, over frames with a "
           "background; the log's poses are the truth"}};
}

namespace {

nlohmann::json channelStats(const ChannelStats& c) {
  return {{"offered", c.offered},       {"sent", c.sent},           {"lost", c.lost},
          {"duplicated", c.duplicated}, {"reordered", c.reordered}, {"delivered", c.delivered}};
}

// Images refused by the engine and by the log's own checks, by reason.
nlohmann::json recordsSummary(const PlaybackCounts& counts, const LogPlayer& player) {
  nlohmann::json rejected = nlohmann::json::object();
  std::uint64_t rejected_total = 0;
  std::uint64_t in_log = 0;
  const std::map<std::string, std::uint64_t>* engine_refused = &counts.images_rejected;
  const std::map<std::string, std::uint64_t>* log_refused = &player.refusedFromLog();
  for (const auto* refused : {engine_refused, log_refused}) {
    for (const auto& [reason, count] : *refused) {
      rejected[reason] = rejected.value(reason, std::uint64_t{0}) + count;
      rejected_total += count;
      if (refused == log_refused) in_log += count;
    }
  }
  return {{"received", counts.images},
          {"rejected", rejected_total},
          {"rejected_by_reason", rejected},
          {"rejected_in_log", in_log}};
}

}  // namespace

void writePlaybackSummary(const PlaybackCounts& counts, const LogPlayer& player,
                          std::uint64_t clock_jumps_followed, std::size_t commands_in_log,
                          nlohmann::json& s) {
  s["records"] = recordsSummary(counts, player);
  std::uint64_t poses_rejected = 0;
  for (const auto& [reason, count] : counts.states_rejected) poses_rejected += count;
  s["poses"] = {{"received", counts.states},
                {"rejected", poses_rejected},
                {"rejected_by_reason", counts.states_rejected},
                {"clock_jumps_followed", clock_jumps_followed}};
  s["link_stats"] = {{"images", channelStats(player.linkModel().channel(Stream::kImages).stats())},
                     {"poses", channelStats(player.linkModel().channel(Stream::kPoses).stats())}};
  s["link_stats"]["images"]["arrived_after_end"] = player.pending(Stream::kImages);
  s["link_stats"]["poses"]["arrived_after_end"] = player.pending(Stream::kPoses);
  if (const std::optional<ClockJump>& jump = player.clockJump()) {
    s["clock_jump"] = {{"at", toSeconds(jump->at)}, {"by", jump->by.count()}};
  }
  s["commands"] = {{"pushed", counts.commands},
                   {"rejected", counts.commands_rejected},
                   {"uplink_delay_s", player.link().command_delay.count()},
                   {"in_log", commands_in_log}};
}

void writeSummaryJson(const std::filesystem::path& file, const nlohmann::json& summary) {
  writeFileAtomically(file, summary.dump(2) + "\n");
}

}  // namespace spir::samples
