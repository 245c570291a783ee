// spir_view: drive the simulated robot yourself and watch it through SPIR.
//
// An OpenCV HighGUI window shows what the operator station would show while
// the robot drives the driving-school course under your keys, its camera
// frames and poses crossing the paper's narrow link in real time.
//
// It embeds the engine as a teleop GUI would: the main thread runs the robot
// side, the link and the window, pushes what arrives into one engine and
// sends the operator's commands (into the engine, and over the uplink to the
// simulated robot, which follows them through its response model and the
// typical disturbance); a spir::FrameSource renders the frames at 30 Hz on its
// own threads, and its sink leaves the newest frame in a mailbox that the
// window shows. Conditions B and C (and prediction, ghost, zoom, lines) are
// views of the same engine, changed at run time; resizing the window resizes
// the frames.
//
//   w / s      faster / slower (top speed 1.0 m/s, reverse to -0.5 m/s)
//   a / d      steer left / right;  space: stop and straighten
//   c          condition: C SPIR -> A front camera -> B existing SPIR -> C
//   z / l      C only: zoom on/off, guide lines on/off
//   p / g      C only: prediction off -> dead reckoning -> commands; ghost on/off
//   q / Esc    quit (prints what happened)
//
//   spir_view [--size WxH] [--link paper-spir|ideal] [--max-seconds S] [--autopilot]
//
// --autopilot drives the course with the scripted driver (keys still switch
// views); --max-seconds ends the session by itself (for tests and demos).

#include "replay/conditions.h"
#include "replay/display.h"
#include "replay/front_view.h"
#include "sim/in_flight.h"
#include "sim/plant.h"
#include "sim/simulator.h"

#include <spir/engine/engine.h>
#include <spir/engine/frame_source.h>
#include <spir/engine/jpeg.h>
#include <spir/engine/robot_file.h>
#include <spir/log/link_model.h>
#include <spir/raster/compositor.h>

#include <CLI/CLI.hpp>
#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

namespace {

using spir::RobotState;
using spir::StationTime;

constexpr const char* kWindow = "spir_view";

// One link (its channels and what is on the way) feeding some engines.
struct Link {
  spir::LinkModel model;
  spir::samples::InFlight<RobotState> poses;
  spir::samples::InFlight<spir::ImageMessage> images;

  Link(const std::string& preset, std::uint64_t seed) : model(spir::linkPreset(preset), seed) {}

  void offerPose(const RobotState& s) {
    for (const spir::Delivery& d : model.channel(spir::Stream::kPoses).offer(s.stamp, 64)) {
      poses.add(d.arrival, s);
    }
  }
  // A camera frame is offered in two steps, so that it is rendered and
  // encoded only when some link will deliver it: offer() decides (a link with
  // a bit rate needs the size first, so it gets the encoded bytes up front),
  // then send() queues the deliveries with the bytes.
  bool needsSize() const { return model.settings().images.bit_rate > 0.0; }
  std::vector<spir::Delivery> offer(spir::RobotTime stamp, std::size_t bytes) {
    return model.channel(spir::Stream::kImages).offer(stamp, bytes);
  }
  void send(const std::vector<spir::Delivery>& deliveries, std::vector<std::uint8_t> jpeg,
            const RobotState& s, const spir::CameraModel& camera,
            const spir::Pose3& robot_T_camera) {
    for (const spir::Delivery& d : deliveries) {
      images.add(d.arrival, {s.stamp, jpeg, camera, robot_T_camera, s.world_T_robot});
    }
  }
};

// The newest frame a FrameSource finished, handed from its sink (a pipeline
// thread) to the window (the main thread).
struct Mailbox {
  std::mutex mutex;
  cv::Mat frame;
  spir::FrameInfo info;
  bool fresh = false;
  std::uint64_t frames = 0;
  double render_ms = 0.0;

  void put(const cv::Mat& f, const spir::FrameInfo& i) {
    std::lock_guard lock(mutex);
    f.copyTo(frame);
    info = i;
    fresh = true;
    ++frames;
    render_ms += i.render_ms;
  }
  // Forgets an untaken frame (a condition switch: the old one's last frame
  // is not shown).
  void discard() {
    std::lock_guard lock(mutex);
    fresh = false;
  }
  // Swaps a frame that came since the last take into `out` (the buffers
  // trade places, both of the view's size: no copy, no allocation).
  bool take(cv::Mat& out, spir::FrameInfo& i) {
    std::lock_guard lock(mutex);
    if (!fresh) return false;
    std::swap(frame, out);
    i = info;
    fresh = false;
    return true;
  }
};

// The view's state the keys change: condition, zoom, lines, prediction, ghost.
struct ViewChoice {
  char condition = 'C';
  bool zoom = true;
  bool lines = true;
  bool ghost = false;
  spir::PredictionMode prediction = spir::PredictionMode::kOff;

  // The engine's view for conditions B, C and D (A is not the engine's).
  spir::ViewSettings settings(const std::string& link_preset) const {
    using spir::samples::Condition;
    if (condition == 'B') {
      spir::ViewSettings v = spir::samples::conditionView(Condition::kExistingSpir);
      v.link_label = "B existing SPIR | link " + link_preset;
      return v;
    }
    // C's view with the keys' toggles (D is C with prediction on).
    spir::ViewSettings v = spir::samples::conditionView(Condition::kSpir);
    v.zoom.mode = zoom ? spir::ZoomMode::kRobotCentred : spir::ZoomMode::kOff;
    v.guide_lines = lines;
    v.prediction.mode = prediction;
    v.ghost.enabled = ghost;
    v.link_label = std::string(prediction == spir::PredictionMode::kOff ? "C SPIR" : "D SPIR") +
                   (zoom ? "" : " zoom off") + (lines ? "" : " lines off") +
                   (prediction == spir::PredictionMode::kOff
                        ? ""
                        : std::string(" + prediction (") + spir::toString(prediction) + ")") +
                   " | link " + link_preset;
    return v;
  }
};

struct ViewOptions {
  int width = 960;
  int height = 720;
  std::string link_preset = "paper-spir";
  double max_seconds = 0.0;
  bool autopilot = false;
};

// One live session: the robot side (plant, camera, links) and the station
// side (one engine, its FrameSource, the window), stepped by the main thread.
class Session {
 public:
  explicit Session(const ViewOptions& o)
      : options_(o),
        sim_(simSettings()),
        robot_(sim_.robot()),
        driver_(sim_.course(), robot_.kinematics, 1.0, 4.0, 1),
        engine_(engineSettings(robot_, o.link_preset), spir::robotModelFor(robot_)),
        spir_link_(o.link_preset, 7),
        front_link_("paper-front", 8),
        plant_(robot_, spir::samples::Disturbance::typical(), startState(sim_),
               {spir::ClockOffset{}, engine_.settings().uplink_delay}),
        source_(engine_, sourceSettings(o, start_),
                [this](const cv::Mat& f, const spir::FrameInfo& i) { mailbox_.put(f, i); }),
        width_(o.width),
        height_(o.height),
        view_(o.height, o.width, CV_8UC3) {
    engine_.setView(choice_.settings(o.link_preset));
  }

  void run() {
    source_.start();
    cv::namedWindow(kWindow, cv::WINDOW_NORMAL | cv::WINDOW_GUI_NORMAL);
    cv::resizeWindow(kWindow, width_, height_);
    for (bool running = true; running;) {
      const double t = seconds();
      if (options_.max_seconds > 0.0 && t >= options_.max_seconds) break;
      driveRobotUntil(t);
      receive(spir::stationTime(t));
      followWindowSize();
      if (!source_.running()) source_.stop();  // a source that died: rethrow why
      show(t);
      // The source paces the SPIR frames; the window polls at about 60 Hz.
      const int key = cv::waitKey(15);
      if (key >= 0) running = onKey(static_cast<char>(key & 0xff));
    }
    source_.stop();
    report();
  }

 private:
  static spir::samples::SimSettings simSettings() {
    spir::samples::SimSettings s;
    s.duration = 1.0;  // the scripted drive is not used; we drive live
    return s;
  }
  static spir::EngineSettings engineSettings(const spir::RobotDescription& robot,
                                             const std::string& link_preset) {
    spir::EngineSettings e;
    e.robot = robot;
    e.uplink_delay = spir::linkPreset(link_preset).command_delay;
    return e;
  }
  static RobotState startState(const spir::samples::Simulator& sim) {
    RobotState s;
    s.stamp = spir::robotTime(0.0);
    s.world_T_robot = sim.course().poseAt(0.0);
    return s;
  }
  static spir::FrameSourceSettings sourceSettings(const ViewOptions& o,
                                                  std::chrono::steady_clock::time_point start) {
    spir::FrameSourceSettings fs;
    fs.rate = 30.0;
    fs.width = o.width;
    fs.height = o.height;
    fs.clock = [start] {
      return spir::stationTime(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    };
    return fs;
  }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

  // The robot side up to `t`: integrate at 50 Hz and send poses; the station
  // sends the operator's command every other tick (25 Hz); images at 10 Hz.
  void driveRobotUntil(double t) {
    while (next_pose_ <= t) {
      if (std::lround(next_pose_ / 0.02) % 2 == 0) sendCommand();
      const RobotState& state = plant_.step();
      next_pose_ += 0.02;
      spir_link_.offerPose(state);
      front_link_.offerPose(state);
      // A camera frame is due; when this machine renders the world slower
      // than real time, the camera drops frames: at most one a display frame.
      if (next_pose_ > next_image_ && next_image_ + 0.1 > t) offerCameraFrame(state);
      while (next_image_ < next_pose_) next_image_ += 0.1;
    }
  }

  void sendCommand() {
    spir::DriveInputs wanted{speed_, steering_};
    if (options_.autopilot) wanted = driver_.command(plant_.state());
    const spir::OperatorCommand command{spir::stationTime(next_pose_), wanted.speed,
                                        wanted.steering};
    engine_.pushCommand(command);
    plant_.send(command);
  }

  // Rendered and encoded only for a link that will send it (the paper's
  // links send one camera frame in 7 or 14).
  void offerCameraFrame(const RobotState& state) {
    const bool sized = spir_link_.needsSize() || front_link_.needsSize();
    if (sized) sim_.renderOnboard(state, camera_frame_);
    for (Link* link : {&spir_link_, &front_link_}) {
      std::vector<std::uint8_t> jpeg;
      if (sized) jpeg = link->model.encodeImage(camera_frame_);
      const std::vector<spir::Delivery> deliveries = link->offer(state.stamp, jpeg.size());
      if (deliveries.empty()) continue;
      if (!sized) {
        if (camera_frame_stamp_ != state.stamp) sim_.renderOnboard(state, camera_frame_);
        camera_frame_stamp_ = state.stamp;
        jpeg = link->model.encodeImage(camera_frame_);
      }
      link->send(deliveries, std::move(jpeg), state, sim_.camera(), robot_.robot_T_camera);
    }
  }

  // The station side: what arrived goes into the engine, and condition A's
  // newest front image.
  void receive(StationTime now) {
    spir_link_.poses.deliver(now, [&](const RobotState& s) { engine_.pushState(s); });
    spir_link_.images.deliver(now, [&](const spir::ImageMessage& m) { engine_.pushImage(m); });
    front_link_.poses.deliver(now, [](const RobotState&) {});
    front_link_.images.deliver(now, [&](const spir::ImageMessage& m) {
      const spir::JpegDecodeResult d = spir::decodeJpeg(m.jpeg, spir::JpegLimits{});
      if (d.ok() && (front_image_.empty() || m.stamp > front_stamp_)) {
        front_image_ = d.image;
        front_stamp_ = m.stamp;
      }
    });
  }

  // The window's size is the frames' size, once it has held for a few polls
  // (a window being laid out or dragged passes through others).
  void followWindowSize() {
    constexpr int kSteadyPolls = 10;  // about 150 ms of the window at one size
    const cv::Rect shown = cv::getWindowImageRect(kWindow);
    const bool other = shown.width >= spir::Engine::kMinOutputSize &&
                       shown.height >= spir::Engine::kMinOutputSize &&
                       shown.size() != cv::Size(width_, height_);
    steady_polls_ = other && shown.size() == last_shown_ ? steady_polls_ + 1 : 0;
    last_shown_ = shown.size();
    if (!other || steady_polls_ < kSteadyPolls) return;
    width_ = shown.width;
    height_ = shown.height;
    source_.resize(width_, height_);
    view_.create(height_, width_, CV_8UC3);
    std::printf("resized: %dx%d\n", width_, height_);
    std::fflush(stdout);
  }

  void show(double t) {
    if (choice_.condition == 'A') {
      if (front_image_.empty()) {
        spir::samples::drawFrontWaiting(view_);
      } else {
        spir::HudInfo hud;
        hud.background_age = toSeconds(spir::robotTime(t)) - toSeconds(front_stamp_);
        hud.newest_image_age = hud.background_age;
        hud.link = "A front camera | link paper-front";
        spir::samples::drawFrontView(front_compositor_, front_image_, hud, view_);
      }
    } else {
      spir::FrameInfo info;
      if (mailbox_.take(view_, info) && info.has_background && !announced_) {
        // Said once, for whoever drives this from a script: the view is live.
        std::printf("ready: first SPIR frame with a background at %.2f s\n", t);
        std::fflush(stdout);
        announced_ = true;
      }
    }
    ++frames_;
    cv::imshow(kWindow, view_);
  }

  // Applies a key; false to quit.
  bool onKey(char c) {
    const double limit = robot_.kinematics.max_steering;
    bool running = true;
    switch (c) {
      case 'w':
        speed_ = std::min(1.0, speed_ + 0.25);
        break;
      case 's':
        speed_ = std::max(-0.5, speed_ - 0.25);
        break;
      case 'a':
        steering_ = std::min(limit, steering_ + 0.1);
        break;
      case 'd':
        steering_ = std::max(-limit, steering_ - 0.1);
        break;
      case ' ':
        speed_ = 0.0;
        steering_ = 0.0;
        break;
      case 'c':
        choice_.condition = choice_.condition == 'C' ? 'A' : choice_.condition == 'A' ? 'B' : 'C';
        break;
      case 'z':
        choice_.zoom = !choice_.zoom;
        break;
      case 'l':
        choice_.lines = !choice_.lines;
        break;
      case 'g':
        choice_.ghost = !choice_.ghost;
        break;
      case 'p':
        choice_.prediction =
            static_cast<spir::PredictionMode>((static_cast<int>(choice_.prediction) + 1) % 3);
        break;
      case 'q':
      case 27:
        running = false;
        break;
      default:
        break;
    }
    engine_.setView(choice_.settings(options_.link_preset));  // takes effect at the next frame
    mailbox_.discard();  // a frame of the old view is not shown
    std::printf(
        "key '%c': condition %c, zoom %s, lines %s, prediction %s, ghost %s, "
        "speed %.2f m/s, steering %.2f rad\n",
        c == 27 ? 'E' : c, choice_.condition, choice_.zoom ? "on" : "off",
        choice_.lines ? "on" : "off", spir::toString(choice_.prediction),
        choice_.ghost ? "on" : "off", speed_, steering_);
    std::fflush(stdout);
    return running;
  }

  void report() const {
    const spir::FrameSourceStats stats = source_.stats();
    const spir::PlanarPose end = spir::toPlanar(plant_.state().world_T_robot);
    std::printf(
        "spir_view: %d window frames, %llu SPIR frames rendered (%.2f ms each), "
        "the source dropped %llu; the robot at (%.2f, %.2f), records: %zu\n",
        frames_, static_cast<unsigned long long>(mailbox_.frames),
        mailbox_.frames ? mailbox_.render_ms / static_cast<double>(mailbox_.frames) : 0.0,
        static_cast<unsigned long long>(stats.dropped), end.x, end.y, engine_.records().size());
  }

  const ViewOptions options_;
  const std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  spir::samples::Simulator sim_;
  const spir::RobotDescription robot_;
  spir::samples::Driver driver_;
  spir::Engine engine_;  // one engine; B, C and D are views of it
  ViewChoice choice_;
  Link spir_link_;
  Link front_link_;
  spir::samples::RobotPlant plant_;  // follows what reaches it over the uplink
  Mailbox mailbox_;
  spir::FrameSource source_;  // one source renders the condition on screen
  int width_;
  int height_;
  cv::Mat view_;
  cv::Mat camera_frame_;
  spir::RobotTime camera_frame_stamp_ = spir::robotTime(-1.0);  // what camera_frame_ shows
  spir::Compositor front_compositor_;
  cv::Mat front_image_;
  spir::RobotTime front_stamp_;
  double speed_ = 0.0;
  double steering_ = 0.0;
  double next_pose_ = 0.0;
  double next_image_ = 0.0;
  int steady_polls_ = 0;
  cv::Size last_shown_{0, 0};
  int frames_ = 0;
  bool announced_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_view: drive the simulated robot through the narrow link, live"};
  ViewOptions o;
  std::string size = "960x720";
  app.add_option("--size", size, "window size WxH")->capture_default_str();
  app.add_option("--link", o.link_preset, "the SPIR link: paper-spir or ideal")
      ->capture_default_str()
      ->check(CLI::IsMember({"paper-spir", "ideal"}));
  app.add_option("--max-seconds", o.max_seconds, "quit after this many seconds (0: never)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_flag("--autopilot", o.autopilot, "the scripted driver drives");
  CLI11_PARSE(app, argc, argv);
  if (const std::string why = spir::samples::sizeRefusal(size, o.width, o.height); !why.empty()) {
    std::fprintf(stderr, "spir_view: --size '%s': %s\n", size.c_str(), why.c_str());
    return 2;
  }
  if (const std::string why = spir::samples::displayRefusal(
          "spir_replay and spir_station --offscreen draw the same view without one");
      !why.empty()) {
    std::fprintf(stderr, "spir_view: %s\n", why.c_str());
    return 2;
  }
  try {
    Session(o).run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_view: %s\n", e.what());
    return 1;
  }
  return 0;
}
