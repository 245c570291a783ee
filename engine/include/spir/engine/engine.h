#pragma once
// spir::Engine: the SPIR view for a teleop GUI to embed.
//
// Feed it what arrives from the robot (images with their capture stamps,
// state samples), the operator's commands as they are sent, and ask it for
// display frames. Each frame it takes the newest robot state, predicts where
// the robot is at the display time (docs/spec.md §9; off in the paper's view),
// selects a past image record as the background, zooms, places the CG robot
// at that pose as seen from the past camera, draws the guide lines, the last
// received pose as a ghost if asked, and the HUD (docs/spec.md §1-6).
//
// What the engine *holds* (stores, the robot model and its BVHs) is fixed at
// construction; how it *shows* it is a ViewSettings value that may be
// replaced at any time (setView) and takes effect at the next frame that
// starts. The output size is the size of each frame's buffer.
//
// Thread safety: pushImage(), pushState(), pushCommand(), setView(), view(),
// setClockOffset() and clockOffset() may be called from any threads at any time, also while a frame
// renders (the stores are internally synchronised; JPEG validation runs
// outside their locks). renderFrame() must be called from one thread at a
// time, and not while a FrameSource (frame_source.h) runs this engine: both
// drive the same frame stages.
//
// Ownership: the engine owns its stores, the ray caster and its scratch
// buffers; the caller owns the output image it passes to renderFrame().

#include "spir/engine/command.h"
#include "spir/engine/guide_lines.h"
#include "spir/engine/hud.h"
#include "spir/engine/pose_history.h"
#include "spir/engine/prediction.h"
#include "spir/engine/record_store.h"
#include "spir/engine/robot_description.h"
#include "spir/engine/selection.h"
#include "spir/engine/time.h"
#include "spir/engine/zoom.h"
#include "spir/raster/compositor.h"
#include "spir/raster/contact_shadow.h"
#include "spir/raster/lines.h"
#include "spir/raster/ray_caster.h"
#include "spir/raster/robot_model.h"

#include <opencv2/core/mat.hpp>

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

namespace spir {

enum class SelectionRule { kDistanceThreshold, kInView };

/// The last received pose drawn beside the predicted one: its look (style,
/// opacity, colour, tint: raster's GhostLook) and when and how it is cast.
struct GhostSettings : GhostLook {
  bool enabled = false;
  /// The ghost is cast at 1/downscale of the output resolution in each
  /// direction, without anti-aliasing (1, 2 or 4): a quarter of the rays at 2.
  int downscale = 2;
  /// Not drawn while the drawn pose lies within this distance (m) of the
  /// received one and within this angle (rad) of its heading.
  double min_offset = 0.02;
  double min_turn = 0.01;
};

/// How the engine shows what it holds. A plain value: copy, edit and hand it
/// to Engine::setView() from any thread.
struct ViewSettings {
  SelectionRule selection = SelectionRule::kDistanceThreshold;
  double distance_threshold = 8.0;  ///< m, the paper's D
  InViewPolicy::Options in_view;
  ZoomSettings zoom;
  bool guide_lines = true;
  GuideLineSettings lines;
  LineStyle axle_style{{0, 220, 255}, 3.0f, LinePattern::kSolid, 0.5f, 0.3f, 1.0f};
  LineStyle path_style{{255, 200, 0}, 3.0f, LinePattern::kDashed, 0.5f, 0.3f, 1.0f};
  /// The start of the paths the robot drives before a command sent now
  /// reaches it (EngineSettings::uplink_delay at its speed): solid, red.
  LineStyle committed_style{{40, 40, 235}, 5.0f, LinePattern::kSolid, 0.5f, 0.3f, 1.0f};
  /// The marks across the paths every lines.mark_every seconds (or metres).
  LineStyle mark_style{{255, 255, 255}, 3.0f, LinePattern::kSolid, 0.5f, 0.3f, 1.0f};
  /// kOff is the paper's view. With kCommands the guide lines follow the
  /// operator's newest command (what the operator is asking for now) from the
  /// predicted pose; otherwise the drawn state's own speed and steering.
  PredictionSettings prediction;
  GhostSettings ghost;
  bool hud = true;
  ShadingSettings shading;
  std::string link_label;  ///< shown in the HUD (e.g. the link preset)
  /// The soft contact shadow under the drawn robot (spir/raster/
  /// contact_shadow.h): how much the ground darkens where the robot hides
  /// all of the sky, [0, 1]; 0: no shadow.
  float shadow = 0.8f;
  /// Picture-in-picture: the newest received image (what the front camera
  /// condition shows) as an inset in the bottom-right corner, `inset_width`
  /// of the output's width, framed, with its age. Off by default and in the
  /// paper's conditions.
  bool inset = false;
  double inset_width = 0.3;  ///< share of the output's width, [0.05, 0.9]
};

struct EngineSettings {
  RobotDescription robot = defaultRobotDescription();
  RecordStore::Options store;
  PoseHistory::Options poses;
  CommandHistory::Options commands;
  CompositorSettings compositor;
  StaleLimits stale;          ///< when the HUD says STALE (hud.h)
  ClockOffset clock;          ///< robot = station + offset
  Seconds uplink_delay{0.0};  ///< a command's trip from the station to the robot
  ViewSettings view;          ///< the initial view
};

/// What a frame showed, for logs and metrics (frames.csv in the replay).
struct FrameInfo {
  StationTime t;
  bool has_background = false;
  RecordId record_id = 0;
  RobotTime record_stamp;
  RobotTime pose_stamp;                              ///< of the newest received state
  Pose3 world_T_robot = Pose3::Identity();           ///< the pose the CG robot is drawn at
  Pose3 received_world_T_robot = Pose3::Identity();  ///< the newest received pose
  Pose3 world_T_camera = Pose3::Identity();          ///< the background's camera (C to W)
  PredictionMode prediction = PredictionMode::kOff;
  Seconds horizon{0.0};  ///< how far the drawn pose was predicted
  bool ghost_drawn = false;
  SelectionKind selection = SelectionKind::kNone;
  std::optional<Zoom> zoom;                  ///< present when has_background
  std::optional<Eigen::Vector2d> origin_px;  ///< R's origin in the output image
  cv::Rect inset;                            ///< where the inset was drawn; empty: none
  cv::Rect robot_bbox;   ///< bounding box of the robot's drawn pixels (alpha > 0.5)
  int robot_pixels = 0;  ///< pixels with alpha > 0.5
  /// The HUD's STALE: the newest pose or the newest image older than its
  /// limit (EngineSettings::stale, hud.h), at the display time in robot time.
  bool stale = false;
  RobotTime newest_image_stamp;  ///< of the newest stored image (with a background)
  double render_ms = 0.0;

  /// A world point in the output image (through this frame's zoomed view of
  /// the background camera); empty without a background or behind the camera.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& point_W) const;
};

struct FrameWork;   // one frame in flight: its plan and scratch (engine.cpp)
struct EngineView;  // a view and the selection policy made for it (engine.cpp)

class Engine {
 public:
  /// Builds the robot's BVHs (once). Throws RasterError / MeshError for a
  /// broken model and std::invalid_argument for inconsistent settings.
  Engine(EngineSettings settings, RobotModel model);
  ~Engine();

  /// An image as it arrived; its capture pose is looked up in the pose
  /// history when the message carries none. Thread-safe.
  RecordStore::InsertResult pushImage(ImageMessage message);
  /// A robot state sample. Thread-safe.
  StateInsert pushState(const RobotState& state);
  /// An operator command, as it is sent (stamp on the station clock).
  /// Thread-safe; bad values are refused and counted (commands()).
  CommandInsert pushCommand(const OperatorCommand& command);

  /// Replaces the view; the next frame to start uses it. Throws
  /// std::invalid_argument for inconsistent settings (the view is then
  /// unchanged). Thread-safe.
  void setView(const ViewSettings& view);
  /// The view the next frame will use. Thread-safe.
  ViewSettings view() const;

  /// Replaces the robot-minus-station clock offset (EngineSettings::clock),
  /// e.g. as a round-trip estimate over the link improves; the next frame to
  /// start converts its display time with it. Throws std::invalid_argument
  /// for a non-finite offset. Thread-safe.
  void setClockOffset(ClockOffset clock);
  /// The offset the next frame will use. Thread-safe.
  ClockOffset clockOffset() const;

  /// Renders the SPIR view for station time `now` into `out` (CV_8UC3 or
  /// CV_8UC4, any size from kMinOutputSize up; created as CV_8UC3 1280x720
  /// when empty). Without a pose or a background it draws a waiting screen
  /// and says so in the FrameInfo. Throws std::invalid_argument for another
  /// type or a smaller size, and RasterError when Embree reported an error
  /// while casting (that frame only: the next one starts afresh). One thread
  /// at a time.
  FrameInfo renderFrame(StationTime now, cv::Mat& out);

  /// The smallest output the engine draws (pixels, each side).
  static constexpr int kMinOutputSize = 16;

  const PoseHistory& poses() const { return poses_; }
  const CommandHistory& commands() const { return commands_; }
  const RecordStore& records() const { return records_; }
  /// The settings the engine was made with; `view` is the initial view.
  const EngineSettings& settings() const { return settings_; }
  /// The robot layer of the last frame (output-image pixels; alpha, depth and
  /// part ids), e.g. for picking or masks. Valid until the next renderFrame();
  /// read it from the rendering thread only.
  const RobotLayer& robotLayer() const;

 private:
  friend class FrameSource;
  // The frame in four stages; FrameSource runs them as a TBB pipeline.
  // plan() and cast() are serial (they touch the on-screen record and the
  // caster's part transforms); prepare() and finish() only read the engine
  // and may run on frames concurrently. renderFrame() runs plan, then
  // fetch() and, with a background, the resample alongside cast().
  void plan(StationTime now, FrameWork& work);
  void prepare(FrameWork& work) const;
  bool fetch(FrameWork& work) const;  // prepare's first half: false = waiting screen drawn
  void cast(FrameWork& work);
  void finish(FrameWork& work) const;
  // plan(): the drawn state at robot time `robot_now` (prediction).
  RobotState predictNow(const EngineView& view, const RobotState& latest, RobotTime robot_now,
                        const ClockOffset& clock);
  void fillHud(StationTime now, RobotTime robot_now, const Selection& selection,
               FrameWork& work);                        // plan()
  void noticeFarFuture(StationTime now, HudInfo& hud);  // plan()
  void drawInset(FrameWork& work) const;
  void drawGuideLines(FrameWork& work) const;                          // finish()
  static void measureRobot(const RobotLayer& layer, FrameInfo& info);  // finish()

  std::shared_ptr<const EngineView> currentView() const;

  EngineSettings settings_;
  PoseHistory poses_;
  RecordStore records_;
  CommandHistory commands_;
  mutable std::mutex view_mutex_;
  std::shared_ptr<const EngineView> view_;
  std::atomic<double> clock_offset_s_;  // robot minus station, s (setClockOffset)
  RayCaster caster_;
  ContactShadow shadow_;                    // measured once, for the model at rest
  std::vector<Eigen::Vector3d> outline_R_;  // the model's support points (the zoom's d)
  Compositor compositor_;
  // Serial-stage state.
  std::optional<RecordId> current_;
  std::vector<Eigen::Isometry3d> part_transforms_;
  std::vector<OperatorCommand> command_window_;
  static constexpr double kNoticeSeconds = 10.0;
  std::uint64_t far_refused_ = 0;
  std::uint64_t clock_jumps_ = 0;
  StationTime notice_since_;
  std::string notice_;
  // renderFrame()'s own frame in flight, reused frame after frame.
  std::unique_ptr<FrameWork> work_;
};

}  // namespace spir
