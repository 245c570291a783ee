#include "spir/raster/contact_shadow.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

namespace spir {
namespace {

// A camera 4.5 m behind and 2.2 m above the default UGV, looking at it
// (C: x right, y down, z forward), as robot_T_camera.
Eigen::Isometry3d lookingAtTheRobot(double yaw) {
  const Eigen::Vector3d target(0.5, 0.0, 0.2);
  const Eigen::Vector3d eye =
      target + Eigen::Vector3d(-4.5 * std::cos(yaw), -4.5 * std::sin(yaw), 2.2);
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  robot_T_camera.linear() << x, z.cross(x), z;
  robot_T_camera.translation() = eye;
  return robot_T_camera;
}

// The golden image is computed here the slow way: for every pixel, the
// ground point its ray meets (CameraModel::unproject, in double), and the
// sky the model hides from that very point with 1024 occlusion rays. The
// shadow's grid (3 cm, 48 rays, bilinear) must match it within the grid's
// error where the shadow is at full strength, and leave every pixel whose
// ground point lies beyond the reach, or above the horizon, untouched.
TEST(ContactShadow, MatchesADirectOcclusionImageAndTouchesNothingElse) {
  const RayCaster caster(defaultRobotModel());
  const ContactShadow shadow(caster);
  const Eigen::AlignedBox3d bounds = caster.model().bounds();
  const Eigen::AlignedBox2d footprint(bounds.min().head<2>(), bounds.max().head<2>());
  const double reach = std::max(0.2, 0.5 * (bounds.max().z() - bounds.min().z()));
  const CameraModel camera = CameraModel::fromVerticalFov(320, 240, 0.9);
  const float strength = 0.8f;
  for (const double yaw : {0.0, 2.0}) {
    const Eigen::Isometry3d robot_T_camera = lookingAtTheRobot(yaw);
    cv::Mat image(240, 320, CV_8UC3, cv::Scalar(200, 150, 100));
    shadow.apply(camera, robot_T_camera, strength, image);
    std::vector<Eigen::Vector3d> points;
    std::vector<cv::Point> pixels;
    long untouched_checked = 0;
    for (int y = 0; y < 240; ++y) {
      for (int x = 0; x < 320; ++x) {
        const Eigen::Vector3d d = robot_T_camera.linear() * camera.unproject({x, y});
        const Eigen::Vector3d eye = robot_T_camera.translation();
        const Eigen::Vector3d g = eye - eye.z() / d.z() * d;
        const Eigen::Vector2d p = g.head<2>();
        const double outside = (p - p.cwiseMax(footprint.min()).cwiseMin(footprint.max())).norm();
        if (d.z() >= 0.0 || outside > reach + 0.02) {
          EXPECT_EQ(image.at<cv::Vec3b>(y, x), cv::Vec3b(200, 150, 100)) << x << "," << y;
          ++untouched_checked;
        } else if (outside < reach * 2.0 / 3.0 - 0.05) {  // full strength (no fade)
          points.emplace_back(g.x(), g.y(), 0.0);
          pixels.emplace_back(x, y);
        }
      }
    }
    ASSERT_GT(points.size(), 2000u);
    EXPECT_GT(untouched_checked, 20000);
    const std::vector<float> hidden = caster.skyOcclusion(points, 1024);
    double sum = 0.0;
    double darkest = 0.0;
    std::vector<double> errors;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double expected = 200.0 * (1.0 - strength * hidden[i]);
      const double got = image.at<cv::Vec3b>(pixels[i])[0];
      sum += std::abs(got - expected);
      errors.push_back(std::abs(got - expected));
      darkest = std::max(darkest, static_cast<double>(hidden[i]));
    }
    std::sort(errors.begin(), errors.end());
    const double mean = sum / static_cast<double>(points.size());
    const double p99 = errors[errors.size() * 99 / 100];
    std::printf(
        "yaw %.1f: against 1024 direct rays a pixel, mean %.2f, p99 %.1f and worst %.1f "
        "levels of 200 over %zu pixels (darkest %.2f hidden)\n",
        yaw, mean, p99, errors.back(), points.size(), darkest);
    // The grid blurs the step where a tyre meets the ground (inside it the
    // whole sky is hidden) over a cell: the worst pixels are there.
    // Measured: mean 2.6, p99 9.5 over the full-strength zone (within a
    // third of the reach of the footprint; the 0.35 m reach of the UGV).
    EXPECT_LT(mean, 3.0);
    EXPECT_LT(p99, 15.0);
    EXPECT_GT(darkest, 0.9);  // right under the robot, nearly all the sky is hidden
  }
}

TEST(ContactShadow, NoShadowAndBadSettings) {
  const ContactShadow none;
  cv::Mat image(40, 40, CV_8UC3, cv::Scalar(9, 9, 9));
  EXPECT_TRUE(
      none.apply(CameraModel::fromVerticalFov(40, 40, 1.0), lookingAtTheRobot(0.0), 1.0f, image)
          .empty());
  EXPECT_EQ(none.hiddenAt(0.0, 0.0), 0.0f);
  const RayCaster caster(defaultRobotModel());
  EXPECT_THROW(ContactShadow(caster, {0.0, 0.0, 48}), std::invalid_argument);
  EXPECT_THROW(ContactShadow(caster, {0.03, 0.0, 0}), std::invalid_argument);
  const ContactShadow shadow(caster);
  EXPECT_GT(shadow.hiddenAt(0.5, 0.0), 0.7f);   // under the body, open to the sides
  EXPECT_EQ(shadow.hiddenAt(50.0, 0.0), 0.0f);  // far off
  // A camera under the ground, or an image of the wrong size.
  Eigen::Isometry3d below = lookingAtTheRobot(0.0);
  below.translation().z() = -1.0;
  EXPECT_TRUE(shadow.apply(CameraModel::fromVerticalFov(40, 40, 1.0), below, 1.0f, image).empty());
  EXPECT_THROW(
      shadow.apply(CameraModel::fromVerticalFov(64, 40, 1.0), lookingAtTheRobot(0.0), 1.0f, image),
      std::invalid_argument);
}

}  // namespace
}  // namespace spir
