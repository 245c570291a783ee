#include "replay/replay.h"

#include "replay/conditions.h"
#include "replay/front_view.h"
#include "replay/summary.h"

#include <spir/engine/robot_file.h>
#include <spir/log/log_player.h>
#include <spir/util/format.h>

#include <spir/engine/jpeg.h>
#include <spir/log/link_model.h>
#include <spir/raster/compositor.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <stdexcept>
#include <string_view>

namespace spir::samples {

namespace fs = std::filesystem;
using nlohmann::json;

double distanceToPolyline(const std::vector<Eigen::Vector2d>& line, const Eigen::Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < line.size(); ++i) {
    const Eigen::Vector2d& a = line[i];
    const Eigen::Vector2d& b = line[(i + 1) % line.size()];
    const double length2 = (b - a).squaredNorm();
    const double t = length2 > 0.0 ? std::clamp((p - a).dot(b - a) / length2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + t * (b - a) - p).squaredNorm());
  }
  return std::sqrt(best);
}

PolylineDistance::PolylineDistance(std::vector<Eigen::Vector2d> line, double cell)
    : line_(std::move(line)), cell_(cell) {
  if (line_.size() < 2 || !(cell_ > 0.0)) {
    throw std::invalid_argument("PolylineDistance: at least 2 points and a positive cell size");
  }
  Eigen::Vector2d lo = line_.front(), hi = line_.front();
  for (const Eigen::Vector2d& q : line_) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  origin_ = lo;
  columns_ = static_cast<long>((hi.x() - lo.x()) / cell_) + 1;
  rows_ = static_cast<long>((hi.y() - lo.y()) / cell_) + 1;
  if (columns_ * rows_ > 4'000'000) {  // a line spanning 4000 km at 2 m: coarser cells
    cell_ *= std::sqrt(static_cast<double>(columns_ * rows_) / 4e6);
    columns_ = static_cast<long>((hi.x() - lo.x()) / cell_) + 1;
    rows_ = static_cast<long>((hi.y() - lo.y()) / cell_) + 1;
  }
  cells_.resize(static_cast<std::size_t>(columns_ * rows_));
  for (std::size_t i = 0; i < line_.size(); ++i) {
    const Eigen::Vector2d a = line_[i], b = line_[(i + 1) % line_.size()];
    const long x0 = static_cast<long>((std::min(a.x(), b.x()) - origin_.x()) / cell_);
    const long x1 = static_cast<long>((std::max(a.x(), b.x()) - origin_.x()) / cell_);
    const long y0 = static_cast<long>((std::min(a.y(), b.y()) - origin_.y()) / cell_);
    const long y1 = static_cast<long>((std::max(a.y(), b.y()) - origin_.y()) / cell_);
    for (long y = y0; y <= y1; ++y) {
      for (long x = x0; x <= x1; ++x) {
        cells_[static_cast<std::size_t>(y * columns_ + x)].push_back(static_cast<std::uint32_t>(i));
      }
    }
  }
}

double PolylineDistance::segment(std::size_t i, const Eigen::Vector2d& p) const {
  const Eigen::Vector2d& a = line_[i];
  const Eigen::Vector2d& b = line_[(i + 1) % line_.size()];
  const double length2 = (b - a).squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(b - a) / length2, 0.0, 1.0) : 0.0;
  return (a + t * (b - a) - p).squaredNorm();
}

double PolylineDistance::operator()(const Eigen::Vector2d& p) const {
  // The cell of p, clamped into the grid; rings of cells around it. A
  // segment in ring r or beyond lies at least (r - 1) cells away (farther
  // still when p lies outside the grid), so the search stops once the best
  // is nearer than that.
  const double fx = std::clamp((p.x() - origin_.x()) / cell_, -1.0, static_cast<double>(columns_));
  const double fy = std::clamp((p.y() - origin_.y()) / cell_, -1.0, static_cast<double>(rows_));
  const long cx = std::clamp(static_cast<long>(std::floor(fx)), 0L, columns_ - 1);
  const long cy = std::clamp(static_cast<long>(std::floor(fy)), 0L, rows_ - 1);
  double best = std::numeric_limits<double>::infinity();
  const long rings = std::max(columns_, rows_);
  for (long r = 0; r <= rings; ++r) {
    const double bound = static_cast<double>(std::max(0L, r - 1)) * cell_;
    if (best <= bound * bound) break;
    for (long y = cy - r; y <= cy + r; ++y) {
      if (y < 0 || y >= rows_) continue;
      const bool edge_row = y == cy - r || y == cy + r;
      for (long x = cx - r; x <= cx + r; x += (edge_row ? 1 : 2 * r)) {
        if (x >= 0 && x < columns_) {
          for (std::uint32_t i : cells_[static_cast<std::size_t>(y * columns_ + x)]) {
            best = std::min(best, segment(i, p));
          }
        }
        if (r == 0) break;
      }
    }
  }
  return std::sqrt(best);
}

namespace {

// One condition as the replay runs it: its link, its view (B, C, D) or the
// front view (A), and its HUD label.
struct RunCondition {
  std::string name;  // the condition's letter
  std::string link;  // link preset or scenario name
  bool front = false;
  ViewSettings view;  // B, C, D (conditions.h)
  std::string label;  // HUD
};

RunCondition conditionFor(Condition which, const ReplayOptions& o) {
  RunCondition c;
  c.name = conditionName(which);
  c.link = o.link ? o.link->link.name : paperLink(which);
  c.front = which == Condition::kFrontCamera;
  if (!c.front) {
    c.view = conditionView(which);
    if (which != Condition::kExistingSpir) {
      if (o.selection) c.view.selection = *o.selection;
      if (o.zoom) c.view.zoom.mode = *o.zoom;
      if (o.zoom_min) c.view.zoom.s_min = *o.zoom_min;
      if (o.shadow) c.view.shadow = *o.shadow;
      c.view.inset = o.inset;
      if (o.prediction) c.view.prediction.mode = *o.prediction;
      if (o.ghost) c.view.ghost.enabled = *o.ghost;
    }
  }
  c.label = std::string(describe(which)) + " | link " + c.link;
  return c;
}

// One condition: its link, its engine (or the front view), its frames.csv.
class Run {
 public:
  Run(const RunCondition& condition, const Log& log, const RobotDescription& robot,
      const ReplayOptions& options, const fs::path& out_dir)
      : condition_(condition),
        log_(log),
        robot_(robot),
        options_(options),
        player_(
            log,
            LinkModel(options.link ? options.link->link : linkPreset(condition.link), options.seed),
            options.link ? options.link->clock_jump : std::nullopt) {
    fs::create_directories(out_dir);
    csv_path_ = out_dir / "frames.csv";
    summary_path_ = out_dir / "summary.json";
    csv_.open(csv_path_);
    if (!csv_) throw std::runtime_error("cannot write " + csv_path_.string());
    csv_ << framesCsvHeader() << '\n';
    if (options.frames_mcap) frames_mcap_.emplace(out_dir / "frames.mcap");

    if (!condition.front) {
      EngineSettings settings;
      settings.robot = robot;
      settings.view = condition.view;
      settings.view.distance_threshold = options.distance_threshold;
      settings.view.link_label = condition.label;
      settings.clock = player_.link().clock;
      settings.uplink_delay = player_.link().command_delay;
      settings.compositor.padding = options.padding;
      // The model the log carries (a recording's URDF), unless --robot names one.
      const bool log_model = log.model && options.robot.empty();
      engine_ = std::make_unique<Engine>(settings, log_model ? *log.model : robotModelFor(robot));
    }
  }

  const std::string& name() const { return condition_.name; }
  ClockOffset clock() const { return player_.link().clock; }

  // Everything that has arrived by `now` goes in, and the operator's
  // commands sent by then (the station's own: no link in between).
  void receive(StationTime now) {
    if (engine_) {
      player_.pushArrived(*engine_, now, robot_.robot_T_camera, counts_);
      return;
    }
    while (std::optional<PlaybackEvent> e = player_.next(now)) {
      if (e->kind == PlaybackEvent::Kind::kState) {
        ++counts_.states;
        if (!newest_pose_ || newest_pose_->stamp < e->state.stamp) newest_pose_ = e->state;
      } else if (e->kind == PlaybackEvent::Kind::kImage) {
        ++counts_.images;
        if (!e->jpeg.empty()) showFront(*e);
      }
    }
  }

  // The front-camera condition shows the newest image that decodes.
  void showFront(const PlaybackEvent& e) {
    if (front_ && front_stamp_ >= e.image->stamp) return;
    const JpegDecodeResult decoded = decodeJpeg(e.jpeg, JpegLimits{});
    if (decoded.error != JpegError::kNone) {
      ++counts_.images_rejected[toString(decoded.error)];
      return;
    }
    front_image_ = decoded.image;
    front_ = e.image->id;
    front_stamp_ = e.image->stamp;
  }

  // Renders the frame at `now` into `out` and writes its row.
  void render(int frame, StationTime now, cv::Mat& out,
              const std::function<void(const ReplayFrame&)>& on_frame) {
    ReplayFrame rf;
    rf.condition = condition_.name;
    rf.frame = frame;
    rf.image = &out;
    FramesCsvRow row;
    row.set("frame", std::to_string(frame));
    row.set("t", formatFixed(toSeconds(now), 4));
    double ms = 0.0;
    FrameInfo info;  // outlives the callback below, which sees it through rf.info
    if (engine_) {
      info = engine_->renderFrame(now, out);
      ms = info.render_ms;
      rf.info = &info;
      rf.engine = engine_.get();
      metrics_.addEngineFrame(info, out.size());
      setFrameInfo(row, info);
      if (info.has_background) {
        rf.image_id = imageIdAt(info.record_stamp);
        row.set("record_id", rf.image_id ? std::to_string(*rf.image_id) : "");
        writeTruthFields(info, clock().toRobot(now), row);
      }
    } else {
      const auto started = std::chrono::steady_clock::now();
      renderFront(now, out);
      ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
               .count();
      metrics_.addOtherFrame(
          ms, front_, front_ ? toSeconds(clock().toRobot(now)) - toSeconds(front_stamp_) : 0.0);
      if (front_) {
        rf.image_id = front_;
        writeFrontFields(row);
      }
      row.set("robot_px", "0");
    }
    row.set("frame_ms", formatFixed(ms, 3));
    csv_ << row.text() << '\n';
    if (frames_mcap_) frames_mcap_->add(toSeconds(now), row);
    if (on_frame) on_frame(rf);
  }

  json summary(const fs::path& log_dir) {
    csv_.close();
    if (!csv_) throw std::runtime_error("cannot finish " + csv_path_.string());
    if (frames_mcap_) frames_mcap_->close();
    json s;
    s["condition"] = condition_.name;
    s["link"] = condition_.link;
    s["log"] = fs::absolute(log_dir).lexically_normal().string();
    metrics_.writeTo(s);
    s["dropped_frames"] = 0;  // an offline replay renders every frame
    writePlaybackSummary(counts_, player_, engine_ ? engine_->poses().switches() : 0,
                         log_.commands.size(), s);
    s["prediction"] = toString(condition_.view.prediction.mode);
    if (engine_) {
      s["truth_error"] = truth_.toJson();
    } else {
      s["truth_error"] = nullptr;  // no robot is drawn
    }
    s["drive"] = driveMetrics();
    writeSummaryJson(summary_path_, s);
    return s;
  }

 private:
  // The log's poses are the robot's true states (docs/spec.md §9): what is drawn
  // against where the robot really is at the frame's display time.
  void writeTruthFields(const FrameInfo& info, RobotTime display, FramesCsvRow& row) {
    const Pose3 truth = truthAt(log_.poses, display).world_T_robot;
    const double position =
        (info.world_T_robot.translation() - truth.translation()).head<2>().norm();
    const double heading = std::abs(wrapAngle(yawOf(info.world_T_robot) - yawOf(truth)));
    row.set("true_x", formatFixed(truth.translation().x(), 4));
    row.set("true_y", formatFixed(truth.translation().y(), 4));
    row.set("true_yaw", formatFixed(yawOf(truth), 5));
    row.set("err_pos", formatFixed(position, 4));
    row.set("err_yaw", formatFixed(heading, 5));
    const auto drawn_px = info.project(info.world_T_robot.translation());
    const auto true_px = info.project(truth.translation());
    std::optional<double> px;
    if (drawn_px && true_px) {
      px = (*drawn_px - *true_px).norm();
      row.set("err_px", formatFixed(*px, 3));
    }
    truth_.add(position, heading, px);
  }

  void writeFrontFields(FramesCsvRow& row) {
    row.set("record_id", std::to_string(*front_));
    row.set("record_stamp", formatFixed(toSeconds(front_stamp_), 4));
    if (newest_pose_) {
      const Eigen::Vector3d p = newest_pose_->world_T_robot.translation();
      row.set("pose_stamp", formatFixed(toSeconds(newest_pose_->stamp), 4));
      row.set("robot_x", formatFixed(p.x(), 4));
      row.set("robot_y", formatFixed(p.y(), 4));
      row.set("robot_yaw", formatFixed(yawOf(newest_pose_->world_T_robot), 5));
    }
    // The whole image, unzoomed; no CG robot is drawn.
    row.set("theta",
            formatFixed(2.0 * std::atan(0.5 * log_.camera.height() / log_.camera.fy()), 6));
    row.set("zoom", "1.0000");
    row.set("crop_x", formatFixed(front_crop_.x, 3));
    row.set("crop_y", formatFixed(front_crop_.y, 3));
    row.set("crop_w", formatFixed(front_crop_.width, 3));
    row.set("crop_h", formatFixed(front_crop_.height, 3));
  }

  // The log id of the image the engine holds at `stamp` (the stamp pushed:
  // after a clock jump, the jumped one).
  std::optional<std::uint64_t> imageIdAt(RobotTime stamp) const {
    if (const std::optional<ClockJump>& jump = player_.clockJump();
        jump && stamp >= jump->at + jump->by) {
      stamp -= jump->by;
    }
    // To a microsecond: undoing a jump rounds.
    const Seconds tolerance(1e-6);
    const auto it = std::lower_bound(log_.images.begin(), log_.images.end(), stamp - tolerance,
                                     [](const LogImage& i, RobotTime t) { return i.stamp < t; });
    if (it == log_.images.end() || abs(it->stamp - stamp) > tolerance) return std::nullopt;
    return it->id;
  }

  void renderFront(StationTime now, cv::Mat& out) {
    if (out.empty()) out.create(options_.height, options_.width, CV_8UC3);
    if (front_image_.empty()) {
      drawFrontWaiting(out);
      return;
    }
    front_crop_ = letterboxCrop(front_image_.size(), out.size());
    const RobotTime robot_now = clock().toRobot(now);
    HudInfo hud;
    hud.background_age = toSeconds(robot_now) - toSeconds(front_stamp_);
    hud.newest_image_age = hud.background_age;
    hud.pose_age = newest_pose_ ? toSeconds(robot_now) - toSeconds(newest_pose_->stamp) : 1e9;
    hud.zoom = 1.0;
    hud.link = condition_.label;
    drawFrontView(compositor_, front_image_, hud, out);
  }

  json driveMetrics() const {
    json d;
    double length = 0.0;
    for (std::size_t i = 1; i < log_.poses.size(); ++i) {
      length += (log_.poses[i].world_T_robot.translation() -
                 log_.poses[i - 1].world_T_robot.translation())
                    .head<2>()
                    .norm();
    }
    const double duration =
        toSeconds(log_.poses.back().stamp) - toSeconds(log_.poses.front().stamp);
    d["duration_s"] = duration;
    d["length_m"] = length;
    d["average_speed_mps"] = duration > 0 ? length / duration : 0.0;
    if (log_.centre_line.size() >= 2) {
      double sum = 0.0;
      const PolylineDistance distance(log_.centre_line);
      for (const RobotState& s : log_.poses)
        sum += distance(s.world_T_robot.translation().head<2>());
      d["position_error"] = {{"sum_m", sum},
                             {"mean_m", sum / static_cast<double>(log_.poses.size())},
                             {"samples", log_.poses.size()}};
    } else {
      d["position_error"] = nullptr;  // the log has no centre line
    }
    return d;
  }

  RunCondition condition_;
  const Log& log_;
  RobotDescription robot_;
  const ReplayOptions& options_;
  LogPlayer player_;
  PlaybackCounts counts_;
  std::unique_ptr<Engine> engine_;
  // The front-camera condition's state.
  Compositor compositor_;
  cv::Mat front_image_;
  std::optional<std::uint64_t> front_;
  RobotTime front_stamp_;
  PixelRect front_crop_;
  std::optional<RobotState> newest_pose_;
  // frames.csv and the metrics.
  fs::path csv_path_;
  fs::path summary_path_;
  std::ofstream csv_;
  std::optional<McapFramesWriter> frames_mcap_;
  FrameMetrics metrics_;
  TruthErrors truth_;
};

}  // namespace

void checkOptions(const ReplayOptions& o) {
  // Checked before any work, with the documented ranges (replay.h).
  if (o.width < kMinReplaySize || o.height < kMinReplaySize || o.width > kMaxReplaySize ||
      o.height > kMaxReplaySize) {
    throw std::invalid_argument("--size: each side must lie in [" + std::to_string(kMinReplaySize) +
                                ", " + std::to_string(kMaxReplaySize) + "] px, got " +
                                std::to_string(o.width) + "x" + std::to_string(o.height));
  }
  if (!(o.fps >= kMinReplayFps && o.fps <= kMaxReplayFps)) {
    char text[120];
    std::snprintf(text, sizeof text, "--fps must lie in [%g, %g], got %.6g", kMinReplayFps,
                  kMaxReplayFps, o.fps);
    throw std::invalid_argument(text);
  }
  if (o.stills_every < 0) throw std::invalid_argument("--stills must be >= 0");
  if (!(o.distance_threshold > 0.0 && o.distance_threshold <= 1e4)) {
    throw std::invalid_argument("--threshold must lie in (0, 10000] m");
  }
  if (o.zoom_min && !(*o.zoom_min >= kMinReplayZoom && *o.zoom_min <= 1.0)) {
    throw std::invalid_argument("--zoom-min must lie in [0.01, 1]");
  }
  if (o.shadow && !(*o.shadow >= 0.0f && *o.shadow <= 1.0f)) {
    throw std::invalid_argument("--shadow must lie in [0, 1]");
  }
}

namespace {

// The robot to draw: the log's, or --robot's file (loadRobot: a YAML, URDF
// or mesh) at the log's camera mount, where the images were taken.
RobotDescription replayRobot(const ReplayOptions& options, const Log& log) {
  if (options.robot.empty()) return log.robot;
  RobotDescription robot;
  try {
    robot = loadRobot(options.robot, log.robot);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("--robot: ") + e.what());
  }
  robot.robot_T_camera = log.robot.robot_T_camera;
  robot.camera = log.robot.camera;
  return robot;
}

cv::VideoWriter openVideo(const ReplayOptions& options, cv::Size size) {
  cv::VideoWriter video;
  if (options.video.empty()) return video;
  if (options.video.has_parent_path()) fs::create_directories(options.video.parent_path());
  video.open(options.video.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), options.fps,
             size);
  if (!video.isOpened()) {
    throw std::runtime_error("cannot open a video writer for " + options.video.string() +
                             " (mp4v through OpenCV's FFmpeg backend)");
  }
  return video;
}

// Display frames on the station clock from the first to the last log stamp:
// the first frame's time and the count, bounded by kMaxReplayFrames.
std::pair<double, int> displayFrames(const ClockOffset& clock, const Log& log, double fps) {
  const double begin = toSeconds(clock.toStation(log.poses.front().stamp));
  const double end = toSeconds(clock.toStation(log.poses.back().stamp));
  const double span_frames = std::floor((end - begin) * fps) + 1.0;
  if (!(span_frames <= static_cast<double>(kMaxReplayFrames))) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "the log spans %.6g s: %.4g frames at %g fps, more than the %d a replay renders "
                  "(lower --fps)",
                  end - begin, span_frames, fps, kMaxReplayFrames);
    throw std::invalid_argument(text);
  }
  return {begin, static_cast<int>(span_frames)};
}

void writeStill(const fs::path& folder, const std::string& prefix, int frame,
                const cv::Mat& image) {
  char name[64];
  std::snprintf(name, sizeof name, "%s_%06d.png", prefix.c_str(), frame);
  if (!cv::imwrite((folder / name).string(), image)) {
    throw std::runtime_error("cannot write " + (folder / name).string());
  }
}

// A progress line on stderr at most every 2 s.
class Progress {
 public:
  explicit Progress(bool on) : on_(on) {}
  void frame(int done, int total) {
    if (!on_ || std::chrono::steady_clock::now() - last_ < std::chrono::seconds(2)) return;
    last_ = std::chrono::steady_clock::now();
    std::fprintf(stderr, "\rspir_replay: frame %d of %d (%.0f %%)", done, total,
                 100.0 * done / total);
  }
  void finish(int total) const {
    if (on_) std::fprintf(stderr, "\rspir_replay: %d frames done%20s\n", total, "");
  }

 private:
  bool on_;
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// summary.json: one condition's, or every condition's under "conditions"
// (written beside their folders) side by side.
json summarise(const ReplayOptions& options, std::vector<std::unique_ptr<Run>>& runs) {
  if (!options.side_by_side) return runs.front()->summary(options.log);
  json summary;
  summary["conditions"] = json::object();
  for (auto& run : runs) summary["conditions"][run->name()] = run->summary(options.log);
  writeSummaryJson(options.out / "summary.json", summary);
  return summary;
}

// The log: a directory, or an MCAP session or ROS 2 recording (whose robot,
// when it has no URDF, is --robot's).
Log replayLog(const ReplayOptions& options) {
  if (!isMcapPath(options.log)) return readLog(options.log);
  McapReadOptions read;
  read.topics = options.topics;
  read.package_path = options.package_path;
  if (!options.robot.empty()) read.robot = loadRobot(options.robot, defaultRobotDescription());
  return readMcapLog(options.log, read);
}

}  // namespace

json runReplay(const ReplayOptions& options,
               const std::function<void(const ReplayFrame&)>& on_frame) {
  checkOptions(options);
  const Log log = replayLog(options);
  const RobotDescription robot = replayRobot(options, log);
  const std::vector<Condition> conditions =
      options.side_by_side ? std::vector<Condition>(kConditions.begin(), kConditions.end())
                           : std::vector<Condition>{options.condition};
  std::vector<std::unique_ptr<Run>> runs;
  for (const Condition c : conditions) {
    runs.push_back(
        std::make_unique<Run>(conditionFor(c, options), log, robot, options,
                              options.side_by_side ? options.out / conditionName(c) : options.out));
  }
  const int W = options.width;
  const int H = options.height;
  cv::VideoWriter video = openVideo(options, {W * static_cast<int>(runs.size()), H});
  const fs::path stills = options.out / "stills";
  if (options.stills_every > 0) fs::create_directories(stills);
  const auto [begin, frames] = displayFrames(runs.front()->clock(), log, options.fps);
  std::vector<cv::Mat> views(runs.size());
  for (cv::Mat& v : views) v.create(H, W, CV_8UC3);
  cv::Mat row(H, W * static_cast<int>(runs.size()), CV_8UC3);
  Progress progress(options.progress);
  for (int f = 0; f < frames; ++f) {
    const StationTime now = stationTime(begin + f / options.fps);
    for (std::size_t r = 0; r < runs.size(); ++r) {
      runs[r]->receive(now);
      runs[r]->render(f, now, views[r], on_frame);
      views[r].copyTo(row(cv::Rect(static_cast<int>(r) * W, 0, W, H)));
    }
    if (video.isOpened()) video.write(row);
    if (options.stills_every > 0 && f % options.stills_every == 0) {
      writeStill(stills, options.side_by_side ? "side_by_side" : runs.front()->name(), f, row);
    }
    progress.frame(f + 1, frames);
  }
  progress.finish(frames);
  return summarise(options, runs);
}

}  // namespace spir::samples
