#pragma once
// The compositor: the zoomed crop of the background resampled to the output,
// then the guide lines and the robot ordered per pixel by depth (the robot
// hides a line behind it; a line in front of it stays on top), then the HUD.
//
// Output goes into a caller-provided buffer: CV_8UC3 BGR, or CV_8UC4 BGRA
// (alpha 255). compose() allocates only when the buffer or its own scratch
// has the wrong size, so a display loop that reuses its buffers makes no
// per-frame heap allocation here apart from the HUD's text.
//
// Thread safety: one Compositor per thread (it keeps scratch buffers).

#include "spir/raster/camera.h"
#include "spir/raster/lines.h"
#include "spir/raster/ray_caster.h"

#include <opencv2/core/mat.hpp>

#include <string>

namespace spir {

/// What the HUD shows. Ages in seconds.
struct HudInfo {
  double background_age = 0.0;    ///< display time minus the background's capture stamp
  double pose_age = 0.0;          ///< display time minus the drawn pose's stamp
  double newest_image_age = 0.0;  ///< display time minus the newest received image's stamp
  double zoom = 1.0;              ///< the zoom factor s
  std::string link;               ///< e.g. "paper-spir, 12 images, 0 rejected"
  bool fallback = false;          ///< the selection found no record with the robot in view
  /// s the drawn pose was predicted past the newest received state; shown
  /// when `predicted`.
  double prediction_horizon = 0.0;
  bool predicted = false;
  std::string notice = {};  ///< a warning line above the bottom (e.g. refused stamps); empty: none
};

/// How a second rendering of a model (e.g. where the robot was last seen) is
/// laid over the first (see mergeGhost).
struct GhostLook {
  bool outline = false;             ///< only its silhouette pixels, opaque, in `colour`
  float opacity = 0.35f;            ///< (0, 1], a translucent ghost's
  cv::Vec3b colour{255, 255, 255};  ///< BGR
  float tint = 0.5f;                ///< [0, 1], share of `colour` in a translucent ghost
};

/// Lays `ghost` (a RobotLayer of the output size / downscale, e.g. rendered
/// without anti-aliasing by a camera cropped to that size) into `robot` (of
/// the output size) by depth, pixel by pixel: where the robot is nearer, the
/// robot stays; elsewhere the ghost goes over it (translucent) or replaces it
/// (outline). Merged pixels take the nearer depth and id 0; `robot.bounds`
/// grows to cover them. Pure on its arguments; one thread per `robot`.
void mergeGhost(const RobotLayer& ghost, int downscale, const GhostLook& look, RobotLayer& robot);

/// STALE means the data stopped coming, not that the background is old: SPIR
/// shows old backgrounds on purpose (over the paper's link they are 2-3 s old
/// on arrival and kept for metres). The robot's pose and the newest image are
/// what must keep arriving.
struct CompositorSettings {
  cv::Vec3b border{48, 48, 48};    ///< where the crop runs past the image (BGR)
  double pose_stale_after = 1.5;   ///< s; the paper's poses come every 0.02 s, 0.5 s late
  double image_stale_after = 6.0;  ///< s; the paper's images come every 1.4 s, 1.9 s late
  bool show_hud = true;
};

class Compositor {
 public:
  explicit Compositor(CompositorSettings settings = {}) : settings_(settings) {}

  /// background: the full background image (CV_8UC3 BGR); crop: the zoom's
  /// crop in its pixels; robot and lines may be null; hud may be null.
  /// out must be CV_8UC3 or CV_8UC4 of the output size (it is created as
  /// CV_8UC3 when empty); the layers must match that size.
  void compose(const cv::Mat& background, const PixelRect& crop, const RobotLayer* robot,
               const LineLayer* lines, const HudInfo* hud, cv::Mat& out);

  /// compose() in two steps, for a pipeline that runs them as separate
  /// stages. Both are const and may run on several threads at once (each
  /// with its own `out`). resample(): the crop of the background into `out`
  /// (CV_8UC3 of the output size), by separable fixed-point bilinear
  /// interpolation within one level of exact; rows in parallel (TBB).
  void resample(const cv::Mat& background, const PixelRect& crop, cv::Mat& out) const;
  /// overlay(): robot and lines over `out` (CV_8UC3) ordered by depth, then
  /// the HUD. Layers may be null and must have out's size.
  void overlay(const RobotLayer* robot, const LineLayer* lines, const HudInfo* hud,
               cv::Mat& out) const;

  /// True when the HUD would show STALE for these ages.
  bool stale(const HudInfo& hud) const {
    return hud.pose_age > settings_.pose_stale_after ||
           hud.newest_image_age > settings_.image_stale_after;
  }

 private:
  CompositorSettings settings_;
  cv::Mat bgr_;  // scratch for BGRA output
};

}  // namespace spir
