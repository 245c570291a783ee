#pragma once
// The replay behind spir_replay: a log through the link model into a
// spir::Engine (or, for the front-camera condition, straight to the screen),
// display frames at a fixed rate of log time, and what each frame showed.
//
// Conditions (replay/conditions.h; the paper's A, B, C, prediction as D),
// each over its paper link unless ReplayOptions::link names another:
//   A  the delayed live front-camera image (link paper-front)
//   B  SPIR, distance-threshold backgrounds, no zoom, no lines (paper-spir)
//   C  SPIR with zoom and guide lines (paper-spir)
//   D  C with the pose predicted from the operator's commands, the lines from
//      the newest command, the received pose as a ghost (paper-spir)
// The log's commands (version 2) are pushed into the engine at their send
// times; the link preset's command delay is the engine's uplink delay. The
// log's poses are the truth each frame's drawn pose is measured against.
// C selects in-view backgrounds with robot-centred zoom unless told
// otherwise (the paper's literal rule: selection distance, zoom paper).
//
// A link preset or scenario file (ReplayOptions::link, docs/link-faults.md)
// replaces the conditions' links, faults and all; summary.json then counts what the link
// did (link_stats) and every rejection by reason, for images and poses.
//
// Outputs in ReplayOptions::out: frames.csv, summary.json, stills/ and the
// video; with side_by_side one folder per condition for the CSV and summary,
// and A | B | C | D in one video and in the stills.

#include <spir/log/frames_csv.h>
#include <spir/log/log.h>
#include <spir/log/mcap_log.h>

#include <spir/engine/config.h>
#include <spir/engine/engine.h>
#include <spir/log/link_model.h>

#include "replay/conditions.h"

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace spir::samples {

/// The ranges runReplay() accepts, checked before any work starts.
inline constexpr int kMinReplaySize = 16;    ///< px, each side
inline constexpr int kMaxReplaySize = 8192;  ///< px, each side
inline constexpr double kMinReplayFps = 0.01;
inline constexpr double kMaxReplayFps = 1000.0;
inline constexpr double kMinReplayZoom = 0.01;       ///< the smallest --zoom-min
inline constexpr int kMaxReplayFrames = 10'000'000;  ///< frames of one replay (span x fps)

struct ReplayOptions {
  std::filesystem::path log;
  std::filesystem::path out;
  Condition condition = Condition::kSpir;  ///< over its paper link unless `link` says
  bool side_by_side = false;               ///< A | B | C | D, each in out/<letter>/
  std::filesystem::path video;             ///< MP4 to write; empty: none
  int stills_every = 0;                    ///< a PNG every N frames; 0: none
  int width = 1280;
  int height = 720;
  double fps = 30.0;  ///< display frames per second of log time
  /// A robot description to draw instead of the log's (model, body box,
  /// kinematics); the camera mount stays the log's, where the images were taken.
  std::filesystem::path robot;
  std::optional<SelectionRule> selection;  ///< overrides C's and D's rule (not B's)
  std::optional<ZoomMode> zoom;            ///< overrides C's and D's zoom (not B's)
  std::optional<double>
      zoom_min;  ///< overrides C's and D's ZoomSettings::s_min, [kMinReplayZoom, 1]
  Padding padding = Padding::kColour;  ///< what fills a view past the image
  std::optional<float> shadow;         ///< overrides C's and D's ViewSettings::shadow, [0, 1]
  bool inset = false;                  ///< C's and D's picture-in-picture (ViewSettings::inset)
  std::optional<PredictionMode> prediction;  ///< overrides C's and D's prediction
  std::optional<bool> ghost;                 ///< overrides C's and D's ghost
  double distance_threshold = 8.0;           ///< m, the distance rule's D
  std::uint64_t seed = 7;                    ///< of the link model
  /// Replaces every condition's paper link (spir_replay --link PRESET|FILE), and
  /// steps the robot's clock if the scenario says so: the stamps of the
  /// poses and images pushed from then on carry the jump.
  std::optional<LinkScenario> link;
  bool progress = false;  ///< a progress line on stderr
  /// For an MCAP `log` that is a ROS 2 recording: the topics of its roles
  /// (spir_replay --topic ROLE=TOPIC) and where package:// URDF meshes are.
  McapTopics topics;
  std::vector<std::filesystem::path> package_path;
  /// Also write each condition's frames as MCAP (frames.mcap beside
  /// frames.csv: the /spir/frame channel).
  bool frames_mcap = false;
};

/// One display frame as frames.csv has it, for the callback.
struct ReplayFrame {
  std::string condition;
  int frame = 0;
  const FrameInfo* info = nullptr;        ///< B, C, D; null for A
  const Engine* engine = nullptr;         ///< SPIR conditions: robotLayer() is this frame's
  const cv::Mat* image = nullptr;         ///< the rendered frame (BGR, the output size)
  std::optional<std::uint64_t> image_id;  ///< the log id of the shown image
};

/// Throws std::invalid_argument naming the option that lies outside its
/// range (above).
void checkOptions(const ReplayOptions& options);

/// Runs the replay and writes the outputs; returns summary.json's contents.
/// `on_frame` (optional) sees every frame as it is made. Throws LogError for a
/// broken log and std::runtime_error / std::invalid_argument for bad options
/// or an output that cannot be written.
nlohmann::json runReplay(const ReplayOptions& options,
                         const std::function<void(const ReplayFrame&)>& on_frame = {});

/// The shortest distance from p to a closed polyline.
double distanceToPolyline(const std::vector<Eigen::Vector2d>& line, const Eigen::Vector2d& p);

/// The same for many points: the segments bucketed once into a uniform grid,
/// each query searching rings of cells outwards until no nearer segment can
/// lie farther out (exact; a query near the line visits a few cells, not
/// every segment). Immutable after construction; thread-safe to query.
class PolylineDistance {
 public:
  /// `line` closed, >= 2 points; `cell` the grid's cell size (m, > 0).
  explicit PolylineDistance(std::vector<Eigen::Vector2d> line, double cell = 2.0);
  double operator()(const Eigen::Vector2d& p) const;

 private:
  double segment(std::size_t i, const Eigen::Vector2d& p) const;  // squared distance
  std::vector<Eigen::Vector2d> line_;
  double cell_;
  Eigen::Vector2d origin_;
  long columns_ = 0;
  long rows_ = 0;
  std::vector<std::vector<std::uint32_t>> cells_;  // segment indices per cell
};

}  // namespace spir::samples
