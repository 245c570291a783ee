#include "spir/engine/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace spir {
namespace {

void expectPoseNear(const Pose3& a, const Pose3& b, double tolerance) {
  EXPECT_LE((a.matrix() - b.matrix()).cwiseAbs().maxCoeff(), tolerance) << "a =\n"
                                                                        << a.matrix() << "\nb =\n"
                                                                        << b.matrix();
}

TEST(Pose, PlanarPoseAndBack) {
  const Pose3 pose = planarPose(3.0, -2.0, 2.5);
  const PlanarPose p = toPlanar(pose);
  EXPECT_DOUBLE_EQ(p.x, 3.0);
  EXPECT_DOUBLE_EQ(p.y, -2.0);
  EXPECT_NEAR(p.yaw, 2.5, 1e-15);
  // Robot x axis points along the heading.
  const Eigen::Vector3d ahead = pose * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(ahead.x(), 3.0 + std::cos(2.5), 1e-15);
  EXPECT_NEAR(ahead.y(), -2.0 + std::sin(2.5), 1e-15);
}

TEST(Pose, XyzRpyRoundTrip) {
  const Eigen::Vector3d rpy(0.3, -0.4, 2.9);
  const Pose3 pose = poseFromXyzRpy({1, 2, 3}, rpy);
  EXPECT_LE((rpyOf(pose.linear()) - rpy).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(pose.translation(), Eigen::Vector3d(1, 2, 3));
  // URDF convention: a positive pitch tips the x axis down.
  const Pose3 looking_down = poseFromXyzRpy({0, 0, 0}, {0, 0.3, 0});
  EXPECT_LT((looking_down.linear() * Eigen::Vector3d::UnitX()).z(), 0.0);
}

TEST(Pose, BodyToOpticalAxes) {
  const Pose3 body_T_optical = bodyToOptical();
  // Optical z (forward) is body x, optical x (right) is body -y, optical y (down) is body -z.
  EXPECT_EQ(body_T_optical.linear() * Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX());
  EXPECT_EQ(body_T_optical.linear() * Eigen::Vector3d::UnitX(), -Eigen::Vector3d::UnitY());
  EXPECT_EQ(body_T_optical.linear() * Eigen::Vector3d::UnitY(), -Eigen::Vector3d::UnitZ());
  EXPECT_EQ(checkPose(body_T_optical), PoseDefect::kNone);
}

TEST(Pose, WrapAngle) {
  EXPECT_NEAR(wrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-M_PI), M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(7.0), 7.0 - 2 * M_PI, 1e-12);
  EXPECT_NEAR(wrapAngle(-0.25), -0.25, 1e-15);
}

TEST(Pose, ExpLogRoundTrip) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 300; ++i) {
    Twist twist;
    for (int k = 0; k < 6; ++k) twist[k] = u(rng) * 5.0;
    // Rotation angles tiny, moderate and close to pi (log answers in [0, pi]).
    const double angle = i % 3 == 0 ? 1e-7 : (i % 3 == 1 ? 1.5 + u(rng) : 3.1);
    twist.tail<3>() *= angle / twist.tail<3>().norm();
    const Twist back = logSE3(expSE3(twist));
    EXPECT_LE((back - twist).cwiseAbs().maxCoeff(), 1e-8) << "twist " << twist.transpose();
  }
}

TEST(Pose, ScrewInterpolationFollowsACircularArc) {
  // Constant speed v and turn rate w for 1 s from the origin: closed form.
  const double v = 2.0;
  const double w = 0.8;
  const Pose3 end = planarPose(v / w * std::sin(w), v / w * (1 - std::cos(w)), w);
  for (double alpha = 0.0; alpha <= 1.0; alpha += 0.125) {
    const double t = alpha;
    const Pose3 expected =
        planarPose(v / w * std::sin(w * t), v / w * (1 - std::cos(w * t)), w * t);
    expectPoseNear(interpolate(Pose3::Identity(), end, alpha), expected, 1e-12);
  }
}

TEST(Pose, InterpolationTakesTheShortWayAcrossPi) {
  const Pose3 a = planarPose(0, 0, M_PI - 0.1);
  const Pose3 b = planarPose(0, 0, -M_PI + 0.1);
  const double mid = yawOf(interpolate(a, b, 0.5));
  EXPECT_NEAR(std::abs(mid), M_PI, 1e-9);
}

TEST(Pose, CheckPoseFindsEachDefect) {
  EXPECT_EQ(checkPose(planarPose(1, 2, 3)), PoseDefect::kNone);
  Pose3 nan_pose = Pose3::Identity();
  nan_pose.translation().x() = std::nan("");
  EXPECT_EQ(checkPose(nan_pose), PoseDefect::kNonFinite);
  Pose3 inf_pose = Pose3::Identity();
  inf_pose.linear()(0, 1) = INFINITY;
  EXPECT_EQ(checkPose(inf_pose), PoseDefect::kNonFinite);
  Pose3 scaled = Pose3::Identity();
  scaled.linear() *= 1.01;
  EXPECT_EQ(checkPose(scaled), PoseDefect::kNonUnitRotation);
  Pose3 mirrored = Pose3::Identity();
  mirrored.linear()(2, 2) = -1.0;  // orthonormal but det -1
  EXPECT_EQ(checkPose(mirrored), PoseDefect::kNonUnitRotation);
  Pose3 projective(Eigen::Matrix4d::Identity());
  projective.matrix()(3, 0) = 0.5;
  EXPECT_EQ(checkPose(projective), PoseDefect::kBadBottomRow);
  EXPECT_STRNE(toString(PoseDefect::kNonFinite), toString(PoseDefect::kNone));
}

}  // namespace
}  // namespace spir
