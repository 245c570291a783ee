#include "spir/engine/pose.h"

#include <cmath>

namespace spir {
namespace {

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

}  // namespace

Pose3 planarPose(double x, double y, double yaw) {
  Pose3 pose = Pose3::Identity();
  pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3d(x, y, 0.0);
  return pose;
}

Pose3 planarPose(const PlanarPose& p) {
  return planarPose(p.x, p.y, p.yaw);
}

double yawOf(const Pose3& pose) {
  const Eigen::Vector3d x_axis = pose.linear().col(0);
  return std::atan2(x_axis.y(), x_axis.x());
}

PlanarPose toPlanar(const Pose3& pose) {
  return {pose.translation().x(), pose.translation().y(), yawOf(pose)};
}

Pose3 poseFromXyzRpy(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy) {
  Pose3 pose = Pose3::Identity();
  pose.linear() = (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  pose.translation() = xyz;
  return pose;
}

Eigen::Vector3d rpyOf(const Eigen::Matrix3d& r) {
  const double pitch = std::atan2(-r(2, 0), std::hypot(r(0, 0), r(1, 0)));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  const double roll = std::atan2(r(2, 1), r(2, 2));
  return {roll, pitch, yaw};
}

Pose3 bodyToOptical() {
  Pose3 pose = Pose3::Identity();
  // Columns: the optical axes expressed in the body frame.
  pose.linear() << 0.0, 0.0, 1.0,  //
      -1.0, 0.0, 0.0,              //
      0.0, -1.0, 0.0;
  return pose;
}

double wrapAngle(double angle) {
  double a = std::remainder(angle, 2.0 * M_PI);
  if (a <= -M_PI) a += 2.0 * M_PI;
  return a;
}

Pose3 expSE3(const Twist& twist) {
  const Eigen::Vector3d rho = twist.head<3>();
  const Eigen::Vector3d phi = twist.tail<3>();
  const double theta = phi.norm();
  const Eigen::Matrix3d w = hat(phi);
  double a;  // (1 - cos t) / t^2
  double b;  // (t - sin t) / t^3
  if (theta < 1e-5) {
    const double t2 = theta * theta;
    a = 0.5 - t2 / 24.0;
    b = 1.0 / 6.0 - t2 / 120.0;
  } else {
    a = (1.0 - std::cos(theta)) / (theta * theta);
    b = (theta - std::sin(theta)) / (theta * theta * theta);
  }
  Pose3 pose = Pose3::Identity();
  pose.linear() = theta < 1e-12 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() + w)
                                : Eigen::AngleAxisd(theta, phi / theta).toRotationMatrix();
  pose.translation() = (Eigen::Matrix3d::Identity() + a * w + b * w * w) * rho;
  return pose;
}

Twist logSE3(const Pose3& pose) {
  const Eigen::AngleAxisd angle_axis(pose.linear());
  const double theta = angle_axis.angle();
  const Eigen::Vector3d phi = angle_axis.axis() * theta;
  const Eigen::Matrix3d w = hat(phi);
  double c;  // (1 - t sin t / (2 (1 - cos t))) / t^2
  if (theta < 1e-5) {
    c = 1.0 / 12.0 + theta * theta / 720.0;
  } else {
    c = (1.0 - theta * std::sin(theta) / (2.0 * (1.0 - std::cos(theta)))) / (theta * theta);
  }
  const Eigen::Matrix3d v_inverse = Eigen::Matrix3d::Identity() - 0.5 * w + c * w * w;
  Twist twist;
  twist.head<3>() = v_inverse * pose.translation();
  twist.tail<3>() = phi;
  return twist;
}

Pose3 interpolate(const Pose3& a, const Pose3& b, double alpha) {
  if (alpha == 0.0) return a;
  if (alpha == 1.0) return b;
  return a * expSE3(alpha * logSE3(a.inverse() * b));
}

PoseDefect checkPose(const Pose3& pose, double tolerance) {
  if (!pose.matrix().allFinite()) return PoseDefect::kNonFinite;
  const Eigen::Matrix4d& m = pose.matrix();
  if (m(3, 0) != 0.0 || m(3, 1) != 0.0 || m(3, 2) != 0.0 || m(3, 3) != 1.0) {
    return PoseDefect::kBadBottomRow;
  }
  const Eigen::Matrix3d r = pose.linear();
  if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > tolerance ||
      std::abs(r.determinant() - 1.0) > tolerance) {
    return PoseDefect::kNonUnitRotation;
  }
  if (pose.translation().norm() > kMaxPoseDistance) return PoseDefect::kOutOfRange;
  return PoseDefect::kNone;
}

const char* toString(PoseDefect defect) {
  switch (defect) {
    case PoseDefect::kNone:
      return "ok";
    case PoseDefect::kNonFinite:
      return "pose has a NaN or infinite value";
    case PoseDefect::kNonUnitRotation:
      return "rotation is not orthonormal with det +1";
    case PoseDefect::kOutOfRange:
      return "translation beyond 1e6 m";
    case PoseDefect::kBadBottomRow:
      return "homogeneous row is not [0 0 0 1]";
  }
  return "unknown pose defect";
}

}  // namespace spir
