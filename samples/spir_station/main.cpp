// spir_station: the operator's side of the live link. Subscribes to a robot's
// images and odometry over DDS (ROS 2 messages; spir_robot or a ROS 2 robot),
// shows the SPIR view in a window (or offscreen), and publishes the
// operator's commands (docs/live-link.md).
//
//   spir_station [--condition C] [--driver keyboard] [--out DIR]
//
// Keys in the window: w/s faster/slower, a/d steer, space stops, q quits.
#include "live/station_node.h"
#include "live/wire.h"
#include "replay/display.h"

#include "replay/signals.h"

#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <iostream>

namespace {

// What the robot is and how it talks: files that override its topics, topic
// names, the command type and the clock policy.
void addRobotOptions(CLI::App& app, spir::live::StationOptions& o, std::vector<std::string>& remaps,
                     std::string& clock) {
  app.add_option("--robot", o.robot,
                 "robot description (YAML, URDF or mesh); default: the robot's /robot_description");
  app.add_option("--camera-info", o.camera_info,
                 "camera_info YAML; default: the camera's camera_info topic");
  app.add_option("--package-path", o.package_path,
                 "folders holding the ROS packages a /robot_description's package:// names");
  app.add_option("--topic", remaps,
                 "KEY:=NAME, a stream's ROS topic (odom, image, camera_info, cmd_vel, tf_static, "
                 "robot_description), e.g. odom:=/wheel/odom");
  app.add_option("--command-type", o.command_type, "twist or twist-stamped (diff_drive_controller)")
      ->check(CLI::IsMember({"twist", "twist-stamped"}))
      ->capture_default_str();
  app.add_option("--clock", clock,
                 "synced (NTP/chrony/PTP clocks: stamps as they are, checked), probe (spir's "
                 "exchange with spir_robot) or auto (probe when the robot answers)")
      ->check(CLI::IsMember({"auto", "synced", "probe"}))
      ->capture_default_str();
  app.add_option("--clock-max-delay", o.clock_max_delay,
                 "s; states that are never fresher than this are flagged on the HUD")
      ->check(CLI::Range(0.01, 3600.0))
      ->capture_default_str();
}

// What the station writes, and what it keeps.
void addOutputOptions(CLI::App& app, spir::live::StationOptions& o) {
  app.add_option("--out", o.out, "folder for frames.csv, summary.json and stills/");
  app.add_option("--record", o.record,
                 "FILE.mcap: record what arrives, byte for byte, and the frames drawn "
                 "(opens in Foxglove and Lichtblick; replays in spir_replay)");
  app.add_option("--store-mb", o.store_mb,
                 "MiB of images the station keeps, and as much decoded (0: 256 and 96)")
      ->check(CLI::Range(0, 65536));
  app.add_option("--stills-every", o.stills_every, "a PNG every N frames")
      ->check(CLI::Range(0, 1000000));
  app.add_option("--video", o.video, "video file to write (mp4v)");
}

// --serve: the view and the controls in a browser or in Foxglove/Lichtblick.
void addServeOptions(CLI::App& app, spir::live::StationOptions& o) {
  app.add_option("--serve", o.serve_port,
                 "PORT: serve the view and the controls (Foxglove WebSocket protocol and a page at "
                 "http://BIND:PORT/); 0: a free port")
      ->check(CLI::Range(0, 65535));
  app.add_option("--serve-bind", o.serve_bind,
                 "address to serve on; off loopback a token is needed (one is made and printed "
                 "unless SPIR_SERVE_TOKEN gives it)")
      ->capture_default_str();
  app.add_option("--serve-cert", o.serve_certificate, "PEM certificate: serve https and wss")
      ->check(CLI::ExistingFile);
  app.add_option("--serve-key", o.serve_key, "PEM private key of --serve-cert")
      ->check(CLI::ExistingFile);
  app.add_option("--serve-quality", o.serve_quality, "JPEG quality of the view sent")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--serve-width", o.serve_width, "px of the view sent (0: the view's own)")
      ->check(CLI::Range(0, 7680));
}

// Runs the station to its end and writes its summary; 1 on any error.
int runStation(spir::live::StationOptions o, const std::vector<std::string>& remaps) {
  const std::function<bool()> stop = spir::samples::stopOnSignals();
  try {
    for (const std::string& r : remaps) spir::live::addTopicRemap(r, o.topics);
    spir::live::StationNode station(o);
    std::fprintf(stderr, "spir_station: condition %s, driver %s, clock %s, listening on %s, %s\n",
                 spir::samples::conditionName(o.condition), o.driver.c_str(),
                 spir::live::toString(o.clock), station.topics().states.c_str(),
                 station.topics().images.c_str());
    station.run(stop);
    const nlohmann::json summary = station.summary();
    if (!o.out.empty()) spir::samples::writeSummaryJson(o.out / "summary.json", summary);
    std::fprintf(stderr, "spir_station: %d frames (%d with a background, %d stale)\n",
                 summary["frames"].get<int>(), summary["frames_with_background"].get<int>(),
                 summary["stale_frames"].get<int>());
  } catch (const std::exception& e) {
    std::cerr << "spir_station: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  spir::live::StationOptions o;
  bool offscreen = false;
  CLI::App app{"spir_station: the SPIR view of a robot on DDS (ROS 2 messages)"};
  std::string condition = "C";
  std::string preset;
  app.add_option("--condition", condition, "the view: B, C or D (docs/study.md)")
      ->check(CLI::IsMember({"B", "C", "D"}))
      ->capture_default_str();
  app.add_option("--preset", preset, "before 0.2.0's name for the view (deprecated: --condition)")
      ->check(CLI::IsMember({"existing-spir", "paper-spir", "spir-predict"}));
  app.add_option("--link", o.link, "link preset or scenario file: its command delay")
      ->capture_default_str();
  CLI::Option* driver =
      app.add_option("--driver", o.driver,
                     "keyboard, joystick (SDL2), pursuit (the samples' driver), web (the client "
                     "holding the controls; the default with --serve) or none")
          ->check(CLI::IsMember({"keyboard", "joystick", "pursuit", "web", "none"}))
          ->capture_default_str();
  app.add_option("--speed", o.speed, "m/s, the pursuit driver")->check(CLI::Range(0.1, 5.0));
  app.add_option("--size", o.size, "view WIDTHxHEIGHT")->capture_default_str();
  app.add_option("--fps", o.fps, "display frames per second")->check(CLI::Range(1.0, 240.0));
  app.add_option("--duration", o.duration, "s to run; 0: until q, SIGINT or SIGTERM")
      ->check(CLI::Range(0.0, 86400.0));
  app.add_flag("--offscreen", offscreen, "no window (use --out, --stills-every, --video)");
  addOutputOptions(app, o);
  std::vector<std::string> remaps;
  std::string clock = "auto";
  addRobotOptions(app, o, remaps, clock);
  app.add_option("--domain", o.domain, "DDS domain id (default: $ROS_DOMAIN_ID or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--namespace", o.ros_namespace, "ROS namespace of the topics");
  app.add_option("--security", o.security,
                 "DDS Security: this participant's identity folder (scripts/live-keys)");
  addServeOptions(app, o);
  CLI11_PARSE(app, argc, argv);
  if (const char* token = std::getenv("SPIR_SERVE_TOKEN"); token != nullptr) o.serve_token = token;
  if (o.serve_port && driver->count() == 0) o.driver = "web";
  o.condition = spir::samples::conditionFromName(condition, "--condition");
  o.clock = spir::live::clockPolicyNamed(clock);
  if (!preset.empty()) {
    o.condition = spir::samples::legacyPreset(preset)->condition;
    std::fprintf(stderr,
                 "spir_station: --preset %s is deprecated and goes in 0.3.0: use --condition %s\n",
                 preset.c_str(), spir::samples::conditionName(o.condition));
  }
  o.window = !offscreen;
  if (!o.window && o.driver == "keyboard") o.driver = "none";  // no window, no keys
  if (const std::string why = spir::samples::displayRefusal("--offscreen runs without one");
      o.window && !why.empty()) {
    std::fprintf(stderr, "spir_station: %s\n", why.c_str());
    return 2;
  }
  if (o.driver == "web" && !o.serve_port) {
    std::fprintf(stderr, "spir_station: --driver web needs --serve PORT\n");
    return 1;
  }

  return runStation(o, remaps);
}
