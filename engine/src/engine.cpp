#include "spir/engine/engine.h"

#include "frame_work.h"

#include "spir/util/file.h"
#include "spir/util/parallel.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace spir {

namespace {

std::unique_ptr<SelectionPolicy> makePolicy(const ViewSettings& v, const RobotDescription& robot) {
  if (v.selection == SelectionRule::kInView) {
    return std::make_unique<InViewPolicy>(robot.body, v.in_view);
  }
  return std::make_unique<DistanceThresholdPolicy>(v.distance_threshold, robot.body);
}

std::shared_ptr<const EngineView> makeView(const ViewSettings& view,
                                           const RobotDescription& robot) {
  const GhostSettings& g = view.ghost;
  if (!(g.opacity > 0.0f && g.opacity <= 1.0f) || !(g.tint >= 0.0f && g.tint <= 1.0f) ||
      (g.downscale != 1 && g.downscale != 2 && g.downscale != 4) || !(g.min_offset >= 0.0) ||
      !(g.min_turn >= 0.0)) {
    throw std::invalid_argument(
        "ViewSettings.ghost: opacity in (0, 1], tint in [0, 1], downscale 1, 2 or 4, offsets >= 0");
  }
  if (!(view.prediction.max_horizon.count() >= 0.0 &&
        view.prediction.max_horizon.count() <= 60.0)) {
    throw std::invalid_argument("ViewSettings.prediction.max_horizon: must lie in [0, 60] s");
  }
  // Everything a frame would otherwise refuse mid-way, refused here.
  validate(view.zoom);
  validate(view.lines);
  validate(view.axle_style);
  validate(view.path_style);
  validate(view.committed_style);
  validate(view.mark_style);
  validate(view.shading);
  if (!(view.shadow >= 0.0f && view.shadow <= 1.0f)) {
    throw std::invalid_argument("ViewSettings.shadow: must lie in [0, 1]");
  }
  if (!(view.inset_width >= 0.05 && view.inset_width <= 0.9)) {
    throw std::invalid_argument("ViewSettings.inset_width: must lie in [0.05, 0.9]");
  }
  auto out = std::make_shared<EngineView>();
  out->settings = view;
  out->policy = makePolicy(view, robot);  // throws for inconsistent selection options
  return out;
}

// The same view at 1/downscale of the size in each direction: the ghost is
// cast by the zoomed camera at a fraction of its resolution.
CameraModel scaledCamera(const CameraModel& camera, int downscale) {
  if (downscale == 1) return camera;
  return camera.cropped(
      {-0.5, -0.5, static_cast<double>(camera.width()), static_cast<double>(camera.height())},
      (camera.width() + downscale - 1) / downscale, (camera.height() + downscale - 1) / downscale);
}

}  // namespace

std::optional<Eigen::Vector2d> FrameInfo::project(const Eigen::Vector3d& point_W) const {
  if (!has_background || !zoom) return std::nullopt;
  return zoom->output.project(world_T_camera.inverse() * point_W);
}

Engine::Engine(EngineSettings settings, RobotModel model)
    : settings_(std::move(settings)),
      poses_(settings_.poses),
      records_(settings_.store),
      commands_(settings_.commands),
      view_(makeView(settings_.view, settings_.robot)),
      clock_offset_s_(settings_.clock.robotMinusStation().count()),
      caster_(std::move(model)),
      shadow_(caster_),
      outline_R_(outlinePoints(caster_.model())),
      compositor_(settings_.compositor),
      work_(std::make_unique<FrameWork>()) {
  if (!(settings_.uplink_delay.count() >= 0.0 && settings_.uplink_delay.count() <= 60.0)) {
    throw std::invalid_argument("EngineSettings.uplink_delay: must lie in [0, 60] s");
  }
}

Engine::~Engine() = default;

RecordStore::InsertResult Engine::pushImage(ImageMessage message) {
  return records_.insert(std::move(message), &poses_);
}

StateInsert Engine::pushState(const RobotState& state) {
  return poses_.insert(state);
}

CommandInsert Engine::pushCommand(const OperatorCommand& command) {
  return commands_.insert(command);
}

void Engine::setView(const ViewSettings& view) {
  std::shared_ptr<const EngineView> next = makeView(view, settings_.robot);
  std::lock_guard lock(view_mutex_);
  view_.swap(next);
}

ViewSettings Engine::view() const {
  return currentView()->settings;
}

std::shared_ptr<const EngineView> Engine::currentView() const {
  std::lock_guard lock(view_mutex_);
  return view_;
}

const RobotLayer& Engine::robotLayer() const {
  return work_->robot_layer;
}

FrameInfo Engine::renderFrame(StationTime now, cv::Mat& out) {
  if (out.empty()) out.create(720, 1280, CV_8UC3);
  if (out.type() != CV_8UC3 && out.type() != CV_8UC4) {
    throw std::invalid_argument("Engine::renderFrame: the output must be CV_8UC3 or CV_8UC4");
  }
  if (out.cols < kMinOutputSize || out.rows < kMinOutputSize) {
    throw std::invalid_argument("Engine::renderFrame: the output must be at least 16x16 pixels");
  }
  FrameWork& work = *work_;
  work.target = &out;
  plan(now, work);
  if (fetch(work)) {
    // The background's resample and the robot's ray casting share nothing:
    // run side by side, a thread that is preempted inside one does not hold
    // up the other (each is parallel inside too).
    const auto resample = [&] {
      compositor_.resample(*work.background, work.info.zoom->crop, work.bgr());
    };
    detail::parallelInvoke(resample, [&] { cast(work); });
  }
  finish(work);
  work.target = nullptr;
  return work.info;
}

void Engine::setClockOffset(ClockOffset clock) {
  if (!std::isfinite(clock.robotMinusStation().count())) {
    throw std::invalid_argument("Engine::setClockOffset: the offset must be finite");
  }
  clock_offset_s_.store(clock.robotMinusStation().count());
}

ClockOffset Engine::clockOffset() const {
  return ClockOffset(Seconds(clock_offset_s_.load()));
}

RobotState Engine::predictNow(const EngineView& view, const RobotState& latest, RobotTime robot_now,
                              const ClockOffset& clock) {
  const PredictionSettings& prediction = view.settings.prediction;
  if (prediction.mode == PredictionMode::kCommands) {
    // The commands that can act between the state's stamp and now: sent
    // from (stamp - uplink) on, plus the one in force then.
    commands_.window(clock.toStation(latest.stamp - settings_.uplink_delay),
                     clock.toStation(robot_now - settings_.uplink_delay), command_window_);
  } else {
    command_window_.clear();
  }
  const Prediction p =
      predict(settings_.robot.kinematics, settings_.robot.dynamics, latest, robot_now, prediction,
              command_window_, {clock, settings_.uplink_delay});
  return p.state;
}

namespace {

// plan(): the record's past camera sees the robot at its drawn pose (and the
// ghost at the received one); the zoom, where the robot's origin falls, and
// whether the ghost is far enough off to draw.
void placeRobot(const RobotDescription& robot, std::span<const Eigen::Vector3d> outline_R,
                const ViewSettings& view, const PastImageRecord& record, FrameWork& work) {
  FrameInfo& info = work.info;
  const Pose3 camera_T_world = info.world_T_camera.inverse();
  work.camera_T_robot = camera_T_world * work.drawn.world_T_robot;
  work.camera_T_ghost = camera_T_world * work.latest.world_T_robot;
  info.zoom = computeZoom(record.camera, work.camera_T_robot, robot.body, robot.height(), view.zoom,
                          work.width(), work.height(), outline_R);
  info.origin_px = info.zoom->output.project(work.camera_T_robot.translation());
  const GhostSettings& ghost = view.ghost;
  const Pose3 offset = work.latest.world_T_robot.inverse() * work.drawn.world_T_robot;
  info.ghost_drawn = ghost.enabled && (offset.translation().head<2>().norm() > ghost.min_offset ||
                                       std::abs(yawOf(offset)) > ghost.min_turn);
}

}  // namespace

void Engine::plan(StationTime now, FrameWork& work) {
  work.started = std::chrono::steady_clock::now();
  work.info = FrameInfo{};
  work.info.t = now;
  work.record.reset();
  work.newest.reset();
  work.background.reset();
  work.waiting = nullptr;
  work.view = currentView();
  const EngineView& view = *work.view;
  const ClockOffset clock = clockOffset();
  const RobotTime robot_now = clock.toRobot(now);
  poses_.expectNow(robot_now);

  const std::optional<RobotState> latest = poses_.newest();
  Selection selection;
  if (latest) {
    work.latest = *latest;
    work.drawn = predictNow(view, *latest, robot_now, clock);
    selection =
        view.policy->select({records_, work.drawn.world_T_robot, work.drawn.stamp, current_});
  }
  if (!latest || !selection.record) {
    work.waiting = !latest ? "waiting for robot state" : "waiting for images";
    return;
  }
  work.record = selection.record;
  const PastImageRecord& record = *selection.record;
  if (current_ != record.id) {
    // Only a change of background takes the store's writer lock.
    current_ = record.id;
    records_.setOnScreen(record.id);
  }
  FrameInfo& info = work.info;
  info.has_background = true;
  info.record_id = record.id;
  info.record_stamp = record.stamp;
  info.pose_stamp = latest->stamp;
  info.world_T_robot = work.drawn.world_T_robot;
  info.received_world_T_robot = latest->world_T_robot;
  info.world_T_camera = record.world_T_camera();
  info.prediction = view.settings.prediction.mode;
  info.horizon = work.drawn.stamp - latest->stamp;
  info.selection = selection.kind;
  work.command = view.settings.prediction.mode == PredictionMode::kCommands ? commands_.newest()
                                                                            : std::nullopt;
  placeRobot(settings_.robot, outline_R_, view.settings, record, work);
  fillHud(now, robot_now, selection, work);
}

void Engine::fillHud(StationTime now, RobotTime robot_now, const Selection& selection,
                     FrameWork& work) {
  FrameInfo& info = work.info;
  HudInfo& hud = work.hud;
  // Field by field, not `hud = HudInfo{}`: the label's string keeps its
  // buffer from frame to frame instead of reallocating it.
  hud.background_age = (robot_now - work.record->stamp).count();
  hud.pose_age = (robot_now - work.latest.stamp).count();
  const RecordPtr& newest = work.newest = records_.newest();
  hud.newest_image_age = newest ? (robot_now - newest->stamp).count() : 0.0;
  if (newest) info.newest_image_stamp = newest->stamp;
  hud.zoom = info.zoom->s;
  hud.padded = info.zoom->padded;
  hud.link.assign(work.view->settings.link_label);
  hud.fallback = selection.fallback();
  hud.predicted = info.prediction != PredictionMode::kOff;
  hud.prediction_horizon = info.horizon.count();
  noticeFarFuture(now, hud);
  info.stale = isStale(hud, settings_.stale);
  writeHudText(hud, settings_.stale, work.hud_text);
}

void Engine::noticeFarFuture(StationTime now, HudInfo& hud) {
  // Far-future stamps refused, or a clock jump followed: said on screen for
  // kNoticeSeconds after the last one.
  const std::uint64_t refused =
      poses_.count(StateInsert::kFarFuture) + records_.count(RecordInsert::kFarFuture);
  const std::uint64_t jumps = poses_.switches();
  if (refused != far_refused_ || jumps != clock_jumps_) {
    far_refused_ = refused;
    clock_jumps_ = jumps;
    notice_since_ = now;
    notice_ = std::to_string(refused) + " far-future stamps refused, " + std::to_string(jumps) +
              " robot clock jumps followed";
  }
  const bool show = !notice_.empty() && now - notice_since_ <= Seconds(kNoticeSeconds);
  hud.notice.assign(show ? notice_ : std::string());
}

void Engine::prepare(FrameWork& work) const {
  if (fetch(work)) compositor_.resample(*work.background, work.info.zoom->crop, work.bgr());
}

bool Engine::fetch(FrameWork& work) const {
  if (!work.waiting) {
    // A decode on a cache miss happens here, off the serial stages.
    work.background = records_.decoded(work.info.record_id);
    if (!work.background) work.waiting = "waiting for images";
    work.inset.reset();
    if (work.view->settings.inset && work.newest) {
      // The newest record plan() saw, as the HUD's ages are.
      work.inset = records_.decoded(work.newest->id);
      work.inset_stamp = work.newest->stamp;
    }
  }
  if (!work.waiting) return true;
  // Nothing to show yet: a plain screen that says what is missing.
  cv::Mat& frame = work.bgr();
  work.info.has_background = false;
  work.info.zoom.reset();
  work.info.origin_px.reset();
  work.info.stale = true;
  paintWaitingScreen(work.waiting, frame);
  return false;
}

void Engine::cast(FrameWork& work) {
  if (work.waiting) return;
  const ViewSettings& view = work.view->settings;
  const auto [left, right] = ackermannWheelAngles(settings_.robot.kinematics, work.drawn.steering);
  steeredPartTransforms(caster_.model(), left, right, part_transforms_);
  caster_.setPartTransforms(part_transforms_);  // re-commits only on a change
  caster_.render(work.info.zoom->output, work.camera_T_robot.inverse(), view.shading,
                 work.robot_layer);
  if (work.info.ghost_drawn) {
    // The ghost shares the drawn robot's wheel angles (no second commit) and
    // is cast at a fraction of the resolution, without anti-aliasing.
    ShadingSettings shading = view.shading;
    shading.antialias = false;
    shading.supersample_everything = false;
    caster_.render(scaledCamera(work.info.zoom->output, view.ghost.downscale),
                   work.camera_T_ghost.inverse(), shading, work.ghost_layer);
  }
}

void Engine::finish(FrameWork& work) const {
  FrameInfo& info = work.info;
  cv::Mat& frame = work.bgr();
  if (!work.waiting) {
    const ViewSettings& view = work.view->settings;
    // The shadow darkens the background; the robot goes over it.
    if (view.shadow > 0.0f) {
      const cv::Mat* cover =
          work.robot_layer.alpha.size() == frame.size() ? &work.robot_layer.alpha : nullptr;
      shadow_.apply(info.zoom->output, work.camera_T_robot.inverse(), view.shadow, frame, cover);
    }
    work.line_layer.clear(frame.cols, frame.rows);
    if (view.guide_lines) drawGuideLines(work);
    measureRobot(work.robot_layer, info);  // the drawn robot only, before the ghost joins it
    if (info.ghost_drawn) {
      const GhostSettings& g = view.ghost;
      mergeGhost(work.ghost_layer, g.downscale, g, work.robot_layer);
    }
    compositor_.overlay(&work.robot_layer, &work.line_layer, view.hud ? &work.hud_text : nullptr,
                        frame);
    if (work.inset) drawInset(work);
  }
  if (work.target && work.target->type() == CV_8UC4) {
    cv::cvtColor(frame, *work.target, cv::COLOR_BGR2BGRA);
  }
  info.render_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - work.started)
          .count();
}

void Engine::drawInset(FrameWork& work) const {
  // The newest image, letterboxed into the bottom-right corner above the
  // HUD's bottom lines, in a white frame, with its age at the display time.
  cv::Mat& frame = work.bgr();
  const cv::Mat& image = *work.inset;
  const int w = std::max(8, static_cast<int>(work.view->settings.inset_width * frame.cols));
  const int h = std::max(8, w * image.rows / std::max(1, image.cols));
  const int margin = std::max(4, frame.rows / 60);
  const int bottom = frame.rows - margin - frame.rows / 8;  // above the alarm and warning lines
  const cv::Rect box(frame.cols - margin - w, bottom - h, w, h);
  if (box.x < 2 || box.y < 2) return;  // no room at this size
  cv::Mat inside = frame(box);
  compositor_.resample(
      image, {-0.5, -0.5, static_cast<double>(image.cols), static_cast<double>(image.rows)},
      inside);
  cv::rectangle(frame, box + cv::Point(-2, -2) + cv::Size(3, 3), cv::Scalar(255, 255, 255), 2);
  char label[48];
  const double age = toSeconds(clockOffset().toRobot(work.info.t)) - toSeconds(work.inset_stamp);
  std::snprintf(label, sizeof label, "newest image %.1f s old", age);
  const double scale = std::max(0.35, frame.rows / 1800.0);
  cv::putText(frame, label, {box.x + 4, box.y + box.height - 6}, cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  work.info.inset = box;
}

void Engine::drawGuideLines(FrameWork& work) const {
  const ViewSettings& view = work.view->settings;
  // The lines start at the drawn pose; with commands they show where the
  // operator's newest command would take the robot from there.
  RobotState state = work.drawn;
  if (work.command) {
    const DriveInputs wanted{work.command->speed, work.command->steering};
    state.speed = wanted.speed;
    if (settings_.robot.kinematics.type == DriveType::kSkidSteer) {
      state.yaw_rate = wanted.steering;
    } else {
      state.steering = wanted.steering;
    }
  }
  GuideLineSettings lines = view.lines;
  lines.committed_seconds = settings_.uplink_delay.count();
  computeGuideLines(settings_.robot.kinematics, state, lines, work.guide_lines);
  work.polylines.resize(work.guide_lines.lines.size());
  for (std::size_t i = 0; i < work.guide_lines.lines.size(); ++i) {
    const GuideLine& line = work.guide_lines.lines[i];
    Polyline3& drawn = work.polylines[i];
    drawn.points.assign(line.points_R.begin(), line.points_R.end());
    drawn.style = line.kind == GuideKind::kAxleExtension ? view.axle_style
                  : line.kind == GuideKind::kWheelPath   ? view.path_style
                  : line.kind == GuideKind::kCommitted   ? view.committed_style
                                                         : view.mark_style;
  }
  drawLines(work.info.zoom->output, work.camera_T_robot, work.polylines, work.line_layer);
}

void Engine::measureRobot(const RobotLayer& layer, FrameInfo& info) {
  const cv::Rect b = layer.bounds;
  if (b.area() <= 0) return;
  int x0 = b.x + b.width, y0 = b.y + b.height, x1 = -1, y1 = -1;
  for (int y = b.y; y < b.y + b.height; ++y) {
    const float* a = layer.alpha.ptr<float>(y);
    for (int x = b.x; x < b.x + b.width; ++x) {
      if (a[x] <= 0.5f) continue;
      ++info.robot_pixels;
      x0 = std::min(x0, x);
      y0 = std::min(y0, y);
      x1 = std::max(x1, x);
      y1 = std::max(y1, y);
    }
  }
  if (info.robot_pixels > 0) info.robot_bbox = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
}

}  // namespace spir
