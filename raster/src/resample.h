#pragma once
// The zoom's resample: an axis-aligned crop of a BGR image scaled to the
// output by separable bilinear interpolation, in fixed point.
//
// The map is a scale and a shift on each axis, so each output column reads
// the same two source columns with the same weights on every row: one table
// per column, one per row, and each source row is interpolated horizontally
// once however many output rows use it. Weights have 8 fractional bits (a
// 1/256 pixel step); both passes round to 8 bits, so that the vertical blend
// runs in 16-bit lanes, and a result is within one level of exact bilinear
// interpolation. Taps past the image read the border colour, as
// cv::BORDER_CONSTANT does, or (replicate) the nearest edge pixel, as
// cv::BORDER_REPLICATE does.

#include "spir/raster/camera.h"

#include <opencv2/core/mat.hpp>

namespace spir::detail {

/// Output pixel (x, y) shows the source point (crop.x + (x + 0.5) sx,
/// crop.y + (y + 0.5) sy), sx = crop.width / W, sy = crop.height / H, in
/// pixel coordinates with pixel centres on integers. src: CV_8UC3; out:
/// CV_8UC3 of the output size (not src). Rows run in parallel (TBB).
void resampleBilinear(const cv::Mat& src, const PixelRect& crop, const cv::Vec3b& border,
                      cv::Mat& out, bool replicate = false);

}  // namespace spir::detail
