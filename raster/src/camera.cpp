#include "spir/raster/camera.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace spir {
namespace {

bool allFinite(std::initializer_list<double> values) {
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

CameraModel::CameraModel(int width, int height, double fx, double fy, double cx, double cy,
                         const Distortion& distortion)
    : width_(width), height_(height), fx_(fx), fy_(fy), cx_(cx), cy_(cy), distortion_(distortion) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("CameraModel: image size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  if (!allFinite({fx, fy, cx, cy, distortion.k1, distortion.k2, distortion.p1, distortion.p2,
                  distortion.k3})) {
    throw std::invalid_argument("CameraModel: intrinsics and distortion must be finite");
  }
  if (fx <= 0.0 || fy <= 0.0) {
    throw std::invalid_argument("CameraModel: focal lengths must be positive, got fx=" +
                                std::to_string(fx) + " fy=" + std::to_string(fy));
  }
  // Values that pass the checks above but make no camera (and rays Embree
  // cannot take): fields of view outside about (0.01, 179.9) degrees, a
  // principal point far outside the image, an absurd size or distortion.
  if (width > kMaxCameraSize || height > kMaxCameraSize) {
    throw std::invalid_argument("CameraModel: image size beyond " +
                                std::to_string(kMaxCameraSize) + " px, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  const double size = std::max(width, height);
  const auto sane_focal = [size](double f) {
    return f >= kMinFocalPerPixel * size && f <= kMaxFocalPerPixel * size;
  };
  if (!sane_focal(fx) || !sane_focal(fy)) {
    throw std::invalid_argument(
        "CameraModel: focal lengths must lie within [0.001, 10000] x the image size, got fx=" +
        std::to_string(fx) + " fy=" + std::to_string(fy) + " for " + std::to_string(width) + "x" +
        std::to_string(height));
  }
  if (std::abs(cx - 0.5 * width) > kMaxPrincipalOffset * width ||
      std::abs(cy - 0.5 * height) > kMaxPrincipalOffset * height) {
    throw std::invalid_argument(
        "CameraModel: the principal point must lie within 100 image sizes of the centre, got "
        "cx=" + std::to_string(cx) + " cy=" + std::to_string(cy));
  }
  for (double k : {distortion.k1, distortion.k2, distortion.p1, distortion.p2, distortion.k3}) {
    if (std::abs(k) > kMaxDistortion) {
      throw std::invalid_argument("CameraModel: distortion coefficients must lie within +-1e4");
    }
  }
}

CameraModel CameraModel::fromVerticalFov(int width, int height, double vertical_fov) {
  if (!(vertical_fov > 0.0 && vertical_fov < M_PI)) {
    throw std::invalid_argument("CameraModel: vertical field of view must be in (0, pi) rad");
  }
  const double f = 0.5 * height / std::tan(0.5 * vertical_fov);
  return CameraModel(width, height, f, f, 0.5 * (width - 1), 0.5 * (height - 1));
}

Eigen::Matrix3d CameraModel::K() const {
  Eigen::Matrix3d k;
  k << fx_, 0.0, cx_, 0.0, fy_, cy_, 0.0, 0.0, 1.0;
  return k;
}

double CameraModel::verticalFov() const {
  return 2.0 * std::atan(height_ / (2.0 * fy_));
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& n) const {
  const Distortion& d = distortion_;
  const double x = n.x();
  const double y = n.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x),
          y * radial + d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y};
}

Eigen::Vector2d CameraModel::undistort(const Eigen::Vector2d& distorted) const {
  if (distortion_.isZero()) return distorted;
  const Distortion& d = distortion_;
  Eigen::Vector2d n = distorted;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector2d residual = distort(n) - distorted;
    if (residual.squaredNorm() < 1e-24) break;
    // Jacobian of distort() at n.
    const double x = n.x();
    const double y = n.y();
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double dradial_dr2 = d.k1 + r2 * (2.0 * d.k2 + 3.0 * r2 * d.k3);
    Eigen::Matrix2d j;
    j(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
    j(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    j(1, 0) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
    j(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
    n -= j.partialPivLu().solve(residual);
  }
  return n;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& point_C,
                                                    double min_depth) const {
  if (!(point_C.z() > min_depth)) return std::nullopt;
  const Eigen::Vector2d distorted = distort(point_C.head<2>() / point_C.z());
  return Eigen::Vector2d(fx_ * distorted.x() + cx_, fy_ * distorted.y() + cy_);
}

BoxProjection CameraModel::projectBox(const Eigen::AlignedBox3d& box,
                                      const Eigen::Isometry3d& camera_T_box,
                                      double min_depth) const {
  BoxProjection result;
  for (int i = 0; i < 8; ++i) {
    const auto corner = static_cast<Eigen::AlignedBox3d::CornerType>(i);
    if (const auto pixel = project(camera_T_box * box.corner(corner), min_depth)) {
      ++result.in_front;
      result.pixels.extend(*pixel);
    }
  }
  return result;
}

Eigen::Vector3d CameraModel::unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - cx_) / fx_, (pixel.y() - cy_) / fy_);
  const Eigen::Vector2d n = undistort(distorted);
  return Eigen::Vector3d(n.x(), n.y(), 1.0).normalized();
}

bool CameraModel::contains(const Eigen::Vector2d& pixel, double margin) const {
  return pixel.x() >= -0.5 + margin && pixel.y() >= -0.5 + margin &&
         pixel.x() <= width_ - 0.5 - margin && pixel.y() <= height_ - 0.5 - margin;
}

CameraModel CameraModel::cropped(const PixelRect& crop, int out_width, int out_height) const {
  if (!(crop.width > 0.0 && crop.height > 0.0) || out_width <= 0 || out_height <= 0) {
    throw std::invalid_argument("CameraModel::cropped: crop and output size must be positive");
  }
  // Continuous edge coordinates e = u + 0.5 map as e' = (e - (crop.x + 0.5)) * scale.
  const double sx = out_width / crop.width;
  const double sy = out_height / crop.height;
  return CameraModel(out_width, out_height, fx_ * sx, fy_ * sy, (cx_ - crop.x) * sx - 0.5,
                     (cy_ - crop.y) * sy - 0.5, distortion_);
}

}  // namespace spir
