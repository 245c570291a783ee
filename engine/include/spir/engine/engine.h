#pragma once
// spir::Engine: the SPIR view for a teleop GUI to embed.
//
// Feed it what arrives from the robot (images with their capture stamps,
// state samples) and ask it for display frames. Each frame it takes the
// newest robot state, selects a past image record as the background, zooms,
// places the CG robot at the current pose as seen from that past camera,
// draws the guide lines and the HUD (SPEC §1-6).
//
// Thread safety: pushImage() and pushState() may be called from any threads
// at any time, also while a frame renders (the stores are internally
// synchronised; JPEG validation runs outside their locks). renderFrame() must
// be called from one thread at a time, and not while a FrameSource
// (frame_source.h) runs this engine: both drive the same frame stages.
//
// Ownership: the engine owns its stores, the ray caster and its scratch
// buffers; the caller owns the output image it passes to renderFrame().

#include "spir/engine/config.h"
#include "spir/engine/guide_lines.h"
#include "spir/engine/pose_history.h"
#include "spir/engine/record_store.h"
#include "spir/engine/selection.h"
#include "spir/engine/time.h"
#include "spir/engine/zoom.h"
#include "spir/raster/compositor.h"
#include "spir/raster/lines.h"
#include "spir/raster/ray_caster.h"
#include "spir/raster/robot_model.h"

#include <opencv2/core/mat.hpp>

#include <memory>
#include <optional>
#include <string>

namespace spir {

enum class SelectionRule { kDistanceThreshold, kInView };

struct EngineSettings {
  RobotDescription robot = defaultRobotDescription();
  RecordStore::Options store;
  PoseHistory::Options poses;
  SelectionRule selection = SelectionRule::kDistanceThreshold;
  double distance_threshold = 8.0;  ///< m, the paper's D
  InViewPolicy::Options in_view;
  ZoomSettings zoom;
  bool guide_lines = true;
  GuideLineSettings lines;
  LineStyle axle_style{{0, 220, 255}, 3.0f, LinePattern::kSolid, 0.5f, 0.3f, 1.0f};
  LineStyle path_style{{255, 200, 0}, 3.0f, LinePattern::kDashed, 0.5f, 0.3f, 1.0f};
  ShadingSettings shading;
  CompositorSettings compositor;
  ClockOffset clock;       ///< robot = station + offset
  std::string link_label;  ///< shown in the HUD (e.g. the link preset)
};

/// What a frame showed, for logs and metrics (frames.csv in the replay).
struct FrameInfo {
  StationTime t;
  bool has_background = false;
  RecordId record_id = 0;
  RobotTime record_stamp;
  RobotTime pose_stamp;
  Pose3 world_T_robot = Pose3::Identity();  ///< the pose the CG robot is drawn at
  SelectionKind selection = SelectionKind::kNone;
  std::optional<Zoom> zoom;                  ///< present when has_background
  std::optional<Eigen::Vector2d> origin_px;  ///< R's origin in the output image
  cv::Rect robot_bbox;   ///< bounding box of the robot's drawn pixels (alpha > 0.5)
  int robot_pixels = 0;  ///< pixels with alpha > 0.5
  bool stale = false;
  double render_ms = 0.0;
};

struct FrameWork;  // one frame in flight: its plan and scratch (engine.cpp)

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

  /// Renders the SPIR view for station time `now` into `out` (CV_8UC3 or
  /// CV_8UC4, of the output size; created as CV_8UC3 1280x720 when empty).
  /// Without a pose or a background it draws a waiting screen and says so in
  /// the FrameInfo. One thread at a time.
  FrameInfo renderFrame(StationTime now, cv::Mat& out);

  const PoseHistory& poses() const { return poses_; }
  const RecordStore& records() const { return records_; }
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

  EngineSettings settings_;
  PoseHistory poses_;
  RecordStore records_;
  std::unique_ptr<SelectionPolicy> policy_;
  RayCaster caster_;
  Compositor compositor_;
  // Serial-stage state.
  std::optional<RecordId> current_;
  std::vector<Eigen::Isometry3d> part_transforms_;
  // renderFrame()'s own frame in flight, reused frame after frame.
  std::unique_ptr<FrameWork> work_;
};

/// The visual model a description names: its URDF (package://NAME/ resolved
/// to the folder above the URDF's own folder, ROS's package layout), its mesh
/// file, or else the built-in UGV sized to its body box, wheelbase, track and
/// wheel radius. Throws MeshError naming the file.
RobotModel robotModelFor(const RobotDescription& robot);

/// Per-wheel steering angles (left, right) of an Ackermann robot for a
/// bicycle-model angle: atan(L / (R -+ track / 2)); zero when straight or
/// skid-steer.
std::pair<double, double> ackermannWheelAngles(const Kinematics& kinematics, double steering);

}  // namespace spir
