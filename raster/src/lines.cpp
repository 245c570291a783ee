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

// Draws one thick anti-aliased segment with depths za, zb at its ends.
// Round caps join a polyline's pieces without gaps and make dots; butt caps
// end a dash where the paint ends.
std::size_t drawSegment(Eigen::Vector2d a, Eigen::Vector2d b, double za, double zb,
                        const LineStyle& style, bool round_caps, LineLayer& layer) {
  const int W = layer.alpha.cols;
  const int H = layer.alpha.rows;
  const double half = 0.5 * style.width_px;
  const double pad = half + 1.0;
  double t0 = 0.0;
  double t1 = 1.0;
  if (!clipToBox(a, b, -pad, -pad, W - 1 + pad, H - 1 + pad, t0, t1)) return 0;
  // Depth along the screen segment is perspective-correct in 1/z.
  const auto depthAt = [&](double t) { return 1.0 / ((1.0 - t) / za + t / zb); };
  std::tie(a, b, za, zb) =
      std::make_tuple(Eigen::Vector2d(a + t0 * (b - a)), Eigen::Vector2d(a + t1 * (b - a)),
                      depthAt(t0), depthAt(t1));

  const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x(), b.x()) - pad)));
  const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y(), b.y()) - pad)));
  const int x1 = std::min(W - 1, static_cast<int>(std::ceil(std::max(a.x(), b.x()) + pad)));
  const int y1 = std::min(H - 1, static_cast<int>(std::ceil(std::max(a.y(), b.y()) + pad)));
  if (x1 < x0 || y1 < y0) return 0;
  const Eigen::Vector2d ab = b - a;
  const double length2 = ab.squaredNorm();
  const double length = std::sqrt(length2);
  std::size_t written = 0;
  const bool spans = layer.span_begin.size() == static_cast<std::size_t>(H) &&
                     layer.span_end.size() == static_cast<std::size_t>(H);
  for (int y = y0; y <= y1; ++y) {
    // Only the columns within `pad` of the part of the segment that lies
    // within `pad` rows of this one can be covered: a long diagonal visits a
    // band along itself, not its whole bounding box.
    int xs = x0;
    int xe = x1;
    if (ab.y() != 0.0) {
      double ta = (y - pad - a.y()) / ab.y();
      double tb = (y + pad - a.y()) / ab.y();
      if (ta > tb) std::swap(ta, tb);
      ta = std::max(ta, 0.0);
      tb = std::min(tb, 1.0);
      if (ta > tb) continue;
      const double xa = a.x() + ta * ab.x();
      const double xb = a.x() + tb * ab.x();
      xs = std::max(x0, static_cast<int>(std::floor(std::min(xa, xb) - pad)));
      xe = std::min(x1, static_cast<int>(std::ceil(std::max(xa, xb) + pad)));
      if (xs > xe) continue;
    }
    if (spans) {
      layer.span_begin[static_cast<std::size_t>(y)] =
          std::min(layer.span_begin[static_cast<std::size_t>(y)], xs);
      layer.span_end[static_cast<std::size_t>(y)] =
          std::max(layer.span_end[static_cast<std::size_t>(y)], xe + 1);
    }
    float* alpha = layer.alpha.ptr<float>(y);
    float* depth = layer.depth.ptr<float>(y);
    cv::Vec3b* colour = layer.colour.ptr<cv::Vec3b>(y);
    for (int x = xs; x <= xe; ++x) {
      const Eigen::Vector2d p(x, y);
      const double along = length2 > 0.0 ? (p - a).dot(ab) / length2 : 0.0;
      const double t = std::clamp(along, 0.0, 1.0);
      double cover;
      if (round_caps || length2 == 0.0) {
        // Box-filtered coverage of a pixel by the thick line, round ends.
        cover = std::clamp(half + 0.5 - (p - (a + t * ab)).norm(), 0.0, 1.0);
      } else {
        const double across = std::abs((p - a).x() * ab.y() - (p - a).y() * ab.x()) / length;
        const double inside = std::min(along, 1.0 - along) * length;  // pixels from the nearer end
        cover = std::clamp(half + 0.5 - across, 0.0, 1.0) * std::clamp(inside + 0.5, 0.0, 1.0);
      }
      const float coverage = static_cast<float>(cover) * style.opacity;
      if (coverage <= alpha[x]) continue;
      alpha[x] = coverage;
      depth[x] = static_cast<float>(1.0 / ((1.0 - t) / za + t / zb));
      colour[x] = style.colour;
      ++written;
    }
  }
  layer.bounds |= cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  return written;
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
  if (layer.alpha.cols != camera.width() || layer.alpha.rows != camera.height()) {
    layer.clear(camera.width(), camera.height());
  }
  if (layer.bounds.area() == 0 && layer.span_begin.empty()) {
    // A cleared layer: track the spans from here. (Pixels written by hand
    // since the clear leave the spans off, and `bounds` is used instead.)
    layer.span_begin.assign(static_cast<std::size_t>(camera.height()), camera.width());
    layer.span_end.assign(static_cast<std::size_t>(camera.height()), 0);
  }
  for (const Polyline3& line : lines) {
    const LineStyle& style = line.style;
    double s = 0.0;  // metres along the 3D line, before clipping
    for (std::size_t i = 1; i < line.points.size(); ++i) {
      Eigen::Vector3d p0 = camera_T_frame * line.points[i - 1];
      Eigen::Vector3d p1 = camera_T_frame * line.points[i];
      const double length = (p1 - p0).norm();
      if (!p0.allFinite() || !p1.allFinite()) {
        ++stats.segments_invalid;
        continue;
      }
      double s0 = s;
      double s1 = s + length;
      s = s1;
      // Near-plane clipping in 3D.
      if (p0.z() < near_m && p1.z() < near_m) {
        ++stats.segments_clipped;
        continue;
      }
      if (p0.z() < near_m || p1.z() < near_m) {
        const double t = (near_m - p0.z()) / (p1.z() - p0.z());
        const Eigen::Vector3d cut = p0 + t * (p1 - p0);
        if (p0.z() < near_m) {
          p0 = cut;
          s0 = s0 + t * length;
        } else {
          p1 = cut;
          s1 = s0 + t * length;
        }
        ++stats.segments_clipped;
      }
      const auto pointAt = [&](double at) {
        const double t = s1 > s0 ? (at - s0) / (s1 - s0) : 0.0;
        return Eigen::Vector3d(p0 + t * (p1 - p0));
      };
      const bool round_caps = style.pattern != LinePattern::kDashed;
      const auto piece = [&](double from, double to) {
        const Eigen::Vector3d a = pointAt(from);
        const Eigen::Vector3d b = pointAt(to);
        const auto pa = camera.project(a, 0.5 * near_m);
        const auto pb = camera.project(b, 0.5 * near_m);
        if (!pa || !pb) return;
        stats.pixels += drawSegment(*pa, *pb, a.z(), b.z(), style, round_caps, layer);
        ++stats.segments_drawn;
      };
      switch (style.pattern) {
        case LinePattern::kSolid:
          piece(s0, s1);
          break;
        case LinePattern::kDashed: {
          const double period = style.dash_m + style.gap_m;
          for (double start = std::floor(s0 / period) * period; start < s1; start += period) {
            const double from = std::max(start, s0);
            const double to = std::min(start + style.dash_m, s1);
            if (to > from) piece(from, to);
          }
          break;
        }
        case LinePattern::kDotted: {
          const double spacing = std::max(1e-3, static_cast<double>(style.dash_m));
          for (double at = std::ceil(s0 / spacing) * spacing; at <= s1; at += spacing) {
            piece(at, at);
          }
          break;
        }
      }
    }
  }
  return stats;
}

}  // namespace spir
