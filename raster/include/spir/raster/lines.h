#pragma once
// Anti-aliased guide lines drawn through a camera (docs/spec.md §6).
//
// Polylines are given in 3D (any frame; a transform takes them to the camera
// frame C). They are clipped at the near plane in 3D, so a path that passes
// behind the camera never wraps around the screen; dash patterns are laid out
// in metres along the 3D line, so dashes shrink with distance as paint on the
// ground would; each projected piece is drawn as a thick segment with
// coverage-based anti-aliasing and a per-pixel depth, which lets the
// compositor hide the line where the robot is in front of it.
//
// Thread safety: drawLines() writes only into the caller's LineLayer.

#include "spir/raster/camera.h"

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <vector>

namespace spir {

enum class LinePattern { kSolid, kDashed, kDotted };

struct LineStyle {
  cv::Vec3b colour{0, 255, 255};  ///< BGR
  float width_px = 3.0f;          ///< full width in output pixels
  LinePattern pattern = LinePattern::kSolid;
  float dash_m = 0.5f;  ///< dashed: painted length (m); dotted: dot spacing (m)
  float gap_m = 0.3f;   ///< dashed: gap length (m)
  float opacity = 1.0f;
};

struct Polyline3 {
  std::vector<Eigen::Vector3d> points;
  LineStyle style;
};

/// What drawLines() writes, at the camera's size; owned by the caller and reused.
struct LineLayer {
  cv::Mat colour;   ///< CV_8UC3 BGR
  cv::Mat alpha;    ///< CV_32FC1 coverage x opacity
  cv::Mat depth;    ///< CV_32FC1 camera depth (m) of the line at the pixel, +inf where none
  cv::Rect bounds;  ///< pixels written since the last clear()
  /// Per row y, the columns [span_begin[y], span_end[y]) drawLines() may have
  /// written since the last clear() (none when begin >= end), so that the
  /// compositor and clear() visit those instead of all of `bounds`. Sized by
  /// the first drawLines() after a clear(); left empty (and `bounds` used)
  /// for a layer written by hand.
  std::vector<int> span_begin;
  std::vector<int> span_end;
  /// Sizes the buffers (allocating only on a size change) and empties them.
  void clear(int width, int height);
};

/// Throws std::invalid_argument unless width_px lies in (0, 100], opacity in
/// [0, 1], and a dashed or dotted pattern's lengths are at least 1 cm (a
/// zero period would never end).
void validate(const LineStyle& style);

struct LineStats {
  std::size_t segments_drawn = 0;
  std::size_t segments_clipped = 0;  ///< cut or dropped at the near plane
  std::size_t segments_invalid = 0;  ///< skipped: a NaN or infinite point
  std::size_t pixels = 0;
};

/// Draws the polylines, given in a frame F, through `camera` with
/// camera_T_frame (F to C). near_m: the near plane depth. Adds to `layer`
/// (call layer.clear() once per frame first). Throws std::invalid_argument
/// for a line whose style fails validate().
LineStats drawLines(const CameraModel& camera, const Eigen::Isometry3d& camera_T_frame,
                    const std::vector<Polyline3>& lines, LineLayer& layer, double near_m = 0.05);

}  // namespace spir
