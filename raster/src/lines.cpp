#include "spir/raster/lines.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

namespace spir {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Liang-Barsky: clips the 2D segment a + t (b - a), t in [0, 1], to a box.
bool clipToBox(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double x0, double y0, double x1,
               double y1, double& t0, double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - x0, x1 - a.x(), a.y() - y0, y1 - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double r = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, r);
    } else {
      t1 = std::min(t1, r);
    }
    if (t0 > t1) return false;
  }
  return true;
}

// A screen segment from a to b with camera depths za and zb at its ends,
// clipped to the image grown by `pad` pixels; false when nothing is left.
// Depth along the screen segment is perspective-correct in 1/z.
bool clipScreenSegment(Eigen::Vector2d& a, Eigen::Vector2d& b, double& za, double& zb, double pad,
                       int W, int H) {
  double t0 = 0.0;
  double t1 = 1.0;
  if (!clipToBox(a, b, -pad, -pad, W - 1 + pad, H - 1 + pad, t0, t1)) return false;
  const auto depthAt = [&](double t) { return 1.0 / ((1.0 - t) / za + t / zb); };
  std::tie(a, b, za, zb) =
      std::make_tuple(Eigen::Vector2d(a + t0 * (b - a)), Eigen::Vector2d(a + t1 * (b - a)),
                      depthAt(t0), depthAt(t1));
  return true;
}

// The columns of row y within `pad` of the part of segment a-b that lies
// within `pad` rows of it (a long diagonal visits a band along itself, not
// its whole bounding box), within [x0, x1]; false when none.
bool rowSpan(const Eigen::Vector2d& a, const Eigen::Vector2d& ab, int y, double pad, int x0, int x1,
             int& xs, int& xe) {
  xs = x0;
  xe = x1;
  if (ab.y() == 0.0) return true;
  double ta = (y - pad - a.y()) / ab.y();
  double tb = (y + pad - a.y()) / ab.y();
  if (ta > tb) std::swap(ta, tb);
  ta = std::max(ta, 0.0);
  tb = std::min(tb, 1.0);
  if (ta > tb) return false;
  const double xa = a.x() + ta * ab.x();
  const double xb = a.x() + tb * ab.x();
  xs = std::max(x0, static_cast<int>(std::floor(std::min(xa, xb) - pad)));
  xe = std::min(x1, static_cast<int>(std::ceil(std::max(xa, xb) + pad)));
  return xs <= xe;
}

// A screen segment a + t ab, t in [0, 1], `half` pixels either side of it.
struct ScreenSegment {
  Eigen::Vector2d a;
  Eigen::Vector2d ab;
  double length2;
  double length;
  double half;
};

// Box-filtered coverage of pixel p by the thick segment (`along`: p's
// parameter on its line, t: the nearest point's): round ends, or butt ends
// where a dash stops.
inline double coverage(const ScreenSegment& g, const Eigen::Vector2d& p, double along, double t,
                       bool round_caps) {
  if (round_caps || g.length2 == 0.0) {
    return std::clamp(g.half + 0.5 - (p - (g.a + t * g.ab)).norm(), 0.0, 1.0);
  }
  const Eigen::Vector2d d = p - g.a;
  const double across = std::abs(d.x() * g.ab.y() - d.y() * g.ab.x()) / g.length;
  const double inside = std::min(along, 1.0 - along) * g.length;  // pixels from the nearer end
  return std::clamp(g.half + 0.5 - across, 0.0, 1.0) * std::clamp(inside + 0.5, 0.0, 1.0);
}

// Widens the layer's written span of row y to [xs, xe].
void trackSpan(LineLayer& layer, int y, int xs, int xe) {
  int& begin = layer.span_begin[static_cast<std::size_t>(y)];
  int& end = layer.span_end[static_cast<std::size_t>(y)];
  begin = std::min(begin, xs);
  end = std::max(end, xe + 1);
}

// Draws one thick anti-aliased segment with depths za, zb at its ends.
// Round caps join a polyline's pieces without gaps and make dots; butt caps
// end a dash where the paint ends. Returns the pixels written.
std::size_t drawSegment(Eigen::Vector2d a, Eigen::Vector2d b, double za, double zb,
                        const LineStyle& style, bool round_caps, LineLayer& layer) {
  const int W = layer.alpha.cols;
  const int H = layer.alpha.rows;
  const double half = 0.5 * style.width_px;
  const double pad = half + 1.0;
  if (!clipScreenSegment(a, b, za, zb, pad, W, H)) return 0;
  const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - pad)));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - pad)));
  const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + pad)));
  const int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + pad)));
  if (x1 < x0 || y1 < y0) return 0;
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const ScreenSegment segment{a, ab, length2, std::sqrt(length2), half};
  std::size_t written = 0;
  const bool spans = layer.span_begin.size() == static_cast<std::size_t>(H) &&
                     layer.span_end.size() == static_cast<std::size_t>(H);
  for (int y = y0; y <= y1; ++y) {
    int xs = 0;
    int xe = 0;
    if (!rowSpan(a, ab, y, pad, x0, x1, xs, xe)) continue;
    if (spans) trackSpan(layer, y, xs, xe);
    float* alpha = layer.alpha.ptr<float>(y);
    float* depth = layer.depth.ptr<float>(y);
    cv::Vec3b* colour = layer.colour.ptr<cv::Vec3b>(y);
    for (int x = xs; x <= xe; ++x) {
      const Eigen::Vector2d p(x, y);
      const double along = length2 > 0.0 ? (p - a).dot(ab) / length2 : 0.0;
      const double t = std::clamp(along, 0.0, 1.0);
      const float cover =
          static_cast<float>(coverage(segment, p, along, t, round_caps)) * style.opacity;
      if (cover <= alpha[x]) continue;
      alpha[x] = cover;
      depth[x] = static_cast<float>(1.0 / ((1.0 - t) / za + t / zb));
      colour[x] = style.colour;
      ++written;
    }
  }
  layer.bounds |= cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  return written;
}

// A piece of a polyline in C with its arc length (m along the 3D line,
// before clipping) at each end.
struct Piece3 {
  Eigen::Vector3d p0, p1;
  double s0 = 0.0, s1 = 0.0;

  Eigen::Vector3d at(double s) const {
    const double t = s1 > s0 ? (s - s0) / (s1 - s0) : 0.0;
    return p0 + t * (p1 - p0);
  }
};

// Clips a piece to the near plane z = near_m; false when it lies behind.
bool clipToNearPlane(Piece3& piece, double near_m, LineStats& stats) {
  Eigen::Vector3d& p0 = piece.p0;
  Eigen::Vector3d& p1 = piece.p1;
  if (p0.z() < near_m && p1.z() < near_m) {
    ++stats.segments_clipped;
    return false;
  }
  if (p0.z() >= near_m && p1.z() >= near_m) return true;
  const double length = piece.s1 - piece.s0;
  const double t = (near_m - p0.z()) / (p1.z() - p0.z());
  const Eigen::Vector3d cut = p0 + t * (p1 - p0);
  if (p0.z() < near_m) {
    p0 = cut;
    piece.s0 += t * length;
  } else {
    p1 = cut;
    piece.s1 = piece.s0 + t * length;
  }
  ++stats.segments_clipped;
  return true;
}

// Draws the straight 3D segment a-b as the camera sees it. Through a
// distorted lens a straight line bends: the segment is split until each
// part's projected midpoint lies within 0.25 px of its chord.
void drawProjected(const CameraModel& camera, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const LineStyle& style, bool round_caps, double min_depth, LineLayer& layer,
                   LineStats& stats, int depth_left = 8) {
  const auto pa = camera.project(a, min_depth);
  const auto pb = camera.project(b, min_depth);
  if (!pa || !pb) return;
  if (!camera.distortion().isZero() && depth_left > 0 && (*pa - *pb).squaredNorm() > 4.0) {
    const Eigen::Vector3d m = 0.5 * (a + b);
    const auto pm = camera.project(m, min_depth);
    if (pm && (*pm - 0.5 * (*pa + *pb)).squaredNorm() > 0.25 * 0.25) {
      drawProjected(camera, a, m, style, true, min_depth, layer, stats, depth_left - 1);
      drawProjected(camera, m, b, style, round_caps, min_depth, layer, stats, depth_left - 1);
      return;
    }
  }
  stats.pixels += drawSegment(*pa, *pb, a.z(), b.z(), style, round_caps, layer);
  ++stats.segments_drawn;
}

// Draws one clipped piece in its style's pattern: solid, dashes every
// dash + gap metres, or dots every dash metres (measured along the line).
void drawPattern(const CameraModel& camera, const Piece3& piece, const LineStyle& style,
                 double near_m, LineLayer& layer, LineStats& stats) {
  const bool round_caps = style.pattern != LinePattern::kDashed;
  const auto draw = [&](double from, double to) {
    drawProjected(camera, piece.at(from), piece.at(to), style, round_caps, 0.5 * near_m, layer,
                  stats);
  };
  switch (style.pattern) {
    case LinePattern::kSolid:
      draw(piece.s0, piece.s1);
      break;
    case LinePattern::kDashed: {
      const double period = style.dash_m + style.gap_m;
      for (double start = std::floor(piece.s0 / period) * period; start < piece.s1;
           start += period) {
        const double from = std::max(start, piece.s0);
        const double to = std::min(start + style.dash_m, piece.s1);
        if (to > from) draw(from, to);
      }
      break;
    }
    case LinePattern::kDotted: {
      const double spacing = std::max(1e-3, static_cast<double>(style.dash_m));
      for (double at = std::ceil(piece.s0 / spacing) * spacing; at <= piece.s1; at += spacing) {
        draw(at, at);
      }
      break;
    }
  }
}

// Starts span tracking on a cleared layer of the camera's size. (Pixels
// written by hand since the clear leave the spans off, and `bounds` is used
// instead.)
void prepareLayer(const CameraModel& camera, LineLayer& layer) {
  if (layer.alpha.cols != camera.width() || layer.alpha.rows != camera.height()) {
    layer.clear(camera.width(), camera.height());
  }
  if (layer.bounds.area() == 0 && layer.span_begin.empty()) {
    layer.span_begin.assign(static_cast<std::size_t>(camera.height()), camera.width());
    layer.span_end.assign(static_cast<std::size_t>(camera.height()), 0);
  }
}

}  // namespace

void LineLayer::clear(int width, int height) {
  const bool tracked = span_begin.size() == static_cast<std::size_t>(alpha.rows) &&
                       span_end.size() == static_cast<std::size_t>(alpha.rows);
  if (alpha.cols != width || alpha.rows != height) {
    colour.create(height, width, CV_8UC3);
    alpha.create(height, width, CV_32FC1);
    depth.create(height, width, CV_32FC1);
    alpha.setTo(0);
    depth.setTo(kInf);
  } else if (tracked) {
    // Only the spans written: a few lines touch far fewer pixels than their box.
    for (int y = bounds.y; y < bounds.y + bounds.height; ++y) {
      const int b = span_begin[static_cast<std::size_t>(y)];
      const int e = span_end[static_cast<std::size_t>(y)];
      if (b >= e) continue;
      std::fill(alpha.ptr<float>(y) + b, alpha.ptr<float>(y) + e, 0.0f);
      std::fill(depth.ptr<float>(y) + b, depth.ptr<float>(y) + e, kInf);
    }
  } else if (bounds.area() > 0) {
    alpha(bounds).setTo(0);
    depth(bounds).setTo(kInf);
  }
  span_begin.clear();  // drawLines() starts tracking again (the capacity stays)
  span_end.clear();
  bounds = cv::Rect();
}

void validate(const LineStyle& style) {
  constexpr float kMinLength = 0.01f;  // m
  const bool dashed = style.pattern == LinePattern::kDashed;
  const bool dotted = style.pattern == LinePattern::kDotted;
  if (!(style.width_px > 0.0f && style.width_px <= 100.0f) ||
      !(style.opacity >= 0.0f && style.opacity <= 1.0f) ||
      ((dashed || dotted) && !(style.dash_m >= kMinLength && std::isfinite(style.dash_m))) ||
      (dashed && !(style.gap_m >= kMinLength && std::isfinite(style.gap_m)))) {
    throw std::invalid_argument(
        "LineStyle: width_px in (0, 100], opacity in [0, 1], dash and gap lengths >= 0.01 m");
  }
}

LineStats drawLines(const CameraModel& camera, const Eigen::Isometry3d& camera_T_frame,
                    const std::vector<Polyline3>& lines, LineLayer& layer, double near_m) {
  for (const Polyline3& line : lines) validate(line.style);
  LineStats stats;
  prepareLayer(camera, layer);
  for (const Polyline3& line : lines) {
    double s = 0.0;  // metres along the 3D line, before clipping
    for (std::size_t i = 1; i < line.points.size(); ++i) {
      Piece3 piece{camera_T_frame * line.points[i - 1], camera_T_frame * line.points[i], s, s};
      if (!piece.p0.allFinite() || !piece.p1.allFinite()) {
        ++stats.segments_invalid;
        continue;
      }
      piece.s1 = s + (piece.p1 - piece.p0).norm();
      s = piece.s1;
      if (clipToNearPlane(piece, near_m, stats)) {
        drawPattern(camera, piece, line.style, near_m, layer, stats);
      }
    }
  }
  return stats;
}

}  // namespace spir
