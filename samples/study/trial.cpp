#include "trial.h"

#include "front_view.h"
#include "log.h"
#include "plant.h"
#include "simulator.h"

#include <spir/engine/jpeg.h>
#include <spir/engine/link_model.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <stdexcept>
#include <thread>

namespace spir::study {

namespace {

// Messages on their way, handed over when their arrival time comes.
template <class Message>
struct InFlight {
  std::deque<std::pair<double, Message>> queue;  // sorted by arrival (s)

  void add(double at, Message m) {
    auto it = std::upper_bound(queue.begin(), queue.end(), at,
                               [](double t, const auto& e) { return t < e.first; });
    queue.insert(it, {at, std::move(m)});
  }
  template <class F>
  void deliver(double now, F&& f) {
    while (!queue.empty() && queue.front().first <= now) {
      f(queue.front().second);
      queue.pop_front();
    }
  }
};

// The screen of condition A: the newest front image to arrive.
struct FrontScreen {
  Compositor compositor;
  cv::Mat image;
  std::optional<RobotTime> stamp;
  Pose3 world_T_robot = Pose3::Identity();

  void receive(const ImageMessage& m, bool decode) {
    if (stamp && m.stamp <= *stamp) return;  // an older one overtaken
    if (decode) {
      JpegDecodeResult d = decodeJpeg(m.jpeg, JpegLimits{});
      if (!d.ok()) return;
      image = std::move(d.image);
    }
    stamp = m.stamp;
    world_T_robot = m.world_T_robot.value_or(Pose3::Identity());
  }
  void draw(double now, const std::string& label, cv::Mat& out) const {
    if (!stamp || image.empty()) {
      out.setTo(cv::Scalar::all(40));
      return;
    }
    HudInfo hud;
    hud.background_age = now - toSeconds(*stamp);
    hud.newest_image_age = hud.background_age;
    hud.link = label;
    samples::drawFrontView(compositor, image, hud, out);
  }
};

// Metres per pixel at the robot's place, as on a display `display_height`
// high: a 1 m bar across the view direction at R's origin, projected.
std::optional<double> metresPerPixel(const FrameInfo& info, int render_height,
                                     int display_height) {
  if (!info.has_background) return std::nullopt;
  const Eigen::Vector3d origin = info.world_T_robot.translation();
  const Eigen::Vector3d across = info.world_T_camera.rotation().col(0);
  const auto a = info.project(origin - 0.5 * across);
  const auto b = info.project(origin + 0.5 * across);
  if (!a || !b) return std::nullopt;
  const double px = (*b - *a).norm() * double(display_height) / render_height;
  if (!(px > 1e-6)) return std::nullopt;
  return 1.0 / px;
}

void checkSettings(const TrialSettings& s) {
  if (!(s.time_limit > 0.0) || s.time_limit > kMaxTimeLimit) {
    throw std::invalid_argument("trial: time limit outside (0, 7200] s");
  }
  if (s.render_width < Engine::kMinOutputSize || s.render_height < Engine::kMinOutputSize ||
      s.display_width < 1 || s.display_height < 1 || !(s.display_rate > 0.0)) {
    throw std::invalid_argument("trial: render or display size or rate out of range");
  }
}

}  // namespace

ViewSettings viewFor(Condition condition, const std::string& link) {
  ViewSettings v;
  v.link_label = std::string(describe(condition)) + " | link " + link;
  switch (condition) {
    case Condition::kExisting:
      v.selection = SelectionRule::kDistanceThreshold;
      v.zoom.mode = ZoomMode::kOff;
      v.guide_lines = false;
      break;
    case Condition::kPredict:
      v.prediction.mode = PredictionMode::kCommands;
      v.ghost.enabled = true;
      [[fallthrough]];
    case Condition::kSpir:
    case Condition::kFront:  // not drawn by the engine
      v.selection = SelectionRule::kInView;
      v.zoom.mode = ZoomMode::kRobotCentred;
      v.guide_lines = true;
      break;
  }
  return v;
}

TrialOutcome runTrial(const PlannedTrial& trial, const TrialSettings& s, Operator& op) {
  checkSettings(s);
  samples::SimSettings sim_settings;
  sim_settings.duration = 1.0;  // no scripted drive: the operator drives
  samples::Simulator sim(sim_settings);
  const RobotDescription& robot = sim.robot();
  const bool front = trial.condition == Condition::kFront;
  const std::string link_name = front ? s.front_link : s.spir_link;
  const LinkSettings link_settings = linkPreset(link_name);
  LinkModel link(link_settings, trial.seed);

  std::optional<Engine> engine;
  if (!front) {
    EngineSettings es;
    es.robot = robot;
    es.uplink_delay = link_settings.command_delay;
    es.view = viewFor(trial.condition, link_name);
    engine.emplace(es, robotModelFor(robot));
  }
  FrontScreen screen;
  const std::string front_label = std::string(describe(trial.condition)) + " | link " + link_name;

  samples::Disturbance disturbance = samples::Disturbance::typical();
  disturbance.seed = trial.seed;
  RobotState start;
  start.stamp = robotTime(0.0);
  start.world_T_robot = sim.course().poseAt(0.0);
  samples::RobotPlant plant(robot, disturbance, start, {ClockOffset{}, link_settings.command_delay});
  LapMeter meter(sim.course(), 0.5 * (robot.body.max().y() - robot.body.min().y()));

  TrialOutcome out;
  op.begin(trial, robot);
  if (op.quit()) {  // at the instruction screen
    out.started = false;
    out.quit = true;
    return out;
  }
  const auto wall_start = std::chrono::steady_clock::now();  // the pace starts now
  std::optional<samples::LogWriter> log;
  if (!s.log.empty()) {
    log.emplace(s.log, robot, sim.camera(),
                "spir_study " + subjectName(trial.subject) + " condition " +
                    letter(trial.condition) + " order " + std::to_string(trial.order),
                true, link_settings.command_delay);
    log->setCentreLine(sim.course().centreLine());
  }

  InFlight<RobotState> poses;
  InFlight<ImageMessage> images;
  const bool pixels = op.wantsPixels();
  cv::Mat frame(s.render_height, s.render_width, CV_8UC3, cv::Scalar::all(0));
  cv::Mat camera_frame;
  DriveInputs inputs;
  const double dt = plant.period();
  const double frame_period = 1.0 / s.display_rate;
  double next_display = 0.0;
  double pose_age_sum = 0.0;
  const long ticks_per_command = std::max(1L, std::lround(0.04 / dt));  // 25 Hz
  const long ticks_per_image = std::max(1L, std::lround(0.1 / dt));     // 10 Hz
  for (long n = 0;; ++n) {
    const double t = n * dt;
    if (meter.done() || t >= s.time_limit || op.quit()) break;
    if (n % ticks_per_command == 0) {
      const OperatorCommand command{stationTime(t), inputs.speed, inputs.steering};
      if (engine) engine->pushCommand(command);
      plant.send(command);
      if (log) log->addCommand(command);
    }
    const RobotState state = plant.step();
    meter.add(state, dt);
    if (log) log->addPose(state);
    for (const Delivery& d : link.channel(Stream::kPoses).offer(state.stamp, 64)) {
      poses.add(toSeconds(d.arrival), state);
    }
    if ((n + 1) % ticks_per_image == 0) {
      // Rendered and encoded only when the link sends it (or must know its size).
      const bool sized = link_settings.images.bit_rate > 0.0;
      std::vector<std::uint8_t> jpeg;
      if (sized) {
        sim.renderOnboard(state, camera_frame);
        jpeg = link.encodeImage(camera_frame);
      }
      const std::vector<Delivery> deliveries =
          link.channel(Stream::kImages).offer(state.stamp, jpeg.size());
      if (!deliveries.empty()) {
        if (!sized) {
          sim.renderOnboard(state, camera_frame);
          jpeg = link.encodeImage(camera_frame);
        }
        if (log && s.log_images) log->addImage(state.stamp, jpeg, state.world_T_robot);
        for (const Delivery& d : deliveries) {
          images.add(toSeconds(d.arrival), {state.stamp, jpeg, sim.camera(),
                                            robot.robot_T_camera, state.world_T_robot});
        }
      }
    }

    const double now = toSeconds(state.stamp);
    poses.deliver(now, [&](const RobotState& p) {
      if (engine) engine->pushState(p);
    });
    images.deliver(now, [&](const ImageMessage& m) {
      ++out.images_received;
      if (engine) {
        engine->pushImage(m);
      } else {
        screen.receive(m, pixels);
      }
    });
    if (now + 1e-9 < next_display) continue;
    next_display += frame_period;
    if (s.pace == RunPace::kRealTime) {
      std::this_thread::sleep_until(wall_start + std::chrono::duration<double>(now));
    }
    Display display;
    display.t = now;
    display.condition = trial.condition;
    FrameInfo info;
    if (engine) {
      info = engine->renderFrame(stationTime(now), frame);
      display.info = &info;
      display.metres_per_pixel = metresPerPixel(info, s.render_height, s.display_height);
      display.guide_lines = trial.condition != Condition::kExisting;
      display.stale = info.stale;
      if (info.has_background) {
        ++out.frames_with_background;
        pose_age_sum += now - toSeconds(info.pose_stamp);
      }
    } else {
      if (pixels) screen.draw(now, front_label, frame);
      display.front_stamp = screen.stamp;
      display.front_world_T_robot = screen.world_T_robot;
      display.stale = !screen.stamp || now - toSeconds(*screen.stamp) >
                                               CompositorSettings{}.image_stale_after;
    }
    if (pixels) display.image = &frame;
    ++out.frames;
    inputs = op.act(display);
  }
  if (log) log->close();
  out.lap = meter.measures();
  out.quit = op.quit();
  if (out.frames_with_background > 0) out.mean_pose_age = pose_age_sum / out.frames_with_background;
  out.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return out;
}

}  // namespace spir::study
