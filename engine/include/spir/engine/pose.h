#pragma once
// Rigid poses, SE(3), on Eigen (docs/spec.md §2).
//
// A pose is named by the frames it maps between: `world_T_robot` maps
// coordinates in the robot frame R to the world frame W, so
// `world_T_camera = world_T_robot * robot_T_camera` reads right and a wrong
// composition reads wrong. Translations are in metres, angles in radians.
// Frames: W right-handed z up; R (REP 103) origin at the rear-axle centre on the
// ground, x forward, y left, z up; C (OpenCV) x right, y down, z forward.
//
// Everything here is a pure function of its arguments and thread-safe.

#include <Eigen/Geometry>

namespace spir {

using Pose3 = Eigen::Isometry3d;
using Twist = Eigen::Matrix<double, 6, 1>;  ///< [rho (m); phi (rad)], se(3) coordinates

/// The planar part of a pose: position in the ground plane and heading.
struct PlanarPose {
  double x = 0.0;    ///< metres
  double y = 0.0;    ///< metres
  double yaw = 0.0;  ///< radians, counter-clockwise about z, in (-pi, pi]
};

/// A planar pose (z = roll = pitch = 0).
Pose3 planarPose(double x, double y, double yaw);
Pose3 planarPose(const PlanarPose& p);
/// Position and heading of a pose; the heading is the yaw of its x axis.
PlanarPose toPlanar(const Pose3& pose);
/// Heading (yaw) of the pose's x axis projected on the ground, radians.
double yawOf(const Pose3& pose);

/// Pose from a translation and URDF-style fixed-axis roll, pitch, yaw
/// (R = Rz(yaw) * Ry(pitch) * Rx(roll)).
Pose3 poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy);
/// The (roll, pitch, yaw) of a rotation, inverse of poseFromXyzRpy's convention.
Eigen::Vector3d rpyOf(const Eigen::Matrix3d& rotation);

/// Rotation that takes a ROS body-style camera frame (x forward, y left, z up)
/// to the OpenCV optical frame C (x right, y down, z forward):
/// `body_T_optical`.
Pose3 bodyToOptical();

/// Wraps an angle to (-pi, pi].
double wrapAngle(double angle);

/// SE(3) exponential and logarithm (closed form, small-angle safe).
Pose3 expSE3(const Twist& twist);
Twist logSE3(const Pose3& pose);

/// Constant-twist (screw) interpolation: a * exp(alpha * log(a^-1 * b)).
/// alpha = 0 gives a, alpha = 1 gives b. A planar drive at constant speed and
/// turn rate is reproduced exactly (a circular arc, not its chord), and yaw
/// takes the short way round (179 deg to -179 deg passes through 180 deg).
Pose3 interpolate(const Pose3& a, const Pose3& b, double alpha);

/// What is wrong with a pose that came from outside, if anything.
enum class PoseDefect {
  kNone,
  kNonFinite,        ///< a NaN or infinity in the rotation or translation
  kNonUnitRotation,  ///< rotation not orthonormal with determinant +1
  kBadBottomRow,     ///< homogeneous row not [0 0 0 1]
  kOutOfRange,       ///< translation farther than kMaxPoseDistance from the origin
};

/// m: poses farther from their frame's origin are refused as data (1e308 is
/// finite, and poisons every metric and ray it reaches).
inline constexpr double kMaxPoseDistance = 1e6;
/// Checks finiteness, orthonormality (|R^T R - I| and |det R - 1| within
/// tol) and the translation's range.
PoseDefect checkPose(const Pose3& pose, double tolerance = 1e-6);
const char* toString(PoseDefect defect);

}  // namespace spir
