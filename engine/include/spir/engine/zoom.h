#pragma once
// The zoom that keeps the robot's on-screen size constant (docs/spec.md §5).
//
// d is the robot's distance from the background's viewpoint: the distance at
// which the view's vertical extent H = 2 d tan(theta / 2) is measured. With k
// the wanted ratio h / H,
//
//     theta = 2 atan(h / (2 d k)),    s = tan(theta0 / 2) / tan(theta / 2),
//
// where theta0 is the vertical field of view of the unzoomed view. The view is
// a crop of the background image (the unzoomed view divided by s) resampled to
// the output size; the output camera follows from the crop. s is clamped to
// [s_min, s_max]. Below 1 (a camera too close to the robot) the crop is
// larger than the image: the view widens past the image's edges and the
// compositor pads what lies outside (CompositorSettings::padding), so that
// the robot keeps its size; s_min = 1 is the paper's rule (no zooming out
// past the image).
//
// The unzoomed view is the largest centred crop of the background image with
// the output's aspect ratio (the whole image when the aspects agree).
//
// How d is measured (ZoomDistance): the paper treats the robot as an upright
// object of height h at depth d. That holds far away; up close, a camera that
// looks down sees the robot's top as well, and its image grows faster than
// 1 / depth (measured: 27 % taller after a switch from 9.6 m to 2.7 m). The
// default, kApparent, takes d as the depth at which an upright h-tall object
// would look as tall as the robot itself does: its outline's projection (the
// model's support points, spir/raster/robot_model.h outlinePoints) when
// given, else its projected body box, which up close overstates the drawn
// robot's height (the box's top face is seen, the model's rounded top is
// lower). It equals the depth for a distant robot and keeps the on-screen
// height at k of the view at any distance. kDepth is the paper's literal
// depth of the body centre.
//
// All functions are pure and thread-safe.

#include "spir/engine/pose.h"
#include "spir/raster/camera.h"

#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

namespace spir {

enum class ZoomMode {
  kOff,           ///< existing SPIR: the unzoomed view
  kPaper,         ///< crop about the image centre (the paper)
  kRobotCentred,  ///< crop centred on the robot's projection
};
const char* toString(ZoomMode mode);

enum class ZoomDistance {
  kApparent,  ///< d from the robot's projected height (default)
  kDepth,     ///< d = depth of the body-box centre along the optical axis
};

struct ZoomSettings {
  ZoomMode mode = ZoomMode::kPaper;
  double k = 0.25;     ///< wanted robot height / view height, in (0, 1)
  double s_max = 4.0;  ///< the largest zoom factor (>= 1)
  /// Robot-centred only: keep the crop inside the image (true) or let it run
  /// past the edges (false; the compositor pads). A crop larger than the
  /// image (s < 1) is kept around it instead: as little padding as it can.
  bool clamp_to_image = true;
  ZoomDistance distance = ZoomDistance::kApparent;
  /// The smallest zoom factor, in (0, 1]: how far the view may widen past
  /// the image when the camera is too close. 1: never (the paper).
  double s_min = 0.02;
};

struct Zoom {
  double d = 0.0;        ///< m, the distance used in the formula (0 if behind)
  double depth = 0.0;    ///< m, depth of the body-box centre (0 if behind)
  double theta = 0.0;    ///< rad, vertical field of view of the output
  double theta0 = 0.0;   ///< rad, vertical field of view unzoomed
  double s = 1.0;        ///< zoom factor after clamping
  bool clamped = false;  ///< s was limited to [s_min, s_max], or the robot is behind
  PixelRect crop;        ///< in background-image pixels (edge coordinates)
  CameraModel output;    ///< the camera of the output image
  /// The crop runs past the image by more than a hundredth of a pixel: part
  /// of the output is padding, not image.
  bool padded = false;
};

/// Throws std::invalid_argument unless k lies in (0, 1), s_max is a finite
/// number >= 1 and s_min lies in (0, 1].
void validate(const ZoomSettings& settings);

/// The zoom for one display frame. background: the camera of the background
/// image; camera_T_robot: the current robot pose seen from the background
/// camera (camera_T_robot = world_T_camera^-1 * world_T_robot); body and
/// robot_height in metres (robot_height > 0). When the robot is behind the
/// camera, s = 1 (flagged clamped) and the crop is centred; when only part of
/// its box is in front, d falls back to the depth. outline_R: points in R
/// whose projection spans the robot (kApparent uses them when every one is
/// in front; empty: the body box). Reads outline_R only during the call.
/// Throws std::invalid_argument for settings validate() refuses, an output
/// size below 1 or robot_height <= 0.
Zoom computeZoom(const CameraModel& background, const Pose3& camera_T_robot,
                 const Eigen::AlignedBox3d& body, double robot_height, const ZoomSettings& settings,
                 int out_width, int out_height, std::span<const Eigen::Vector3d> outline_R = {});

/// theta = 2 atan(h / (2 d k)) (docs/spec.md §5), radians.
double zoomFieldOfView(double robot_height, double d, double k);
/// s = tan(theta0 / 2) / tan(theta / 2), unclamped.
double zoomFactor(double theta0, double theta);

/// How steady the robot's on-screen size is over a drive, the quantity the
/// zoom exists to hold (docs/spec.md §5): the coefficient of variation of its height
/// in pixels over the frames it was measured in, its largest and smallest
/// height against the median, and the mean relative jump between
/// consecutive measured frames on different backgrounds (a switch). Feed it
/// one height per frame where the whole robot is on screen; it keeps every
/// height (8 bytes a frame). Not thread-safe.
class HeightSteadiness {
 public:
  /// height_px: the robot's drawn height this frame (> 0; others are
  /// ignored); background: the id of the image it was drawn over.
  void add(double height_px, std::uint64_t background);

  std::size_t frames() const { return n_; }
  double meanPx() const { return n_ > 0 ? sum_ / static_cast<double>(n_) : 0.0; }
  /// Population standard deviation / mean; 0 with fewer than two frames.
  double cv() const;
  /// Mean of |h - h_before| / h_before over switches; 0 with none.
  double meanSwitchJump() const {
    return jumps_ > 0 ? jump_sum_ / static_cast<double>(jumps_) : 0.0;
  }
  std::size_t switches() const { return jumps_; }
  /// The median height (the mean of the middle two for an even count); 0
  /// with none.
  double medianPx() const;
  /// The tallest and the shortest height over the median; 0 with none.
  double maxOverMedian() const;
  double minOverMedian() const;

 private:
  std::vector<double> heights_;
  std::size_t n_ = 0;
  double sum_ = 0.0;
  double sq_ = 0.0;
  double previous_ = 0.0;
  std::uint64_t previous_background_ = 0;
  double jump_sum_ = 0.0;
  std::size_t jumps_ = 0;
};

}  // namespace spir
