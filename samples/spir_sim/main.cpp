// spir_sim: drives the simulated robot around the driving-school course and
// writes a log (docs/log-format.md) that spir_replay plays back: onboard
// camera images at 10 Hz, poses at 50 Hz and the course's centre line.
//
//   spir_sim --out DIR [--duration S] [--seed N] [--size WxH] [--fov DEG] [--lens fisheye]
//            [--speed M/S] [--quality Q] [--force]
//   spir_sim --third-person FILE.png --camera x,y,z,roll,pitch,yaw --at T
//
// The second form writes the true third-person view: the world and the real
// robot at time T, seen by a camera of the onboard intrinsics whose *body*
// frame (x forward, z up, as in URDF) is at the given world pose.

#include "replay/front_view.h"
#include "replay/signals.h"
#include "sim/simulator.h"

#include <spir/engine/pose.h>
#include <spir/log/mcap_log.h>
#include <spir/util/file.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <exception>
#include <filesystem>
#include <functional>
#include <stdexcept>

namespace {

// The drive is simulated whole before it is written, so its length has a
// budget: two hours (360 000 poses at 50 Hz, about 60 MB held).
constexpr double kMaxDuration = 7200.0;

// The command line's values; resolve() turns the text ones into settings.
struct CommandLine {
  spir::samples::SimSettings settings;
  std::string out, size = "640x480", third_person, lens = "pinhole", disturbance = "typical";
  double fov_deg = 60.0;
  double command_delay = spir::samples::SimSettings{}.command_delay.count();
  std::vector<double> camera_pose;
  double at = 0.0;
  bool force = false;
};

void addOptions(CLI::App& app, CommandLine& c) {
  spir::samples::SimSettings& s = c.settings;
  app.add_option("--out", c.out, "the log to write: a directory, or FILE.mcap for an MCAP session");
  app.add_flag("--force", c.force, "replace an earlier spir log at --out (never other files)");
  app.add_option("--duration", s.duration,
                 "seconds of driving (one lap: 253 s at 1 m/s, 267 s with the typical 5 % slip)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, kMaxDuration));
  app.add_option("--seed", s.seed, "the driver's seed (0: exactly on the centre line)")
      ->capture_default_str();
  app.add_option("--size", c.size, "onboard camera size WxH")->capture_default_str();
  app.add_option("--fov", c.fov_deg, "horizontal field of view, degrees")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 170.0));
  app.add_option("--lens", c.lens,
                 "pinhole, or fisheye: an equidistant wide-angle lens (camera_info 'equidistant')")
      ->capture_default_str()
      ->check(CLI::IsMember({"pinhole", "fisheye"}));
  app.add_option("--speed", s.speed, "top speed, m/s (0, 100]")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 100.0));
  app.add_option("--quality", s.jpeg_quality, "JPEG quality of the logged images")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  app.add_option("--disturbance", c.disturbance,
                 "what the ground adds to the robot's response: typical (5 % slip, 0.02 rad "
                 "steering bias, noise) or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"typical", "none"}));
  app.add_option("--command-delay", c.command_delay,
                 "s a command takes to reach the robot (the paper links' preset: 0.5)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--third-person", c.third_person, "write the true third-person view to this PNG");
  app.add_option("--camera", c.camera_pose, "camera body pose in W: x,y,z,roll,pitch,yaw")
      ->delimiter(',')
      ->expected(6);
  app.add_option("--at", c.at, "robot time of the third-person view, s")->capture_default_str();
}

// The text options into c.settings; false (after saying why) for bad ones.
bool resolve(CommandLine& c) {
  spir::samples::SimSettings& s = c.settings;
  if (const std::string why = spir::samples::sizeRefusal(c.size, s.width, s.height); !why.empty()) {
    std::fprintf(stderr, "spir_sim: --size '%s': %s\n", c.size.c_str(), why.c_str());
    return false;
  }
  if (c.out.empty() == c.third_person.empty()) {
    std::fprintf(stderr, "spir_sim: give either --out DIR or --third-person FILE.png\n");
    return false;
  }
  if (!c.third_person.empty() && c.camera_pose.size() != 6) {
    std::fprintf(stderr, "spir_sim: --third-person needs --camera x,y,z,roll,pitch,yaw\n");
    return false;
  }
  s.horizontal_fov = c.fov_deg * M_PI / 180.0;
  s.lens = c.lens == "fisheye" ? spir::samples::SimSettings::Lens::kFisheye
                               : spir::samples::SimSettings::Lens::kPinhole;
  s.command_delay = spir::Seconds(c.command_delay);
  s.disturbance = c.disturbance == "none" ? spir::samples::Disturbance{}
                                          : spir::samples::Disturbance::typical();
  s.disturbance.seed = s.seed + 1000;
  return true;
}

// The true third-person view from --camera at --at into --third-person.
int writeThirdPerson(spir::samples::Simulator& sim, const CommandLine& c) {
  const std::vector<double>& p = c.camera_pose;
  const spir::Pose3 world_T_camera =
      spir::poseFromXyzRpy({p[0], p[1], p[2]}, {p[3], p[4], p[5]}) * spir::bodyToOptical();
  cv::Mat image;
  sim.renderThirdPerson(sim.camera(), world_T_camera, sim.truthAt(spir::robotTime(c.at)), image);
  if (!cv::imwrite(c.third_person, image)) {
    std::fprintf(stderr, "spir_sim: cannot write %s\n", c.third_person.c_str());
    return 1;
  }
  std::printf("third-person view at t = %.2f s: %s\n", c.at, c.third_person.c_str());
  return 0;
}

// The drive as a log in --out, with a progress line: written under a
// temporary name beside it and renamed when whole, over an earlier log only
// with --force (checked before the drive is simulated). SIGINT or SIGTERM
// stops it at the next image and removes the temporary: no half log stays.
int writeLog(spir::samples::Simulator& sim, const CommandLine& c) {
  int last = -1;
  const std::function<bool()> stopped = spir::samples::stopOnSignals();
  // The temporary keeps the .mcap ending, which says which form to write.
  std::filesystem::path temporary = spir::temporaryBeside(c.out);
  if (spir::isMcapPath(c.out)) temporary += ".mcap";
  std::size_t images = 0;
  try {
    images = sim.writeLog(temporary, [&last, &stopped](double done) {
      if (stopped()) throw std::runtime_error("stopped by a signal; no log written");
      const int percent = static_cast<int>(done * 100);
      if (percent / 10 != last / 10) std::fprintf(stderr, "spir_sim: %3d %%\r", percent);
      last = percent;
    });
    spir::replaceOutput(temporary, c.out);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove_all(temporary, ignored);
    throw;
  }
  std::fprintf(stderr, "\n");
  const spir::RobotState& end = sim.truth().back();
  const spir::samples::SimSettings& s = c.settings;
  std::printf("log: %s (%.1f s, %zu poses, %zu images, %dx%d); the robot ended at (%.2f, %.2f)\n",
              c.out.c_str(), s.duration, sim.truth().size(), images, s.width, s.height,
              end.world_T_robot.translation().x(), end.world_T_robot.translation().y());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_sim: a synthetic drive around the driving-school course, written as a log"};
  CommandLine c;
  addOptions(app, c);
  CLI11_PARSE(app, argc, argv);
  if (!resolve(c)) return 2;
  try {
    if (!c.out.empty()) spir::claimOutput(c.out, c.force, "--out", "a spir log", spir::isSpirLog);
    spir::samples::Simulator sim(c.settings);
    return c.third_person.empty() ? writeLog(sim, c) : writeThirdPerson(sim, c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_sim: %s\n", e.what());
    return 1;
  }
}
