#pragma once
// Pinhole camera with lens distortion as ROS camera_info names it:
// "plumb_bob" and "rational_polynomial" (OpenCV's cv::projectPoints with 5
// and 8 coefficients) and "equidistant" (fisheye, OpenCV's cv::fisheye).
//
// Conventions (see docs/spec.md §2):
//  * Camera frame C: x right, y down, z forward (OpenCV optical frame), metres.
//  * Pixels: (0, 0) is the *centre* of the top-left pixel; the image spans
//    [-0.5, width - 0.5] x [-0.5, height - 0.5] in continuous coordinates.
//  * Distortion acts on normalised coordinates (x/z, y/z) before K, exactly as
//    cv::projectPoints does, so a crop or a scale of the image only changes K.
//
// CameraModel is an immutable value type: copy it freely and share it between
// threads; every member function is const and thread-safe.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <optional>

namespace spir {

/// The lens models, by their camera_info names. On normalised coordinates
/// (a, b) = (x/z, y/z), r^2 = a^2 + b^2:
///  * kPlumbBob (Brown-Conrady): radial 1 + k1 r^2 + k2 r^4 + k3 r^6, and the
///    tangential terms p1, p2;
///  * kRationalPolynomial: radial (1 + k1 r^2 + k2 r^4 + k3 r^6) /
///    (1 + k4 r^2 + k5 r^4 + k6 r^6), the same tangential terms;
///  * kEquidistant (fisheye): theta = atan(r), theta_d = theta (1 + k1 theta^2
///    + k2 theta^4 + k3 theta^6 + k4 theta^8), (a, b) scaled by theta_d / r;
///    k5, k6, p1, p2 unused. Never the identity, even with every k zero.
enum class DistortionModel { kPlumbBob, kRationalPolynomial, kEquidistant };

/// camera_info's name of a model: "plumb_bob", "rational_polynomial",
/// "equidistant".
const char* toString(DistortionModel model);

/// Distortion coefficients by name (OpenCV's order is k1 k2 p1 p2 k3 k4 k5 k6
/// for the first two models, k1 k2 k3 k4 for the fisheye).
struct Distortion {
  double k1 = 0.0;
  double k2 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  double k3 = 0.0;
  double k4 = 0.0;
  double k5 = 0.0;
  double k6 = 0.0;
  DistortionModel model = DistortionModel::kPlumbBob;

  /// True when distortion is the identity map: a plumb-bob or rational model
  /// with every coefficient zero.
  bool isZero() const {
    return model != DistortionModel::kEquidistant && k1 == 0.0 && k2 == 0.0 && p1 == 0.0 &&
           p2 == 0.0 && k3 == 0.0 && k4 == 0.0 && k5 == 0.0 && k6 == 0.0;
  }
  friend bool operator==(const Distortion&, const Distortion&) = default;

  static Distortion plumbBob(double k1, double k2, double p1, double p2, double k3 = 0.0);
  static Distortion rationalPolynomial(double k1, double k2, double p1, double p2, double k3,
                                       double k4, double k5, double k6);
  static Distortion equidistant(double k1, double k2, double k3, double k4);
};

/// Axis-aligned rectangle in continuous pixel coordinates: x, y is the outer
/// top-left corner (so the full image of a W x H camera is {-0.5, -0.5, W, H}).
struct PixelRect {
  double x = 0.0;
  double y = 0.0;
  double width = 0.0;
  double height = 0.0;

  friend bool operator==(const PixelRect&, const PixelRect&) = default;
};

/// Bounds a CameraModel's values must keep (beyond positive and finite).
inline constexpr int kMaxCameraSize = 32768;          ///< px, each side
inline constexpr double kMinFocalPerPixel = 1e-3;     ///< f / max(width, height)
inline constexpr double kMaxFocalPerPixel = 1e4;      ///< f / max(width, height)
inline constexpr double kMaxPrincipalOffset = 100.0;  ///< |c - size / 2| / size
inline constexpr double kMaxDistortion = 1e4;         ///< |coefficient|

/// The eight corners of a box seen through a camera (CameraModel::projectBox).
struct BoxProjection {
  int in_front = 0;            ///< corners in front of the camera, of 8
  Eigen::AlignedBox2d pixels;  ///< bounds of those corners' pixels; empty when none

  bool allInFront() const { return in_front == 8; }
  bool anyInFront() const { return in_front > 0; }
};

class CameraModel {
 public:
  /// Intrinsics in pixels for an image of width x height pixels.
  /// Throws std::invalid_argument when a size or focal length is not positive,
  /// any value is not finite, or a value lies outside the bounds above (a
  /// focal length of 1e-20 or a principal point at 1e30 makes no camera).
  CameraModel(int width, int height, double fx, double fy, double cx, double cy,
              const Distortion& distortion = {});

  /// Undistorted camera with square pixels, principal point at the image
  /// centre and the given vertical field of view (radians, in (0, pi)).
  static CameraModel fromVerticalFov(int width, int height, double vertical_fov);

  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  const Distortion& distortion() const { return distortion_; }
  Eigen::Matrix3d K() const;

  /// Vertical field of view theta0 = 2 atan(H / (2 fy)), radians (docs/spec.md §5).
  double verticalFov() const;

  /// Projects a point given in C to pixels. Empty when the point is not in
  /// front of the camera (z <= min_depth, metres). The pixel may lie outside
  /// the image; use contains() to test.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& point_C,
                                         double min_depth = 1e-6) const;

  /// Projects the eight corners of `box` (given in a frame B, metres) placed
  /// in C by camera_T_box; a corner counts as in front when its depth
  /// exceeds min_depth. With distortion, points along the twelve edges are
  /// projected too (the edges bend outwards), so the bounds are tight to a
  /// fraction of a pixel for a box in front of the camera.
  BoxProjection projectBox(const Eigen::AlignedBox3d& box, const Eigen::Isometry3d& camera_T_box,
                           double min_depth = 1e-6) const;

  /// The unit-length ray direction in C through a pixel (inverse of project).
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;

  /// Normalised coordinates (x/z, y/z) to distorted normalised coordinates.
  Eigen::Vector2d distort(const Eigen::Vector2d& normalised) const;
  /// Inverse of distort(), by Newton iteration (exact for no distortion).
  /// For the fisheye, distorted radii beyond the lens's reach (theta_d past
  /// its maximum below 90 degrees) come back at that maximum.
  Eigen::Vector2d undistort(const Eigen::Vector2d& distorted) const;

  /// True when the pixel lies within the image, shrunk by margin pixels.
  bool contains(const Eigen::Vector2d& pixel, double margin = 0.0) const;

  /// The camera that sees the crop `crop` of this camera's image resampled to
  /// out_width x out_height: focal lengths scaled, principal point shifted,
  /// distortion unchanged. Throws std::invalid_argument for an empty crop.
  CameraModel cropped(const PixelRect& crop, int out_width, int out_height) const;

  friend bool operator==(const CameraModel&, const CameraModel&) = default;

 private:
  int width_;
  int height_;
  double fx_;
  double fy_;
  double cx_;
  double cy_;
  Distortion distortion_;
};

}  // namespace spir
