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
                  distortion.k3, distortion.k4, distortion.k5, distortion.k6})) {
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
    throw std::invalid_argument("CameraModel: image size beyond " + std::to_string(kMaxCameraSize) +
                                " px, got " + std::to_string(width) + "x" + std::to_string(height));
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
        "cx=" +
        std::to_string(cx) + " cy=" + std::to_string(cy));
  }
  for (double k : {distortion.k1, distortion.k2, distortion.p1, distortion.p2, distortion.k3,
                   distortion.k4, distortion.k5, distortion.k6}) {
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

namespace {

Eigen::Vector2d tangential(const Distortion& d, double x, double y, double r2) {
  return {2.0 * d.p1 * x * y + d.p2 * (r2 + 2.0 * x * x),
          d.p1 * (r2 + 2.0 * y * y) + 2.0 * d.p2 * x * y};
}

double plumbBobRadial(const Distortion& d, double r2) {
  return 1.0 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
}

double rationalRadial(const Distortion& d, double r2) {
  return plumbBobRadial(d, r2) / (1.0 + r2 * (d.k4 + r2 * (d.k5 + r2 * d.k6)));
}

// theta_d(theta) of the fisheye and its derivative.
double fisheyeTheta(const Distortion& d, double theta) {
  const double t2 = theta * theta;
  return theta * (1.0 + t2 * (d.k1 + t2 * (d.k2 + t2 * (d.k3 + t2 * d.k4))));
}

double fisheyeThetaSlope(const Distortion& d, double theta) {
  const double t2 = theta * theta;
  return 1.0 + t2 * (3.0 * d.k1 + t2 * (5.0 * d.k2 + t2 * (7.0 * d.k3 + t2 * 9.0 * d.k4)));
}

Eigen::Vector2d distortFisheye(const Distortion& d, const Eigen::Vector2d& n) {
  const double r = n.norm();
  if (r < 1e-12) return n;
  return n * (fisheyeTheta(d, std::atan(r)) / r);
}

// theta for theta_d by Newton's method, within [0, pi/2).
Eigen::Vector2d undistortFisheye(const Distortion& d, const Eigen::Vector2d& distorted) {
  const double theta_d = distorted.norm();
  if (theta_d < 1e-12) return distorted;
  constexpr double kMaxTheta = M_PI / 2 - 1e-6;
  double theta = std::min(theta_d, kMaxTheta);
  for (int iteration = 0; iteration < 30; ++iteration) {
    const double residual = fisheyeTheta(d, theta) - theta_d;
    if (std::abs(residual) < 1e-14) break;
    const double slope = fisheyeThetaSlope(d, theta);
    if (!(slope > 1e-9)) break;  // past the lens's maximum: keep the best so far
    theta = std::clamp(theta - residual / slope, 0.0, kMaxTheta);
  }
  return distorted * (std::tan(theta) / theta_d);
}

// The Jacobian of the plumb-bob map at n.
Eigen::Matrix2d plumbBobJacobian(const Distortion& d, const Eigen::Vector2d& n) {
  const double x = n.x();
  const double y = n.y();
  const double r2 = x * x + y * y;
  const double radial = plumbBobRadial(d, r2);
  const double dradial_dr2 = d.k1 + r2 * (2.0 * d.k2 + 3.0 * r2 * d.k3);
  Eigen::Matrix2d j;
  j(0, 0) = radial + 2.0 * x * x * dradial_dr2 + 2.0 * d.p1 * y + 6.0 * d.p2 * x;
  j(0, 1) = 2.0 * x * y * dradial_dr2 + 2.0 * d.p1 * x + 2.0 * d.p2 * y;
  j(1, 0) = j(0, 1);
  j(1, 1) = radial + 2.0 * y * y * dradial_dr2 + 6.0 * d.p1 * y + 2.0 * d.p2 * x;
  return j;
}

}  // namespace

const char* toString(DistortionModel model) {
  switch (model) {
    case DistortionModel::kPlumbBob:
      return "plumb_bob";
    case DistortionModel::kRationalPolynomial:
      return "rational_polynomial";
    case DistortionModel::kEquidistant:
      return "equidistant";
  }
  return "unknown";
}

Distortion Distortion::plumbBob(double k1, double k2, double p1, double p2, double k3) {
  return {k1, k2, p1, p2, k3, 0.0, 0.0, 0.0, DistortionModel::kPlumbBob};
}

Distortion Distortion::rationalPolynomial(double k1, double k2, double p1, double p2, double k3,
                                          double k4, double k5, double k6) {
  return {k1, k2, p1, p2, k3, k4, k5, k6, DistortionModel::kRationalPolynomial};
}

Distortion Distortion::equidistant(double k1, double k2, double k3, double k4) {
  return {k1, k2, 0.0, 0.0, k3, k4, 0.0, 0.0, DistortionModel::kEquidistant};
}

Eigen::Vector2d CameraModel::distort(const Eigen::Vector2d& n) const {
  const Distortion& d = distortion_;
  if (d.model == DistortionModel::kEquidistant) return distortFisheye(d, n);
  const double r2 = n.squaredNorm();
  const double radial = d.model == DistortionModel::kRationalPolynomial ? rationalRadial(d, r2)
                                                                        : plumbBobRadial(d, r2);
  return n * radial + tangential(d, n.x(), n.y(), r2);
}

Eigen::Vector2d CameraModel::undistort(const Eigen::Vector2d& distorted) const {
  if (distortion_.isZero()) return distorted;
  if (distortion_.model == DistortionModel::kEquidistant) {
    return undistortFisheye(distortion_, distorted);
  }
  Eigen::Vector2d n = distorted;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Eigen::Vector2d residual = distort(n) - distorted;
    if (residual.squaredNorm() < 1e-24) break;
    Eigen::Matrix2d j;
    if (distortion_.model == DistortionModel::kPlumbBob) {
      j = plumbBobJacobian(distortion_, n);
    } else {  // central differences: the rational map is smooth where it is used
      constexpr double h = 1e-7;
      for (int c = 0; c < 2; ++c) {
        Eigen::Vector2d step = Eigen::Vector2d::Zero();
        step[c] = h;
        j.col(c) = (distort(n + step) - distort(n - step)) / (2.0 * h);
      }
    }
    n -= j.partialPivLu().solve(residual);
  }
  return n;
}

std::optional<Eigen::Vector2d> CameraModel::project(const Eigen::Vector3d& point_C,
                                                    double min_depth) const {
  if (!(point_C.z() > min_depth)) return std::nullopt;
  const Eigen::Vector2d distorted = distort(point_C.head<2>() / point_C.z());
  // A rational model's denominator can vanish far off axis: no pixel there.
  if (!distorted.allFinite()) return std::nullopt;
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
  if (distortion_.isZero() || result.in_front < 8) return result;
  // A distorted image of a straight edge bends: its extreme may lie between
  // the corners. 15 points an edge bound it to well under a pixel.
  constexpr int kSteps = 16;
  for (int a = 0; a < 8; ++a) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      if (a & bit) continue;  // each edge once: from the corner without the bit
      const Eigen::Vector3d p = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(a));
      const Eigen::Vector3d q = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(a | bit));
      for (int k = 1; k < kSteps; ++k) {
        const Eigen::Vector3d point = p + (q - p) * (static_cast<double>(k) / kSteps);
        if (const auto pixel = project(camera_T_box * point, min_depth))
          result.pixels.extend(*pixel);
      }
    }
  }
  return result;
}

Eigen::Vector3d CameraModel::unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - cx_) / fx_, (pixel.y() - cy_) / fy_);
  const Eigen::Vector2d n = undistort(distorted);
  // Where the inverse does not exist (coefficients no lens has), the
  // undistorted ray: always a finite direction.
  if (!n.allFinite()) return Eigen::Vector3d(distorted.x(), distorted.y(), 1.0).normalized();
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
