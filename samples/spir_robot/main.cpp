// spir_robot: the robot side of the live link. A simulated robot on the
// driving-school course, driven by the operator's commands from DDS (or by
// the samples' scripted driver), publishing its odometry and its camera's
// JPEGs as ROS 2 messages, shaped in this process to a link preset or
// scenario file (docs/live-link.md). A real robot's camera and odometry would
// replace the Simulator and the RobotPlant here; the rest stays.
//
//   spir_robot [--link paper-spir] [--duration 0] [--out DIR]
//
// Runs until --duration s have passed, or SIGINT / SIGTERM; then writes
// DIR/summary.json and DIR/log (the true drive as a session log) when --out
// is given.
#include "live/robot_node.h"
#include "live/simulated_robot.h"
#include "replay/summary.h"

#include "replay/signals.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <functional>
#include <iostream>

int main(int argc, char** argv) {
  spir::live::RobotOptions o;
  std::string driver = "commands";
  double speed = 1.0;
  std::string size = "640x480";
  CLI::App app{"spir_robot: the simulated robot, publishing over DDS (ROS 2 messages)"};
  app.add_option("--link", o.link, "link preset or scenario file the robot shapes its sending to")
      ->capture_default_str();
  app.add_option("--duration", o.duration, "s to run; 0: until SIGINT / SIGTERM")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_option("--driver", driver, "commands (the station's) or script (the samples' driver)")
      ->check(CLI::IsMember({"commands", "script"}))
      ->capture_default_str();
  app.add_option("--speed", speed, "m/s, the scripted driver's speed")->check(CLI::Range(0.1, 5.0));
  app.add_option("--size", size, "camera WIDTHxHEIGHT")->capture_default_str();
  app.add_option("--jpeg-quality", o.jpeg_quality, "JPEG quality (default: the link's)")
      ->check(CLI::Range(1, 100));
  app.add_option("--command-timeout", o.command_timeout,
                 "s without a command after which the robot stops (0: never)")
      ->check(CLI::Range(0.0, 3600.0));
  app.add_option("--max-speed", o.max_speed, "m/s; a command beyond it is clamped and counted")
      ->check(CLI::Range(0.1, 50.0))
      ->capture_default_str();
  app.add_option("--max-yaw-rate", o.max_yaw_rate,
                 "rad/s, a skid-steer robot's; a command beyond it is clamped and counted")
      ->check(CLI::Range(0.1, 20.0))
      ->capture_default_str();
  app.add_option("--clock-offset", o.clock_offset,
                 "s added to the robot's wall clock in its stamps (to test the estimate)")
      ->check(CLI::Range(-1e6, 1e6));
  app.add_option("--domain", o.domain, "DDS domain id (default: $ROS_DOMAIN_ID or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--namespace", o.ros_namespace, "ROS namespace of the topics");
  app.add_option("--security", o.security,
                 "DDS Security: this participant's identity folder (scripts/live-keys)");
  app.add_option("--seed", o.seed, "the link model's seed");
  app.add_option("--out", o.out, "folder for summary.json and the true drive's log");
  CLI11_PARSE(app, argc, argv);

  const std::function<bool()> stop = spir::samples::stopOnSignals();
  try {
    spir::live::RobotNode robot(
        o, std::make_unique<spir::live::SimulatedRobot>(size, driver == "script", speed));
    std::fprintf(stderr, "spir_robot: link %s, session %016llx, publishing on %s\n",
                 robot.linkName().c_str(), static_cast<unsigned long long>(robot.session()),
                 robot.topics().states.c_str());
    robot.run(stop);
    const nlohmann::json summary = robot.summary();
    if (!o.out.empty()) spir::samples::writeSummaryJson(o.out / "summary.json", summary);
    std::fprintf(stderr, "spir_robot: %llu states, %llu images published, %llu commands applied\n",
                 summary["states"]["published"].get<unsigned long long>(),
                 summary["images"]["published"].get<unsigned long long>(),
                 summary["commands"]["applied"].get<unsigned long long>());
  } catch (const std::exception& e) {
    std::cerr << "spir_robot: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
