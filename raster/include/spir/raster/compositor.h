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
#include <string_view>

namespace spir {

/// What the HUD shows. Ages in seconds.
/// The HUD as plain text: a band at the top (status, and a label under it),
/// and from the bottom up an alarm (large, red), a warning and a notice
/// (amber). Empty strings are not drawn. raster knows nothing of what the
/// words mean; the engine (spir/engine/hud.h) or a GUI writes them.
struct HudText {
  std::string status;   ///< e.g. "background 2.1 s old   pose 0.50 s old   zoom 2.77x"
  std::string label;    ///< e.g. "C SPIR | link paper-spir"
  std::string alarm;    ///< e.g. "STALE"
  std::string warning;  ///< e.g. "robot may be out of view"
  std::string notice;   ///< e.g. a count of refused stamps
};

/// Paints `hud` over `image` (CV_8UC3), darkening the band behind the top
/// lines; sized to the image's height.
void paintHud(const HudText& hud, cv::Mat& image);

/// A plain dark screen that says what is missing (e.g. "waiting for
/// images"), for a view with nothing to show yet. `image` keeps its size and
/// type (CV_8UC3).
void paintWaitingScreen(std::string_view message, cv::Mat& image);

/// How a ghost (a second rendering of the model, e.g. where the robot was
/// last seen) shows over the first.
enum class GhostStyle {
  kTranslucent,  ///< the model, shaded, blended at `opacity` over what lies behind it
  kOutline,      ///< only the model's silhouette, opaque, in `colour`
};

/// How a ghost is laid over the first rendering (see mergeGhost). The
/// engine's GhostSettings is this look plus when and how finely to cast it.
struct GhostLook {
  GhostStyle style = GhostStyle::kTranslucent;
  float opacity = 0.35f;            ///< (0, 1], kTranslucent
  cv::Vec3b colour{255, 255, 255};  ///< BGR; kOutline's colour, kTranslucent's tint
  float tint = 0.5f;                ///< [0, 1], share of `colour` in a translucent ghost
};

/// Lays `ghost` (a RobotLayer of the output size / downscale, e.g. rendered
/// without anti-aliasing by a camera cropped to that size) into `robot` (of
/// the output size) by depth, pixel by pixel: where the robot is nearer, the
/// robot stays; elsewhere the ghost goes over it (translucent) or replaces it
/// (outline). Merged pixels take the nearer depth and id 0; `robot.bounds`
/// grows to cover them. Pure on its arguments; one thread per `robot`.
void mergeGhost(const RobotLayer& ghost, int downscale, const GhostLook& look, RobotLayer& robot);

/// What fills the output where the zoom's crop runs past the image (a zoom
/// below 1, or a robot-centred crop let past the edges).
enum class Padding {
  kColour,  ///< the `border` colour: plainly not image
  kEdge,    ///< the image's outermost pixels, stretched outwards
};
const char* toString(Padding padding);

struct CompositorSettings {
  cv::Vec3b border{48, 48, 48};  ///< BGR; kColour's colour (a neutral dark grey)
  Padding padding = Padding::kColour;
};

class Compositor {
 public:
  explicit Compositor(CompositorSettings settings = {}) : settings_(settings) {}

  /// background: the full background image (CV_8UC3 BGR); crop: the zoom's
  /// crop in its pixels; robot and lines may be null; hud may be null.
  /// out must be CV_8UC3 or CV_8UC4 of the output size (it is created as
  /// CV_8UC3 when empty); the layers must match that size.
  void compose(const cv::Mat& background, const PixelRect& crop, const RobotLayer* robot,
               const LineLayer* lines, const HudText* hud, cv::Mat& out);

  /// compose() in two steps, for a pipeline that runs them as separate
  /// stages. Both are const and may run on several threads at once (each
  /// with its own `out`). resample(): the crop of the background into `out`
  /// (CV_8UC3 of the output size), by separable fixed-point bilinear
  /// interpolation within one level of exact; rows in parallel (TBB).
  void resample(const cv::Mat& background, const PixelRect& crop, cv::Mat& out) const;
  /// overlay(): robot and lines over `out` (CV_8UC3) ordered by depth, then
  /// the HUD. Layers may be null and must have out's size.
  void overlay(const RobotLayer* robot, const LineLayer* lines, const HudText* hud,
               cv::Mat& out) const;

 private:
  CompositorSettings settings_;
  cv::Mat bgr_;  // scratch for BGRA output
};

}  // namespace spir
