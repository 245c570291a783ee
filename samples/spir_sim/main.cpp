// spir_sim: drives the simulated robot around the driving-school course and
// writes a log (docs/log-format.md) that spir_replay plays back: onboard
// camera images at 10 Hz, poses at 50 Hz and the course's centre line.
//
//   spir_sim --out DIR [--duration S] [--seed N] [--size WxH] [--fov DEG] [--lens fisheye]
//            [--speed M/S] [--quality Q]
//   spir_sim --third-person FILE.png --camera x,y,z,roll,pitch,yaw --at T
//
// The second form writes the true third-person view: the world and the real
// robot at time T, seen by a camera of the onboard intrinsics whose *body*
// frame (x forward, z up, as in URDF) is at the given world pose.

#include "front_view.h"
#include "simulator.h"

#include <spir/engine/pose.h>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"spir_sim: a synthetic drive around the driving-school course, written as a log"};
  spir::samples::SimSettings settings;
  std::string out;
  std::string size = "640x480";
  double fov_deg = 60.0;
  std::string third_person;
  std::vector<double> camera_pose;
  double at = 0.0;
  app.add_option("--out", out, "log directory to write");
  app.add_option("--duration", settings.duration,
                 "seconds of driving (one lap: 253 s at 1 m/s, 267 s with the typical 5 % slip)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 1e6));
  app.add_option("--seed", settings.seed, "the driver's seed (0: exactly on the centre line)")
      ->capture_default_str();
  app.add_option("--size", size, "onboard camera size WxH")->capture_default_str();
  app.add_option("--fov", fov_deg, "horizontal field of view, degrees")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 170.0));
  std::string lens = "pinhole";
  app.add_option("--lens", lens,
                 "pinhole, or fisheye: an equidistant wide-angle lens (camera_info 'equidistant')")
      ->capture_default_str()
      ->check(CLI::IsMember({"pinhole", "fisheye"}));
  app.add_option("--speed", settings.speed, "top speed, m/s (0, 100]")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 100.0));
  app.add_option("--quality", settings.jpeg_quality, "JPEG quality of the logged images")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  std::string disturbance = "typical";
  double command_delay = settings.command_delay.count();
  app.add_option("--disturbance", disturbance,
                 "what the ground adds to the robot's response: typical (5 % slip, 0.02 rad "
                 "steering bias, noise) or none")
      ->capture_default_str()
      ->check(CLI::IsMember({"typical", "none"}));
  app.add_option("--command-delay", command_delay,
                 "s a command takes to reach the robot (the paper links' preset: 0.5)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 60.0));
  app.add_option("--third-person", third_person, "write the true third-person view to this PNG");
  app.add_option("--camera", camera_pose, "camera body pose in W: x,y,z,roll,pitch,yaw")
      ->delimiter(',')
      ->expected(6);
  app.add_option("--at", at, "robot time of the third-person view, s")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  if (!spir::samples::parseSize(size, settings.width, settings.height)) {
    std::fprintf(stderr, "spir_sim: --size must look like 640x480, got '%s'\n", size.c_str());
    return 2;
  }
  if (out.empty() == third_person.empty()) {
    std::fprintf(stderr, "spir_sim: give either --out DIR or --third-person FILE.png\n");
    return 2;
  }
  settings.horizontal_fov = fov_deg * M_PI / 180.0;
  settings.lens = lens == "fisheye" ? spir::samples::SimSettings::Lens::kFisheye
                                    : spir::samples::SimSettings::Lens::kPinhole;
  settings.command_delay = spir::Seconds(command_delay);
  settings.disturbance =
      disturbance == "none" ? spir::samples::Disturbance{} : spir::samples::Disturbance::typical();
  settings.disturbance.seed = settings.seed + 1000;
  try {
    spir::samples::Simulator sim(settings);
    if (!third_person.empty()) {
      if (camera_pose.size() != 6) {
        std::fprintf(stderr, "spir_sim: --third-person needs --camera x,y,z,roll,pitch,yaw\n");
        return 2;
      }
      const spir::Pose3 world_T_camera =
          spir::poseFromXyzRpy({camera_pose[0], camera_pose[1], camera_pose[2]},
                               {camera_pose[3], camera_pose[4], camera_pose[5]}) *
          spir::bodyToOptical();
      cv::Mat image;
      sim.renderThirdPerson(sim.camera(), world_T_camera, sim.truthAt(spir::robotTime(at)), image);
      if (!cv::imwrite(third_person, image)) {
        std::fprintf(stderr, "spir_sim: cannot write %s\n", third_person.c_str());
        return 1;
      }
      std::printf("third-person view at t = %.2f s: %s\n", at, third_person.c_str());
      return 0;
    }
    int last = -1;
    const std::size_t images = sim.writeLog(out, [&last](double done) {
      const int percent = static_cast<int>(done * 100);
      if (percent / 10 != last / 10) std::fprintf(stderr, "spir_sim: %3d %%\r", percent);
      last = percent;
    });
    std::fprintf(stderr, "\n");
    const spir::RobotState& end = sim.truth().back();
    std::printf("log: %s (%.1f s, %zu poses, %zu images, %dx%d); the robot ended at (%.2f, %.2f)\n",
                out.c_str(), settings.duration, sim.truth().size(), images, settings.width,
                settings.height, end.world_T_robot.translation().x(),
                end.world_T_robot.translation().y());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
