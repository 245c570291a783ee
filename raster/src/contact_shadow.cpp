#include "spir/raster/contact_shadow.h"

#include "spir/util/parallel.h"

#include <tbb/blocked_range.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

namespace spir {

namespace {

constexpr float kLeast = 1.0f / 512.0f;  // darkening below half a level is skipped
constexpr int kBlock = 8;                // pixels a side of a block culled at once

// The ray through pixel (x, y), in R.
Eigen::Vector3d pixelRay(const CameraModel& camera, const Eigen::Matrix3d& rotation, int x, int y) {
  if (!camera.distortion().isZero()) return rotation * camera.unproject(Eigen::Vector2d(x, y));
  return rotation *
         Eigen::Vector3d((x - camera.cx()) / camera.fx(), (y - camera.cy()) / camera.fy(), 1.0);
}

// 1 inside the footprint and out to two thirds of the margin, 0 at its
// edge, smooth in between.
float fade(double outside, double reach) {
  const double t = std::clamp((outside - reach * 2.0 / 3.0) / (reach / 3.0), 0.0, 1.0);
  return static_cast<float>(1.0 - t * t * (3.0 - 2.0 * t));
}

}  // namespace

ContactShadow::ContactShadow(const RayCaster& caster, const ContactShadowSettings& settings) {
  if (!(settings.cell >= 0.005 && settings.cell <= 1.0) || settings.rays < 1) {
    throw std::invalid_argument("ContactShadowSettings: cell in [0.005, 1] m and rays >= 1");
  }
  const Eigen::AlignedBox3d bounds = caster.model().bounds();
  const double reach = settings.reach > 0.0
                           ? settings.reach
                           : std::max(0.2, 0.5 * (bounds.max().z() - bounds.min().z()));
  const Eigen::AlignedBox2d footprint(bounds.min().head<2>(), bounds.max().head<2>());
  cell_ = settings.cell;
  const Eigen::Vector2d lo = footprint.min() - Eigen::Vector2d::Constant(reach);
  const int nx = static_cast<int>(std::ceil((footprint.sizes().x() + 2 * reach) / cell_)) + 1;
  const int ny = static_cast<int>(std::ceil((footprint.sizes().y() + 2 * reach) / cell_)) + 1;
  area_ = Eigen::AlignedBox2d(lo, lo + cell_ * Eigen::Vector2d(nx - 1, ny - 1));
  std::vector<Eigen::Vector3d> points;
  points.reserve(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny));
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) points.emplace_back(lo.x() + i * cell_, lo.y() + j * cell_, 0.0);
  }
  const std::vector<float> hidden = caster.skyOcclusion(points, settings.rays);
  grid_.create(ny, nx, CV_32FC1);
  for (int j = 0; j < ny; ++j) {
    float* row = grid_.ptr<float>(j);
    for (int i = 0; i < nx; ++i) {
      const std::size_t k =
          static_cast<std::size_t>(j) * static_cast<std::size_t>(nx) + static_cast<std::size_t>(i);
      const Eigen::Vector2d p = points[k].head<2>();
      const double outside = (p - p.cwiseMax(footprint.min()).cwiseMin(footprint.max())).norm();
      row[i] = hidden[k] * fade(outside, reach);
    }
  }
  // Cells that can darken a pixel by half a level, summed for block culling.
  cv::Mat shaded = grid_ >= kLeast;
  cv::integral(shaded / 255, shaded_sum_, CV_32S);
}

bool ContactShadow::mayDarken(const std::array<std::optional<Eigen::Vector2d>, 4>& corners) const {
  Eigen::AlignedBox2d cells;
  for (const auto& c : corners) {
    if (!c) return true;  // the block reaches the horizon: no quad to bound it
    cells.extend(*c);
  }
  // The cells the quad's bilinear lookups read: one more on each side.
  const int i0 = std::max(0, static_cast<int>(std::floor(cells.min().x())));
  const int j0 = std::max(0, static_cast<int>(std::floor(cells.min().y())));
  const int i1 = std::min(grid_.cols - 1, static_cast<int>(std::floor(cells.max().x())) + 1);
  const int j1 = std::min(grid_.rows - 1, static_cast<int>(std::floor(cells.max().y())) + 1);
  if (i1 < i0 || j1 < j0) return false;  // wholly off the grid
  const int sum = shaded_sum_.at<int>(j1 + 1, i1 + 1) - shaded_sum_.at<int>(j0, i1 + 1) -
                  shaded_sum_.at<int>(j1 + 1, i0) + shaded_sum_.at<int>(j0, i0);
  return sum > 0;
}

float ContactShadow::hiddenAt(double x, double y) const {
  if (grid_.empty()) return 0.0f;
  const double u = (x - area_.min().x()) / cell_;
  const double v = (y - area_.min().y()) / cell_;
  if (!(u >= 0.0 && v >= 0.0 && u < grid_.cols - 1 && v < grid_.rows - 1)) return 0.0f;
  const int i = static_cast<int>(u);
  const int j = static_cast<int>(v);
  const float a = static_cast<float>(u - i);
  const float b = static_cast<float>(v - j);
  const float* r0 = grid_.ptr<float>(j) + i;
  const float* r1 = grid_.ptr<float>(j + 1) + i;
  return (r0[0] * (1 - a) + r0[1] * a) * (1 - b) + (r1[0] * (1 - a) + r1[1] * a) * b;
}

cv::Rect ContactShadow::screenBounds(const CameraModel& camera,
                                     const Eigen::Isometry3d& camera_T_robot) const {
  const cv::Rect image(0, 0, camera.width(), camera.height());
  Eigen::AlignedBox2d pixels;
  for (const auto corner : {Eigen::AlignedBox2d::BottomLeft, Eigen::AlignedBox2d::BottomRight,
                            Eigen::AlignedBox2d::TopLeft, Eigen::AlignedBox2d::TopRight}) {
    const Eigen::Vector2d g = area_.corner(corner);
    const auto p = camera.project(camera_T_robot * Eigen::Vector3d(g.x(), g.y(), 0.0));
    if (!p) return image;  // part of the grid behind the camera: every pixel may see it
    pixels.extend(*p);
  }
  if (!camera.distortion().isZero()) return image;  // a distorted edge may bend outwards
  const int x0 = std::max(0, static_cast<int>(std::floor(pixels.min().x())) - 1);
  const int y0 = std::max(0, static_cast<int>(std::floor(pixels.min().y())) - 1);
  const int x1 = std::min(camera.width(), static_cast<int>(std::ceil(pixels.max().x())) + 2);
  const int y1 = std::min(camera.height(), static_cast<int>(std::ceil(pixels.max().y())) + 2);
  if (x1 <= x0 || y1 <= y0) return {};
  return cv::Rect(x0, y0, x1 - x0, y1 - y0);
}

cv::Rect ContactShadow::apply(const CameraModel& camera, const Eigen::Isometry3d& robot_T_camera,
                              float strength, cv::Mat& image, const cv::Mat* cover) const {
  if (grid_.empty() || !(strength > 0.0f)) return {};
  if (image.type() != CV_8UC3 || image.cols != camera.width() || image.rows != camera.height()) {
    throw std::invalid_argument(
        "ContactShadow::apply: the image must be CV_8UC3 of the camera's size");
  }
  if (cover && (cover->type() != CV_32FC1 || cover->size() != image.size())) cover = nullptr;
  strength = std::min(strength, 1.0f);
  const Eigen::Vector3d origin = robot_T_camera.translation();
  if (!(origin.z() > 0.0)) return {};  // a camera on or under the ground sees no shadow
  const cv::Rect bounds = screenBounds(camera, robot_T_camera.inverse());
  if (bounds.empty()) return {};
  const Eigen::Matrix3d rotation = robot_T_camera.linear();
  const bool pinhole = camera.distortion().isZero();
  // The ground point a pixel's ray meets, in grid cells; empty at or above
  // the horizon.
  const auto cellAt = [&](const Eigen::Vector3d& d) -> std::optional<Eigen::Vector2d> {
    if (!(d.z() < 0.0)) return std::nullopt;
    const double t = -origin.z() / d.z();
    return Eigen::Vector2d((origin.x() + t * d.x() - area_.min().x()) / cell_,
                           (origin.y() + t * d.y() - area_.min().y()) / cell_);
  };
  const auto ray = [&](int x, int y) { return pixelRay(camera, rotation, x, y); };
  const int blocks_x = (bounds.width + kBlock - 1) / kBlock;
  const int blocks_y = (bounds.height + kBlock - 1) / kBlock;
  detail::parallelFor(tbb::blocked_range<int>(0, blocks_y, 1), [&](const tbb::blocked_range<int>&
                                                                       by) {
    for (int b = by.begin(); b < by.end(); ++b) {
      const int y0 = bounds.y + b * kBlock;
      const int y1 = std::min(y0 + kBlock, bounds.y + bounds.height);
      for (int a = 0; a < blocks_x; ++a) {
        const int x0 = bounds.x + a * kBlock;
        const int x1 = std::min(x0 + kBlock, bounds.x + bounds.width);
        // A pinhole maps the block onto a convex quad of the ground: when
        // its corners' cells hold no shadow, nor does any pixel inside.
        if (pinhole && !mayDarken({cellAt(ray(x0, y0)), cellAt(ray(x1 - 1, y0)),
                                   cellAt(ray(x0, y1 - 1)), cellAt(ray(x1 - 1, y1 - 1))})) {
          continue;
        }
        shadeBlock(camera, rotation, origin, strength, {x0, y0, x1 - x0, y1 - y0}, cover, image);
      }
    }
  });
  return bounds;
}

void ContactShadow::shadeBlock(const CameraModel& camera, const Eigen::Matrix3d& rotation,
                               const Eigen::Vector3d& origin, float strength, const cv::Rect& block,
                               const cv::Mat* cover, cv::Mat& image) const {
  const bool pinhole = camera.distortion().isZero();
  const Eigen::Vector3d step = rotation.col(0) / camera.fx();
  for (int y = block.y; y < block.y + block.height; ++y) {
    std::uint8_t* px = image.ptr<std::uint8_t>(y);
    const float* covered = cover ? cover->ptr<float>(y) : nullptr;
    Eigen::Vector3d dir = pixelRay(camera, rotation, block.x, y);
    for (int x = block.x; x < block.x + block.width; ++x, dir += step) {
      if (covered && covered[x] >= 1.0f) continue;
      const Eigen::Vector3d d = pinhole ? dir : pixelRay(camera, rotation, x, y);
      if (!(d.z() < 0.0)) continue;  // at or above the horizon
      const double t = -origin.z() / d.z();
      const float dark = strength * hiddenAt(origin.x() + t * d.x(), origin.y() + t * d.y());
      if (dark < kLeast) continue;
      const float keep = 1.0f - dark;
      std::uint8_t* p = px + 3 * x;
      for (int c = 0; c < 3; ++c) p[c] = static_cast<std::uint8_t>(p[c] * keep + 0.5f);
    }
  }
}

}  // namespace spir
