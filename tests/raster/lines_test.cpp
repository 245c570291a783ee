#include "spir/raster/lines.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace spir {
namespace {

const CameraModel kCamera = CameraModel::fromVerticalFov(320, 240, 60.0 * M_PI / 180.0);

// Lines given directly in the camera frame C.
const Eigen::Isometry3d kIdentity = Eigen::Isometry3d::Identity();

Polyline3 line(std::vector<Eigen::Vector3d> points, LineStyle style = {}) {
  return {std::move(points), style};
}

// Asserts that every drawn pixel lies within `limit` pixels of segment a-b.
void expectAllPixelsNear(const LineLayer& layer, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                         double limit) {
  const Eigen::Vector2d ab = b - a;
  for (int y = 0; y < layer.alpha.rows; ++y) {
    for (int x = 0; x < layer.alpha.cols; ++x) {
      if (layer.alpha.at<float>(y, x) == 0.0f) continue;
      const Eigen::Vector2d p(x, y);
      const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      ASSERT_LT((p - (a + t * ab)).norm(), limit) << "pixel " << x << "," << y;
    }
  }
}

TEST(Lines, PixelsLieOnTheAnalyticProjection) {
  LineLayer layer;
  layer.clear(320, 240);
  // A ground line 1 m below the camera, from 2 m to 20 m ahead, 0.5 m right.
  LineStyle style;
  style.width_px = 3.0f;
  const Eigen::Vector3d a(0.5, 1.0, 2.0);
  const Eigen::Vector3d b(0.5, 1.0, 20.0);
  drawLines(kCamera, kIdentity, {line({a, b}, style)}, layer);
  const Eigen::Vector2d pa = *kCamera.project(a);
  const Eigen::Vector2d pb = *kCamera.project(b);
  // Row by row, the coverage-weighted centre matches the projected segment.
  int rows = 0;
  for (int y = static_cast<int>(std::ceil(pb.y())) + 2; y < std::min(239.0, pa.y() - 2); ++y) {
    double sum = 0.0;
    double weighted = 0.0;
    for (int x = 0; x < 320; ++x) {
      sum += layer.alpha.at<float>(y, x);
      weighted += layer.alpha.at<float>(y, x) * x;
    }
    ASSERT_GT(sum, 0.0) << "row " << y;
    const double t = (y - pa.y()) / (pb.y() - pa.y());
    const double expected_x = pa.x() + t * (pb.x() - pa.x());
    EXPECT_NEAR(weighted / sum, expected_x, 0.15) << "row " << y;
    ++rows;
  }
  EXPECT_GT(rows, 40);
  // Nothing far from the line.
  expectAllPixelsNear(layer, pa, pb, 0.5 * style.width_px + 1.0);
}

// Through a fisheye a straight 3D line is a curve: drawn column by column, it
// follows the lens's projection of the line, not the chord between its ends.
TEST(Lines, AStraightLineBendsThroughAFisheye) {
  const CameraModel fisheye(640, 480, 260.0, 260.5, 319.5, 239.5,
                            Distortion::equidistant(-0.013, 0.0021, -0.0008, 0.0001));
  LineLayer layer;
  layer.clear(640, 480);
  // A line across the view 2 m ahead and 1 m up: 90 degrees wide.
  const Eigen::Vector3d a(-2.0, -1.0, 2.0);
  const Eigen::Vector3d b(2.0, -1.0, 2.0);
  LineStyle style;
  style.width_px = 3.0f;
  drawLines(fisheye, kIdentity, {line({a, b}, style)}, layer);
  const Eigen::Vector2d pa = *fisheye.project(a);
  const Eigen::Vector2d pb = *fisheye.project(b);
  const Eigen::Vector2d pm = *fisheye.project(0.5 * (a + b));
  ASSERT_GT(std::abs(pm.y() - 0.5 * (pa.y() + pb.y())), 20.0);  // the lens bends it this much
  int columns = 0;
  for (int x = static_cast<int>(pa.x()) + 5; x < static_cast<int>(pb.x()) - 5; x += 7) {
    // Where the lens puts the line in this column: the 3D point whose
    // projection has this x (bisection along the line).
    double lo = 0.0, hi = 1.0;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (fisheye.project(a + mid * (b - a))->x() < x ? lo : hi) = mid;
    }
    const double expected_y = fisheye.project(a + lo * (b - a))->y();
    double sum = 0.0, weighted = 0.0;
    for (int y = 0; y < 480; ++y) {
      sum += layer.alpha.at<float>(y, x);
      weighted += layer.alpha.at<float>(y, x) * y;
    }
    ASSERT_GT(sum, 0.0) << "column " << x;
    EXPECT_NEAR(weighted / sum, expected_y, 0.3) << "column " << x;
    ++columns;
  }
  EXPECT_GT(columns, 40);
}

TEST(Lines, DepthIsPerspectiveCorrect) {
  LineLayer layer;
  layer.clear(320, 240);
  const Eigen::Vector3d a(0.0, 1.0, 2.0);
  const Eigen::Vector3d b(0.0, 1.0, 30.0);
  drawLines(kCamera, kIdentity, {line({a, b})}, layer);
  // On the ground plane y = 1: the row v sees depth z = fy * 1 / (v - cy).
  for (int v = 130; v < 230; v += 10) {
    const int u = 160;
    if (layer.alpha.at<float>(v, u) < 0.99f) continue;
    const double expected = kCamera.fy() * 1.0 / (v - kCamera.cy());
    EXPECT_NEAR(layer.depth.at<float>(v, u), expected, 1e-3 * expected) << "row " << v;
  }
}

// A path from behind the camera to in front: only the visible part is drawn,
// on its own side of the screen; nothing wraps around.
TEST(Lines, APathCrossingTheNearPlaneDoesNotWrap) {
  LineLayer layer;
  layer.clear(320, 240);
  const Eigen::Vector3d behind(-2.0, 1.0, -3.0);  // left, behind the camera
  const Eigen::Vector3d ahead(2.0, 1.0, 6.0);     // right, in front
  const LineStats stats = drawLines(kCamera, kIdentity, {line({behind, ahead})}, layer, 0.1);
  EXPECT_EQ(stats.segments_clipped, 1u);
  EXPECT_GT(stats.pixels, 0u);
  // The visible part runs from the near-plane cut (far off to the left and
  // below) towards the right; the projection of the hidden part would be on the
  // right. Every drawn pixel lies near the visible segment's projection.
  const double t = (0.1 - behind.z()) / (ahead.z() - behind.z());
  const Eigen::Vector3d cut = behind + t * (ahead - behind);
  const Eigen::Vector2d pc = *kCamera.project(cut, 0.05);
  const Eigen::Vector2d pa = *kCamera.project(ahead);
  expectAllPixelsNear(layer, pc, pa, 3.0);
  // Entirely behind: nothing.
  LineLayer empty;
  empty.clear(320, 240);
  const LineStats none =
      drawLines(kCamera, kIdentity, {line({{0, 1, -1}, {1, 1, -5}})}, empty, 0.1);
  EXPECT_EQ(none.pixels, 0u);
  EXPECT_EQ(cv::countNonZero(empty.alpha > 0), 0);
}

TEST(Lines, FarOutOfRangeCoordinatesAreClippedNotLooped) {
  LineLayer layer;
  layer.clear(320, 240);
  // Endpoints that project millions of pixels away; the segment crosses the image.
  const Eigen::Vector3d a(-1e6, 0.0, 1.0);
  const Eigen::Vector3d b(1e6, 0.1, 1.0);
  const LineStats stats = drawLines(kCamera, kIdentity, {line({a, b})}, layer);
  EXPECT_GT(stats.pixels, 300u);
  EXPECT_LT(stats.pixels, 320u * 10);  // a thin line across, not a filled screen
  EXPECT_LE(layer.bounds.width, 320);
  // A NaN point is skipped and counted, and nothing is drawn for it.
  LineLayer other;
  other.clear(320, 240);
  const LineStats bad = drawLines(
      kCamera, kIdentity, {line({{0, 0, 2}, {std::nan(""), 0, 3}, {0.2, 0, INFINITY}})}, other);
  EXPECT_EQ(bad.segments_invalid, 2u);
  EXPECT_EQ(bad.pixels, 0u);
  EXPECT_EQ(cv::countNonZero(other.alpha > 0), 0);
}

TEST(Lines, DashesFollowTheGroundInMetres) {
  LineStyle dashed;
  dashed.pattern = LinePattern::kDashed;
  dashed.dash_m = 0.5f;
  dashed.gap_m = 0.5f;
  // A line across the view at constant depth: screen length is proportional to metres.
  LineLayer layer;
  layer.clear(320, 240);
  drawLines(kCamera, kIdentity, {line({{-1.5, 0, 5}, {1.5, 0, 5}}, dashed)}, layer);
  int painted = 0;
  int total = 0;
  const int row = static_cast<int>(std::lround(kCamera.cy()));
  const int u0 = static_cast<int>(std::ceil(kCamera.project({-1.5, 0, 5})->x()));
  const int u1 = static_cast<int>(std::floor(kCamera.project({1.5, 0, 5})->x()));
  for (int u = u0 + 3; u <= u1 - 3; ++u) {
    ++total;
    painted += layer.alpha.at<float>(row, u) > 0.5f;
  }
  EXPECT_NEAR(static_cast<double>(painted) / total, 0.5, 0.05);
  LineStyle dotted = dashed;
  dotted.pattern = LinePattern::kDotted;
  dotted.dash_m = 0.25f;
  LineLayer dots;
  dots.clear(320, 240);
  const LineStats s =
      drawLines(kCamera, kIdentity, {line({{-1.5, 0, 5}, {1.5, 0, 5}}, dotted)}, dots);
  EXPECT_EQ(s.segments_drawn, 13u);  // dots at -1.5, -1.25, ..., 1.5
}

// Each row visits only a band along the segment: thick lines at every slope
// (and both directions) still cover every pixel they should, the spans hold
// every written pixel, and clearing by the spans leaves nothing behind.
TEST(Lines, EveryCoveredPixelIsVisitedAtAnySlope) {
  LineLayer layer;
  layer.clear(320, 240);
  LineStyle style;
  style.width_px = 5.0f;
  const double half = 0.5 * style.width_px;
  const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> ends = {
      {{-2.0, -1.2, 5}, {2.0, 1.3, 5}},   // shallow diagonal
      {{0.3, -1.5, 5}, {0.5, 1.5, 5}},    // steep
      {{1.5, 1.4, 5}, {-1.4, -1.5, 5}},   // about 45 degrees, drawn backwards
      {{-2.5, 0.2, 5}, {2.5, 0.21, 5}},   // nearly horizontal
      {{-0.9, -1.0, 5}, {-0.9, 0.6, 5}},  // vertical
  };
  std::vector<Polyline3> lines;
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> screen;
  for (const auto& [a, b] : ends) {
    lines.push_back(line({a, b}, style));
    screen.emplace_back(*kCamera.project(a), *kCamera.project(b));
  }
  drawLines(kCamera, kIdentity, lines, layer);
  ASSERT_EQ(layer.span_begin.size(), 240u);
  int full = 0;
  for (int y = 0; y < 240; ++y) {
    for (int x = 0; x < 320; ++x) {
      double distance = 1e9;
      for (const auto& [a, b] : screen) {
        const Eigen::Vector2d p(x, y);
        const Eigen::Vector2d ab = b - a;
        const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
        distance = std::min(distance, (p - (a + t * ab)).norm());
      }
      const float alpha = layer.alpha.at<float>(y, x);
      // Box-filtered coverage of the nearest line, which the drawn alpha
      // (the most of all lines') cannot be below.
      const double cover = std::clamp(half + 0.5 - distance, 0.0, 1.0);
      ASSERT_GE(alpha, cover - 1e-4) << "pixel " << x << "," << y;
      full += cover == 1.0;
      if (distance > half + 0.5) {
        ASSERT_EQ(alpha, 0.0f) << "pixel " << x << "," << y;
      }
      if (alpha > 0.0f) {
        ASSERT_GE(x, layer.span_begin[static_cast<std::size_t>(y)]) << "row " << y;
        ASSERT_LT(x, layer.span_end[static_cast<std::size_t>(y)]) << "row " << y;
      }
    }
  }
  EXPECT_GT(full, 2000);
  layer.clear(320, 240);
  EXPECT_EQ(cv::countNonZero(layer.alpha != 0.0f), 0);
  EXPECT_EQ(cv::countNonZero(layer.depth != std::numeric_limits<float>::infinity()), 0);
}

TEST(Lines, ClearEmptiesOnlyWhatWasDrawnAndKeepsBuffers) {
  LineLayer layer;
  layer.clear(320, 240);
  const float* data = layer.alpha.ptr<float>();
  drawLines(kCamera, kIdentity, {line({{0, 0.5, 2}, {0.5, 0.5, 4}})}, layer);
  EXPECT_GT(cv::countNonZero(layer.alpha > 0), 0);
  layer.clear(320, 240);
  EXPECT_EQ(cv::countNonZero(layer.alpha > 0), 0);
  EXPECT_EQ(layer.alpha.ptr<float>(), data);  // no reallocation
}

// A dashed line of zero period looped for ever; such a style is refused.
TEST(Lines, RefusesStylesThatCannotBeDrawn) {
  LineLayer layer;
  LineStyle dashed;
  dashed.pattern = LinePattern::kDashed;
  dashed.dash_m = 0.0f;
  dashed.gap_m = 0.0f;
  const std::vector<Polyline3> lines = {line({{-1, 0, 5}, {1, 0, 5}}, dashed)};
  EXPECT_THROW(drawLines(kCamera, Eigen::Isometry3d::Identity(), lines, layer),
               std::invalid_argument);
  LineStyle wide;
  wide.width_px = std::nanf("");
  EXPECT_THROW(validate(wide), std::invalid_argument);
  LineStyle dotted;
  dotted.pattern = LinePattern::kDotted;
  dotted.dash_m = 1e-6f;
  EXPECT_THROW(validate(dotted), std::invalid_argument);
  EXPECT_NO_THROW(validate(LineStyle{}));
}

}  // namespace
}  // namespace spir
