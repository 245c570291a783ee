// spir_replay: the main job. Plays a log (docs/log-format.md) through the
// link model and the SPIR engine and records what the operator would see.
//
//   spir_replay --log DIR --out DIR [--condition A|B|C|D] [--link PRESET|FILE.yaml]
//               [--side-by-side] [--video FILE.mp4] [--stills N] [--size WxH] [--fps N]
//               [--robot FILE] [--selection in-view|distance] [--zoom robot-centred|paper|off]
//               [--zoom-min S] [--padding colour|edge] [--shadow S] [--inset] [--threshold D]
//               [--seed N]
//
// Without --log it replays the embedded default scenario: it simulates one
// lap of the driving-school course into DIR/log first.
//
// Writes frames.csv (one row per display frame), summary.json (frame times,
// records received and rejected, the robot's on-screen height CV, average
// speed, position error), PNG stills every N frames and the video.

#include "replay/front_view.h"
#include "replay/replay.h"
#include "sim/simulator.h"

#include <spir/log/link_scenario.h>

#include <spir/util/format.h>

#include <tbb/global_control.h>
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <optional>

namespace {

void printSummary(const std::string& name, const nlohmann::json& s) {
  const auto& ms = s["frame_ms"];
  std::printf(
      "%-14s frames %6d  frame ms p50 %6.2f p95 %6.2f p99 %6.2f max %6.2f  "
      "height CV %.3f (%d frames)  records %d received, %d rejected (%d of them in the log)\n",
      name.c_str(), s["frames"].get<int>(), ms["p50"].get<double>(), ms["p95"].get<double>(),
      ms["p99"].get<double>(), ms["max"].get<double>(), s["robot_height"]["cv"].get<double>(),
      s["robot_height"]["frames"].get<int>(), s["records"]["received"].get<int>(),
      s["records"]["rejected"].get<int>(), s["records"]["rejected_in_log"].get<int>());
  for (const auto& [reason, count] : s["records"]["rejected_by_reason"].items()) {
    std::printf("%-14s   image rejected: %s x%d\n", "", reason.c_str(), count.get<int>());
  }
  for (const auto& [reason, count] : s["poses"]["rejected_by_reason"].items()) {
    std::printf("%-14s   pose rejected: %s x%d\n", "", reason.c_str(), count.get<int>());
  }
  if (s["stale_frames"].get<int>() > 0) {
    std::printf("%-14s   STALE shown in %d frames\n", "", s["stale_frames"].get<int>());
  }
  if (s["truth_error"].is_null()) return;
  const auto& e = s["truth_error"];
  if (!e["position_m"].contains("p95")) return;  // no frame had a background
  // The on-screen error needs the robot on screen in some frame.
  const auto& px = e["screen_px"];
  const std::string on_screen =
      px.contains("p95") ? spir::formatFixed(px["p95"].get<double>(), 1) + " px" : "n/a";
  std::printf(
      "%-14s drawn-minus-true pose (prediction %s): position mean %.3f p95 %.3f max %.3f m"
      "  heading p95 %.4f rad  on screen p95 %s\n",
      "", s["prediction"].get<std::string>().c_str(), e["position_m"]["mean"].get<double>(),
      e["position_m"]["p95"].get<double>(), e["position_m"]["max"].get<double>(),
      e["heading_rad"]["p95"].get<double>(), on_screen.c_str());
}

// The command line's text values, turned into ReplayOptions after parsing.
struct CommandLine {
  spir::samples::ReplayOptions o;
  std::string log, out, size = "1280x720", selection, zoom, video, robot, prediction, ghost, link;
  std::string padding;
  std::string condition = "C", preset;
  std::vector<std::string> topics;
  int threads = 0;
};

// What C and D show: the background rule, the zoom and what it pads with,
// the shadow, the inset.
void addViewOptions(CLI::App& app, CommandLine& c) {
  spir::samples::ReplayOptions& o = c.o;
  app.add_option("--selection", c.selection, "SPIR's background rule: in-view or distance")
      ->check(CLI::IsMember({"in-view", "distance"}));
  app.add_option("--zoom", c.zoom, "SPIR's zoom: robot-centred, paper or off")
      ->check(CLI::IsMember({"robot-centred", "paper", "off"}));
  app.add_option("--zoom-min", o.zoom_min,
                 "SPIR's smallest zoom factor, [0.01, 1]: below 1 the view widens past the image "
                 "to keep the robot's size (default 0.02; 1: never, the paper's rule)")
      ->check(CLI::Range(spir::samples::kMinReplayZoom, 1.0));
  app.add_option("--padding", c.padding,
                 "what fills the view past the image: colour (grey, default) or edge (the "
                 "image's outermost pixels stretched)")
      ->check(CLI::IsMember({"colour", "edge"}));
  app.add_option("--shadow", o.shadow,
                 "SPIR's contact shadow: how much the ground under the robot darkens, [0, 1] "
                 "(default 0.8; 0: none)")
      ->check(CLI::Range(0.0, 1.0));
  app.add_flag("--inset", o.inset,
               "SPIR with picture-in-picture: the newest image (what A shows) in a corner");
  app.add_option("--threshold", o.distance_threshold, "the distance rule's D, m, [0.01, 10000]")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 1e4));
}

void addOptions(CLI::App& app, CommandLine& c) {
  spir::samples::ReplayOptions& o = c.o;
  app.add_option("--log", c.log,
                 "log: a directory, a spir session .mcap or a ROS 2 recording .mcap (rosbag2) "
                 "(default: simulate one lap into OUT/log)");
  app.add_option("--out", c.out, "output directory")->required();
  app.add_option("--condition", c.condition,
                 "A (front camera), B (existing SPIR), C (SPIR, zoom and lines) or D (C with "
                 "prediction), each over its paper link unless --link says")
      ->capture_default_str()
      ->check(CLI::IsMember({"A", "B", "C", "D"}));
  app.add_option("--preset", c.preset,
                 "before 0.2.0's names (deprecated: --condition and --link): paper-front, "
                 "existing-spir, paper-spir, spir-predict, ideal")
      ->check(
          CLI::IsMember({"paper-front", "existing-spir", "paper-spir", "spir-predict", "ideal"}));
  app.add_flag("--side-by-side", o.side_by_side, "A | B | C | D in one video");
  app.add_option("--prediction", c.prediction,
                 "C's and D's prediction: off, dead-reckoning or commands")
      ->check(CLI::IsMember({"off", "dead-reckoning", "commands"}));
  app.add_option("--ghost", c.ghost, "C's and D's ghost of the received pose: on or off")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_option("--video", c.video, "MP4 file to write");
  app.add_option("--stills", o.stills_every, "a PNG still every N frames (0: none)")
      ->capture_default_str()
      ->check(CLI::Range(0, 10'000'000));
  app.add_option("--size", c.size, "output size WxH")->capture_default_str();
  app.add_option("--fps", o.fps, "display frames per second of log time, [0.01, 1000]")
      ->capture_default_str()
      ->check(CLI::Range(spir::samples::kMinReplayFps, spir::samples::kMaxReplayFps));
  app.add_option(
      "--robot", c.robot,
      "the robot to draw instead of the log's: a description YAML, a URDF or a mesh file");
  addViewOptions(app, c);
  app.add_option("--seed", o.seed, "the link model's seed")->capture_default_str();
  app.add_option("--link", c.link,
                 "a link preset (paper-spir, paper-front, ideal) or a link scenario YAML "
                 "(docs/link-faults.md) replacing every condition's paper link");
  app.add_option("--threads", c.threads, "threads the engine may use, [0, 256] (0: one per core)")
      ->capture_default_str()
      ->check(CLI::Range(0, 256));
  app.add_option("--topic", c.topics,
                 "for an MCAP ROS 2 recording: ROLE=TOPIC, ROLE one of odom, image, camera_info, "
                 "tf_static, robot_description, cmd_vel (default: each chosen by its type)");
  app.add_flag(
      "--frames-mcap", o.frames_mcap,
      "also write OUT/frames.mcap, the frames as MCAP (/spir/frame), to open with the log");
  app.add_option("--package-path", o.package_path,
                 "folders holding the ROS packages a recording's URDF names (package://)");
}

// The parsed text into c.o; false (after saying why) for a bad value.
bool resolveOptions(CommandLine& c) {
  spir::samples::ReplayOptions& o = c.o;
  // Side by side, the four conditions' frames share the one frame budget.
  if (const std::string why =
          spir::samples::sizeRefusal(c.size, o.width, o.height, o.side_by_side ? 4 : 1);
      !why.empty()) {
    std::fprintf(stderr, "spir_replay: --size '%s'%s: %s\n", c.size.c_str(),
                 o.side_by_side ? " --side-by-side" : "", why.c_str());
    return false;
  }
  if (!c.selection.empty()) {
    o.selection = c.selection == "distance" ? spir::SelectionRule::kDistanceThreshold
                                            : spir::SelectionRule::kInView;
  }
  if (!c.zoom.empty()) {
    o.zoom = c.zoom == "paper" ? spir::ZoomMode::kPaper
             : c.zoom == "off" ? spir::ZoomMode::kOff
                               : spir::ZoomMode::kRobotCentred;
  }
  if (c.padding == "edge") o.padding = spir::Padding::kEdge;
  if (!c.prediction.empty()) o.prediction = spir::predictionModeFromString(c.prediction);
  if (!c.ghost.empty()) o.ghost = c.ghost == "on";
  o.out = c.out;
  o.video = c.video;
  o.condition = spir::samples::conditionFromName(c.condition, "--condition");
  if (const auto legacy = spir::samples::legacyPreset(c.preset)) {
    o.condition = legacy->condition;
    const bool own_link = legacy->link != spir::samples::paperLink(o.condition);
    if (c.link.empty() && own_link) c.link = legacy->link;
    std::fprintf(stderr,
                 "spir_replay: --preset %s is deprecated and goes in 0.3.0: use --condition %s%s\n",
                 c.preset.c_str(), spir::samples::conditionName(o.condition),
                 own_link ? (" --link " + legacy->link).c_str() : "");
  }
  if (!c.link.empty()) {
    try {
      o.link = spir::linkNamed(c.link);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "spir_replay: --link: %s\n", e.what());
      return false;
    }
  }
  o.robot = c.robot;
  for (const std::string& topic : c.topics) {
    try {
      spir::addMcapTopic(topic, o.topics);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "spir_replay: %s\n", e.what());
      return false;
    }
  }
  o.progress = true;
  return true;
}

// Simulates the default lap first when no log is given, replays, and prints
// each condition's summary.
void replay(CommandLine& c) {
  spir::samples::ReplayOptions& o = c.o;
  if (c.log.empty()) {
    o.log = o.out / "log";
    std::fprintf(stderr, "spir_replay: no --log; simulating one lap into %s\n",
                 o.log.string().c_str());
    spir::samples::Simulator sim{spir::samples::SimSettings{}};
    sim.writeLog(o.log);
  } else {
    o.log = c.log;
  }
  const nlohmann::json summary = spir::samples::runReplay(o);
  if (o.side_by_side) {
    for (const spir::samples::Condition condition : spir::samples::kConditions) {
      const char* name = spir::samples::conditionName(condition);
      printSummary(name, summary["conditions"][name]);
    }
  } else {
    printSummary(spir::samples::conditionName(o.condition), summary);
  }
  std::printf("outputs in %s: frames.csv and summary.json%s%s%s\n", c.out.c_str(),
              o.side_by_side ? " per condition" : "", o.stills_every > 0 ? ", stills/" : "",
              c.video.empty() ? "" : (", video " + c.video).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"spir_replay: a log through the link model and the SPIR engine"};
  CommandLine c;
  addOptions(app, c);
  CLI11_PARSE(app, argc, argv);
  // The engine's loops (ray casting tiles, resample rows) run on TBB's threads.
  std::optional<tbb::global_control> limit;
  if (c.threads > 0) {
    limit.emplace(tbb::global_control::max_allowed_parallelism,
                  static_cast<std::size_t>(c.threads));
  }
  if (!resolveOptions(c)) return 2;
  try {
    replay(c);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_replay: %s\n", e.what());
    return 1;
  }
  return 0;
}
