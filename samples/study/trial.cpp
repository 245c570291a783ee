#include "study/trial.h"

#include <spir/engine/robot_file.h>
#include <spir/log/log.h>
#include "replay/conditions.h"
#include "replay/front_view.h"
#include "sim/in_flight.h"
#include "sim/plant.h"
#include "sim/simulator.h"

#include <spir/engine/jpeg.h>
#include <spir/log/link_model.h>
#include <spir/util/file.h>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace spir::study {

const char* const kDisplayCsvHeader =
    "t,shown,drawn_x,drawn_y,drawn_yaw,age,metres_per_pixel,stale,zoom,speed,steering";

namespace {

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
      samples::drawFrontWaiting(out);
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
std::optional<double> metresPerPixel(const FrameInfo& info, int render_height, int display_height) {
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
  // A is not drawn by the engine; its engine (kept for the trial's measures)
  // has C's view.
  ViewSettings v =
      samples::conditionView(condition == Condition::kFrontCamera ? Condition::kSpir : condition);
  v.link_label = std::string(describe(condition)) + " | link " + link;
  return v;
}

namespace {

// One trial in flight: the robot side (plant, camera, link), the station side
// (engine or front screen) and the operator, stepped tick by tick.
class TrialRun {
 public:
  TrialRun(const PlannedTrial& trial, const TrialSettings& settings, Operator& op);
  TrialOutcome run();

 private:
  void openLog();
  void robotTick(long n);
  void offerCameraFrame(const RobotState& state);
  void deliver(double now);
  void displayFrame(double now);
  void writeStill();
  void writeDisplayRow(const Display& d, const DriveInputs& answer);

  const PlannedTrial& trial_;
  const TrialSettings& s_;
  Operator& op_;
  samples::Simulator sim_;
  const RobotDescription& robot_;
  const bool front_;
  const std::string link_name_;
  const LinkSettings link_settings_;
  const std::string label_;  // the HUD's, for condition A
  LinkModel link_;
  std::optional<Engine> engine_;
  FrontScreen screen_;
  samples::RobotPlant plant_;
  LapMeter meter_;
  std::optional<LogWriter> log_;
  std::ofstream display_csv_;
  samples::InFlight<RobotState> poses_;
  samples::InFlight<ImageMessage> images_;
  bool pixels_ = false;
  bool still_written_ = false;
  cv::Mat frame_;
  cv::Mat camera_frame_;
  DriveInputs inputs_;
  double next_display_ = 0.0;
  double pose_age_sum_ = 0.0;
  std::chrono::steady_clock::time_point wall_start_;
  TrialOutcome out_;
};

samples::SimSettings trialSim() {
  samples::SimSettings s;
  s.duration = 1.0;  // no scripted drive: the operator drives
  return s;
}

samples::RobotPlant makePlant(const samples::Simulator& sim, std::uint64_t seed,
                              Seconds command_delay) {
  samples::Disturbance disturbance = samples::Disturbance::typical();
  disturbance.seed = seed;
  RobotState start;
  start.stamp = robotTime(0.0);
  start.world_T_robot = sim.course().poseAt(0.0);
  return samples::RobotPlant(sim.robot(), disturbance, start, {ClockOffset{}, command_delay});
}

TrialRun::TrialRun(const PlannedTrial& trial, const TrialSettings& settings, Operator& op)
    : trial_(trial),
      s_(settings),
      op_(op),
      sim_(trialSim()),
      robot_(sim_.robot()),
      front_(trial.condition == Condition::kFrontCamera),
      link_name_(front_ ? settings.front_link : settings.spir_link),
      link_settings_(linkPreset(link_name_)),
      label_(std::string(describe(trial.condition)) + " | link " + link_name_),
      link_(link_settings_, trial.seed),
      plant_(makePlant(sim_, trial.seed, link_settings_.command_delay)),
      meter_(sim_.course(), 0.5 * (robot_.body.max().y() - robot_.body.min().y())) {
  if (!front_) {
    EngineSettings es;
    es.robot = robot_;
    es.uplink_delay = link_settings_.command_delay;
    es.view = viewFor(trial.condition, link_name_);
    engine_.emplace(es, robotModelFor(robot_));
  }
}

void TrialRun::openLog() {
  if (s_.log.empty()) return;
  log_.emplace(s_.log, robot_, sim_.camera(),
               "spir_study " + subjectName(trial_.subject) + " condition " +
                   conditionName(trial_.condition) + " order " + std::to_string(trial_.order),
               true, link_settings_.command_delay);
  log_->setCentreLine(sim_.course().centreLine());
  display_csv_.open(s_.log / "display.csv");
  display_csv_ << kDisplayCsvHeader << '\n';
  if (!display_csv_) throw std::runtime_error((s_.log / "display.csv").string() + ": cannot write");
}

// What the operator saw and answered, frame by frame (docs/study.md).
void TrialRun::writeDisplayRow(const Display& d, const DriveInputs& answer) {
  if (!display_csv_.is_open()) return;
  const bool shown = d.info ? d.info->has_background : d.front_stamp.has_value();
  const PlanarPose drawn = toPlanar(d.info ? d.info->world_T_robot : d.front_world_T_robot);
  const RobotTime stamp = d.info ? d.info->pose_stamp : d.front_stamp.value_or(RobotTime{});
  char row[320];
  std::snprintf(row, sizeof row, "%.3f,%d,%.4f,%.4f,%.5f,%.3f,%s,%d,%.3f,%.3f,%.4f", d.t,
                shown ? 1 : 0, drawn.x, drawn.y, drawn.yaw, shown ? d.t - toSeconds(stamp) : 0.0,
                d.metres_per_pixel ? std::to_string(*d.metres_per_pixel).c_str() : "",
                d.stale ? 1 : 0, d.info && d.info->zoom ? d.info->zoom->s : 1.0, answer.speed,
                answer.steering);
  display_csv_ << row << '\n';
}

TrialOutcome TrialRun::run() {
  op_.begin(trial_, robot_);
  if (op_.quit()) {  // at the instruction screen
    out_.started = false;
    out_.quit = true;
    return out_;
  }
  wall_start_ = std::chrono::steady_clock::now();  // the pace starts now
  openLog();
  pixels_ = op_.wantsPixels() || (!s_.still.empty() && !engine_);
  frame_.create(s_.render_height, s_.render_width, CV_8UC3);
  frame_.setTo(cv::Scalar::all(0));
  const double dt = plant_.period();
  for (long n = 0;; ++n) {
    if (meter_.done() || n * dt >= s_.time_limit || op_.quit()) break;
    robotTick(n);
    const double now = toSeconds(plant_.state().stamp);
    deliver(now);
    if (now + 1e-9 >= next_display_) displayFrame(now);
  }
  if (log_) log_->close();
  if (display_csv_.is_open()) display_csv_.close();
  out_.lap = meter_.measures();
  out_.quit = op_.quit();
  if (out_.frames_with_background > 0) {
    out_.mean_pose_age = pose_age_sum_ / out_.frames_with_background;
  }
  out_.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start_).count();
  return out_;
}

void TrialRun::writeStill() {
  // OpenCV 4.6's imencode is not safe from two threads at once (TSan: its
  // codec lookup races), and modelled trials run in parallel.
  static std::mutex encoding;
  std::vector<std::uint8_t> png;
  {
    std::lock_guard lock(encoding);
    if (!cv::imencode(".png", frame_, png)) throw std::runtime_error("cannot encode the still");
  }
  writeFileAtomically(s_.still, std::string(png.begin(), png.end()));
  still_written_ = true;
}

// The robot side of tick n: the command due (25 Hz), the plant's step, its
// state to the link and the lap, and the camera frame due (10 Hz).
void TrialRun::robotTick(long n) {
  const double dt = plant_.period();
  const long ticks_per_command = std::max(1L, std::lround(0.04 / dt));
  const long ticks_per_image = std::max(1L, std::lround(0.1 / dt));
  if (n % ticks_per_command == 0) {
    const OperatorCommand command{stationTime(n * dt), inputs_.speed, inputs_.steering};
    if (engine_) engine_->pushCommand(command);
    plant_.send(command);
    if (log_) log_->addCommand(command);
  }
  const RobotState state = plant_.step();
  meter_.add(state, dt);
  if (log_) log_->addPose(state);
  for (const Delivery& d : link_.channel(Stream::kPoses).offer(state.stamp, 64)) {
    poses_.add(d.arrival, state);
  }
  if ((n + 1) % ticks_per_image == 0) offerCameraFrame(state);
}

// Rendered and encoded only when the link sends it (or must know its size).
void TrialRun::offerCameraFrame(const RobotState& state) {
  const bool sized = link_settings_.images.bit_rate > 0.0;
  std::vector<std::uint8_t> jpeg;
  if (sized) {
    sim_.renderOnboard(state, camera_frame_);
    jpeg = link_.encodeImage(camera_frame_);
  }
  const std::vector<Delivery> deliveries =
      link_.channel(Stream::kImages).offer(state.stamp, jpeg.size());
  if (deliveries.empty()) return;
  if (!sized) {
    sim_.renderOnboard(state, camera_frame_);
    jpeg = link_.encodeImage(camera_frame_);
  }
  if (log_ && s_.log_images) log_->addImage(state.stamp, jpeg, state.world_T_robot);
  for (const Delivery& d : deliveries) {
    images_.add(d.arrival,
                {state.stamp, jpeg, sim_.camera(), robot_.robot_T_camera, state.world_T_robot});
  }
}

// The station side: what has arrived by `now` goes to the engine or the screen.
void TrialRun::deliver(double now) {
  poses_.deliver(stationTime(now), [&](const RobotState& p) {
    if (engine_) engine_->pushState(p);
  });
  images_.deliver(stationTime(now), [&](const ImageMessage& m) {
    ++out_.images_received;
    if (engine_) {
      engine_->pushImage(m);
    } else {
      screen_.receive(m, pixels_);
    }
  });
}

// One display frame: drawn, described, and handed to the operator.
void TrialRun::displayFrame(double now) {
  next_display_ += 1.0 / s_.display_rate;
  if (s_.pace == RunPace::kRealTime) {
    std::this_thread::sleep_until(wall_start_ + std::chrono::duration<double>(now));
  }
  Display display;
  display.t = now;
  display.condition = trial_.condition;
  FrameInfo info;
  if (engine_) {
    info = engine_->renderFrame(stationTime(now), frame_);
    display.info = &info;
    display.metres_per_pixel = metresPerPixel(info, s_.render_height, s_.display_height);
    display.guide_lines = trial_.condition != Condition::kExistingSpir;
    display.stale = info.stale;
    if (info.has_background) {
      ++out_.frames_with_background;
      pose_age_sum_ += now - toSeconds(info.pose_stamp);
    }
  } else {
    if (pixels_) screen_.draw(now, label_, frame_);
    display.front_stamp = screen_.stamp;
    display.front_world_T_robot = screen_.world_T_robot;
    display.stale = !screen_.stamp || now - toSeconds(*screen_.stamp) > StaleLimits{}.image_after;
  }
  if (pixels_) display.image = &frame_;
  if (!s_.still.empty() && !still_written_ && now + 1e-9 >= s_.still_at) writeStill();
  ++out_.frames;
  inputs_ = op_.act(display);
  writeDisplayRow(display, inputs_);
}

}  // namespace

TrialOutcome runTrial(const PlannedTrial& trial, const TrialSettings& s, Operator& op) {
  checkSettings(s);
  return TrialRun(trial, s, op).run();
}

}  // namespace spir::study
