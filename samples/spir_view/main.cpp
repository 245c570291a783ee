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

#include "front_view.h"
#include "in_flight.h"
#include "plant.h"
#include "simulator.h"

#include <spir/engine/engine.h>
#include <spir/engine/frame_source.h>
#include <spir/engine/jpeg.h>
#include <spir/engine/link_model.h>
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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_view: drive the simulated robot through the narrow link, live"};
  std::string size = "960x720";
  std::string link_preset = "paper-spir";
  double max_seconds = 0.0;
  bool autopilot = false;
  app.add_option("--size", size, "window size WxH")->capture_default_str();
  app.add_option("--link", link_preset, "the SPIR link: paper-spir or ideal")
      ->capture_default_str()->check(CLI::IsMember({"paper-spir", "ideal"}));
  app.add_option("--max-seconds", max_seconds, "quit after this many seconds (0: never)")
      ->check(CLI::Range(0.0, 1e6));
  app.add_flag("--autopilot", autopilot, "the scripted driver drives");
  CLI11_PARSE(app, argc, argv);
  int W = 0, H = 0;
  if (!spir::samples::parseSize(size, W, H)) {
    std::fprintf(stderr, "spir_view: --size must look like 960x720\n");
    return 2;
  }

  try {
    spir::samples::SimSettings sim_settings;
    sim_settings.duration = 1.0;  // the scripted drive is not used; we drive live
    spir::samples::Simulator sim(sim_settings);
    const spir::RobotDescription& robot = sim.robot();
    spir::samples::Driver driver(sim.course(), robot.kinematics, 1.0, 4.0, 1);

    // One engine; B and C are views of it.
    spir::EngineSettings engine_settings;
    engine_settings.robot = robot;
    engine_settings.uplink_delay = spir::linkPreset(link_preset).command_delay;
    spir::Engine engine(engine_settings, spir::robotModelFor(robot));
    char condition = 'C';
    bool zoom = true, lines = true, ghost = false;
    spir::PredictionMode prediction = spir::PredictionMode::kOff;
    const auto viewFor = [&] {
      spir::ViewSettings v;
      if (condition == 'B') {
        v.selection = spir::SelectionRule::kDistanceThreshold;
        v.zoom.mode = spir::ZoomMode::kOff;
        v.guide_lines = false;
        v.link_label = "B existing SPIR | link " + link_preset;
        return v;
      }
      v.selection = spir::SelectionRule::kInView;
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
    };
    engine.setView(viewFor());
    Link spir_link(link_preset, 7);
    Link front_link("paper-front", 8);
    spir::Compositor front_compositor;
    cv::Mat front_image;
    spir::RobotTime front_stamp;

    // One source at a time renders the condition on screen.
    const auto start = std::chrono::steady_clock::now();
    const auto stationNow = [start] {
      return spir::stationTime(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    };
    Mailbox mailbox;
    spir::FrameSourceSettings fs;
    fs.rate = 30.0;
    fs.width = W;
    fs.height = H;
    fs.clock = stationNow;
    spir::FrameSource source(
        engine, fs, [&mailbox](const cv::Mat& f, const spir::FrameInfo& i) { mailbox.put(f, i); });
    source.start();

    cv::namedWindow(kWindow, cv::WINDOW_NORMAL | cv::WINDOW_GUI_NORMAL);
    cv::resizeWindow(kWindow, W, H);
    cv::Mat view(H, W, CV_8UC3);
    cv::Mat camera_frame;
    spir::RobotTime camera_frame_stamp = spir::robotTime(-1.0);  // what camera_frame shows
    RobotState start_state;
    start_state.stamp = spir::robotTime(0.0);
    start_state.world_T_robot = sim.course().poseAt(0.0);
    // The robot follows what reaches it over the uplink (station = robot clock here).
    spir::samples::RobotPlant plant(robot, spir::samples::Disturbance::typical(), start_state,
                                    {spir::ClockOffset{}, engine_settings.uplink_delay});
    double speed = 0.0, steering = 0.0;
    std::map<char, int> keys;
    int frames = 0;
    bool announced = false;

    double next_pose = 0.0, next_image = 0.0;
    constexpr int kSteadyPolls = 10;  // about 150 ms of the window at one size
    int steady_polls = 0;
    cv::Size last_shown(W, H);
    for (bool running = true; running;) {
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (max_seconds > 0.0 && t >= max_seconds) break;
      // The robot side: integrate at 50 Hz, send poses, and images at 10 Hz.
      while (next_pose <= t) {
        // The station sends the operator's command every other tick (25 Hz).
        if (std::lround(next_pose / 0.02) % 2 == 0) {
          spir::DriveInputs wanted{speed, steering};
          if (autopilot) wanted = driver.command(plant.state());
          const spir::OperatorCommand command{spir::stationTime(next_pose), wanted.speed,
                                              wanted.steering};
          engine.pushCommand(command);
          plant.send(command);
        }
        const RobotState& state = plant.step();
        next_pose += 0.02;
        spir_link.offerPose(state);
        front_link.offerPose(state);
        // A camera frame is due; when this machine renders the world slower
        // than real time, the camera drops frames: at most one a display frame.
        if (next_pose > next_image && next_image + 0.1 > t) {
          // Rendered and encoded only for a link that will send it (the paper's
          // links send one camera frame in 7 or 14).
          const bool sized = spir_link.needsSize() || front_link.needsSize();
          if (sized) sim.renderOnboard(state, camera_frame);
          for (Link* link : {&spir_link, &front_link}) {
            std::vector<std::uint8_t> jpeg;
            if (sized) jpeg = link->model.encodeImage(camera_frame);
            const std::vector<spir::Delivery> deliveries = link->offer(state.stamp, jpeg.size());
            if (deliveries.empty()) continue;
            if (!sized) {
              if (camera_frame_stamp != state.stamp) sim.renderOnboard(state, camera_frame);
              camera_frame_stamp = state.stamp;
              jpeg = link->model.encodeImage(camera_frame);
            }
            link->send(deliveries, std::move(jpeg), state, sim.camera(), robot.robot_T_camera);
          }
        }
        while (next_image < next_pose) next_image += 0.1;
      }
      // The station side: what arrived goes into every engine of its link.
      const StationTime now = spir::stationTime(t);
      spir_link.poses.deliver(now, [&](const RobotState& s) { engine.pushState(s); });
      spir_link.images.deliver(now, [&](const spir::ImageMessage& m) { engine.pushImage(m); });
      front_link.poses.deliver(now, [](const RobotState&) {});
      front_link.images.deliver(now, [&](const spir::ImageMessage& m) {
        const spir::JpegDecodeResult d = spir::decodeJpeg(m.jpeg, spir::JpegLimits{});
        if (d.ok() && (front_image.empty() || m.stamp > front_stamp)) {
          front_image = d.image;
          front_stamp = m.stamp;
        }
      });

      // The window's size is the frames' size, once it has held for a few
      // polls (a window being laid out or dragged passes through others).
      const cv::Rect shown = cv::getWindowImageRect(kWindow);
      const bool other = shown.width >= spir::Engine::kMinOutputSize &&
                         shown.height >= spir::Engine::kMinOutputSize &&
                         shown.size() != cv::Size(W, H);
      steady_polls = other && shown.size() == last_shown ? steady_polls + 1 : 0;
      last_shown = shown.size();
      if (other && steady_polls >= kSteadyPolls) {
        W = shown.width;
        H = shown.height;
        source.resize(W, H);
        view.create(H, W, CV_8UC3);
        std::printf("resized: %dx%d\n", W, H);
        std::fflush(stdout);
      }
      if (!source.running()) source.stop();  // a source that died: rethrow why
      if (condition == 'A') {
        if (front_image.empty()) {
          spir::samples::drawFrontWaiting(view);
        } else {
          spir::HudInfo hud;
          hud.background_age = toSeconds(spir::robotTime(t)) - toSeconds(front_stamp);
          hud.newest_image_age = hud.background_age;
          hud.link = "A front camera | link paper-front";
          spir::samples::drawFrontView(front_compositor, front_image, hud, view);
        }
      } else {
        spir::FrameInfo info;
        if (mailbox.take(view, info) && info.has_background &&
            !announced) {
          // Said once, for whoever drives this from a script: the view is live.
          std::printf("ready: first SPIR frame with a background at %.2f s\n", t);
          std::fflush(stdout);
          announced = true;
        }
      }
      ++frames;
      cv::imshow(kWindow, view);
      // The source paces the SPIR frames; the window polls at about 60 Hz.
      const int key = cv::waitKey(15);
      if (key < 0) continue;
      const char c = static_cast<char>(key & 0xff);
      ++keys[c];
      switch (c) {
        case 'w': speed = std::min(1.0, speed + 0.25); break;
        case 's': speed = std::max(-0.5, speed - 0.25); break;
        case 'a': steering = std::min(robot.kinematics.max_steering, steering + 0.1); break;
        case 'd': steering = std::max(-robot.kinematics.max_steering, steering - 0.1); break;
        case ' ': speed = 0.0; steering = 0.0; break;
        case 'c': condition = condition == 'C' ? 'A' : condition == 'A' ? 'B' : 'C'; break;
        case 'z': zoom = !zoom; break;
        case 'l': lines = !lines; break;
        case 'g': ghost = !ghost; break;
        case 'p':
          prediction = static_cast<spir::PredictionMode>((static_cast<int>(prediction) + 1) % 3);
          break;
        case 'q': case 27: running = false; break;
        default: break;
      }
      engine.setView(viewFor());  // takes effect at the next frame
      mailbox.discard();          // a frame of the old view is not shown
      std::printf("key '%c': condition %c, zoom %s, lines %s, prediction %s, ghost %s, "
                  "speed %.2f m/s, steering %.2f rad\n",
                  c == 27 ? 'E' : c, condition, zoom ? "on" : "off", lines ? "on" : "off",
                  spir::toString(prediction), ghost ? "on" : "off", speed, steering);
      std::fflush(stdout);
    }
    source.stop();
    const spir::FrameSourceStats stats = source.stats();
    const spir::PlanarPose end = spir::toPlanar(plant.state().world_T_robot);
    std::printf("spir_view: %d window frames, %llu SPIR frames rendered (%.2f ms each), "
                "the source dropped %llu; the robot at (%.2f, %.2f), records: %zu\n",
                frames, static_cast<unsigned long long>(mailbox.frames),
                mailbox.frames ? mailbox.render_ms / static_cast<double>(mailbox.frames) : 0.0,
                static_cast<unsigned long long>(stats.dropped), end.x, end.y,
                engine.records().size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_view: %s\n", e.what());
    return 1;
  }
  return 0;
}
