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
      {"frames", heights_.frames()},
      {"switch_jump_mean", heights_.meanSwitchJump()},
      {"note",
       "bbox height over frames where the robot is drawn and not cut by the border; "
       "switch_jump_mean: mean |change| / height where the background switched"}};
  s["background"] = {{"switches", switches_},
                     {"fallback_frames", fallbacks_},
                     {"mean_age_s", shown_ > 0 ? age_sum_ / static_cast<double>(shown_) : 0.0}};
}

void writeSummaryJson(const std::filesystem::path& file, const nlohmann::json& summary) {
  writeFileAtomically(file, summary.dump(2) + "\n");
}

}  // namespace spir::samples
