#include "spir/raster/ray_caster.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace spir {
namespace {

// Camera (optical frame: x right, y down, z forward) at `eye` looking at `target`, z up.
Eigen::Isometry3d lookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d d = f.cross(r);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear().col(0) = r;
  t.linear().col(1) = d;
  t.linear().col(2) = f;
  t.translation() = eye;
  return t;
}

// Exact area of a convex polygon inside the unit pixel square centred on (x, y).
double pixelCoverage(const std::vector<Eigen::Vector2d>& polygon, int x, int y) {
  std::vector<Eigen::Vector2d> poly = polygon;
  const double edges[4][3] = {
      {1, 0, x - 0.5}, {-1, 0, -(x + 0.5)}, {0, 1, y - 0.5}, {0, -1, -(y + 0.5)}};
  for (const auto& e : edges) {  // keep n . p >= c (Sutherland-Hodgman)
    std::vector<Eigen::Vector2d> next;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
      const double da = e[0] * a.x() + e[1] * a.y() - e[2];
      const double db = e[0] * b.x() + e[1] * b.y() - e[2];
      if (da >= 0) next.push_back(a);
      if ((da >= 0) != (db >= 0)) next.push_back(a + (b - a) * (da / (da - db)));
    }
    poly.swap(next);
    if (poly.empty()) return 0.0;
  }
  double area = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
    area += a.x() * b.y() - a.y() * b.x();
  }
  return std::abs(0.5 * area);
}

const CameraModel kCamera = CameraModel::fromVerticalFov(320, 240, 50.0 * M_PI / 180.0);

TEST(RayCaster, BoxSilhouetteMatchesItsAnalyticOutline) {
  RayCaster caster(meshRobotModel(boxMesh({1, 1, 1}, {0.8f, 0.2f, 0.2f}), "box"));
  const Eigen::Isometry3d robot_T_camera = lookAt({-4.0, 1.3, 1.1}, {0.1, 0.05, 0.0});
  RobotLayer layer;
  caster.render(kCamera, robot_T_camera, {}, layer);

  // The analytic outline: the convex hull of the projected corners.
  std::vector<cv::Point2f> corners;
  const Eigen::Isometry3d camera_T_robot = robot_T_camera.inverse();
  const Eigen::AlignedBox3f box = boxMesh({1, 1, 1}, {1, 1, 1}).bounds();
  for (int i = 0; i < 8; ++i) {
    const auto p =
        kCamera.project(camera_T_robot *
                        box.corner(static_cast<Eigen::AlignedBox3f::CornerType>(i)).cast<double>());
    ASSERT_TRUE(p);
    corners.emplace_back(static_cast<float>(p->x()), static_cast<float>(p->y()));
  }
  std::vector<cv::Point2f> hull;
  cv::convexHull(corners, hull);
  std::vector<Eigen::Vector2d> polygon;
  for (const auto& p : hull) polygon.emplace_back(p.x, p.y);

  double edge_error = 0.0;
  int edge_pixels = 0;
  double worst = 0.0;
  for (int y = 0; y < kCamera.height(); ++y) {
    for (int x = 0; x < kCamera.width(); ++x) {
      const double truth = pixelCoverage(polygon, x, y);
      const double alpha = layer.alpha.at<float>(y, x);
      const double error = std::abs(alpha - truth);
      worst = std::max(worst, error);
      if (truth > 0.0 && truth < 1.0) {
        edge_error += error;
        ++edge_pixels;
      } else {
        ASSERT_NEAR(alpha, truth, 1e-6) << "pixel " << x << "," << y;  // inside or outside
      }
    }
  }
  ASSERT_GT(edge_pixels, 100);
  std::printf("box outline: %d edge pixels, mean coverage error %.4f, worst %.4f\n", edge_pixels,
              edge_error / edge_pixels, worst);
  // 16 stratified N-rooks samples (a plain 4x4 grid measured 0.038 here).
  EXPECT_LT(edge_error / edge_pixels, 0.03) << "mean coverage error on the outline";
  EXPECT_LE(worst, 0.16);
}

TEST(RayCaster, AntialiasingMatchesThe16SampleReferenceWithFarFewerRays) {
  RayCaster caster(defaultRobotModel());
  caster.setPartTransforms(steeredPartTransforms(caster.model(), 0.35, 0.28));
  const CameraModel camera = CameraModel::fromVerticalFov(640, 480, 60.0 * M_PI / 180.0);
  const Eigen::Isometry3d robot_T_camera = lookAt({-4.0, -1.8, 2.2}, {0.6, 0.0, 0.3});
  RobotLayer aa;
  RobotLayer reference;
  ShadingSettings settings;
  const RenderStats fast = caster.render(camera, robot_T_camera, settings, aa);
  settings.supersample_everything = true;
  const RenderStats slow = caster.render(camera, robot_T_camera, settings, reference);

  cv::Mat alpha_diff;
  cv::absdiff(aa.alpha, reference.alpha, alpha_diff);
  double max_alpha = 0.0;
  cv::minMaxLoc(alpha_diff, nullptr, &max_alpha);
  const double mean_alpha = cv::mean(alpha_diff(aa.bounds))[0];
  cv::Mat colour_diff;
  cv::absdiff(aa.colour, reference.colour, colour_diff);
  cv::Mat covered = reference.alpha > 0.5f;
  const double mean_colour = cv::mean(colour_diff, covered)[0];
  const double fast_rays = static_cast<double>(fast.primary_rays + fast.extra_rays);
  const double slow_rays = static_cast<double>(slow.primary_rays + slow.extra_rays);
  std::printf(
      "AA vs 16 spp: mean |d alpha| %.5f, max %.3f, mean |d colour| %.2f / 255, rays %.0f "
      "vs %.0f (%.1f %%)\n",
      mean_alpha, max_alpha, mean_colour, fast_rays, slow_rays, 100 * fast_rays / slow_rays);
  EXPECT_LT(mean_alpha, 0.002);
  EXPECT_LT(max_alpha, 0.5);
  EXPECT_LT(mean_colour, 1.5);
  EXPECT_LT(fast_rays, 0.25 * slow_rays);
}

// Lambert with an ambient share in linear light, two-sided: the sRGB the
// centre pixel shows, against the formula, seen from outside and from inside.
TEST(RayCaster, ShadesLambertInLinearLightFromBothSides) {
  const Eigen::Vector3f albedo(0.8f, 0.5f, 0.2f);  // linear
  RayCaster caster(meshRobotModel(boxMesh({2, 2, 2}, albedo), "box"));
  ShadingSettings settings;
  settings.ambient = 0.35f;
  const auto expectShade = [&](const Eigen::Isometry3d& robot_T_camera, double n_dot_l,
                               const char* what) {
    RobotLayer layer;
    caster.render(kCamera, robot_T_camera, settings, layer);
    const cv::Vec3b pixel = layer.colour.at<cv::Vec3b>(kCamera.height() / 2, kCamera.width() / 2);
    ASSERT_FLOAT_EQ(layer.alpha.at<float>(kCamera.height() / 2, kCamera.width() / 2), 1.0f) << what;
    const double k = settings.ambient + (1.0 - settings.ambient) * std::max(0.0, n_dot_l);
    for (int c = 0; c < 3; ++c) {
      const double linear = albedo[2 - c] * k;  // BGR
      // The sRGB curve (IEC 61966-2-1), written out here as the reference.
      const double encoded =
          linear <= 0.0031308 ? 12.92 * linear : 1.055 * std::pow(linear, 1.0 / 2.4) - 0.055;
      const double expected = 255.0 * encoded;
      EXPECT_NEAR(pixel[c], expected, 1.0) << what << ", channel " << c;
    }
  };
  // From outside, looking along +x at the face whose normal is -x.
  const Eigen::Isometry3d outside = lookAt({-5.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  settings.light_R = Eigen::Vector3d(-0.6, 0.0, 0.8);
  expectShade(outside, 0.6, "outside, lit face");
  settings.light_R = Eigen::Vector3d(0.6, 0.0, 0.8);
  expectShade(outside, -0.6, "outside, face turned from the light: ambient only");
  // From inside, looking at the +x face's back: it faces the camera, -x.
  const Eigen::Isometry3d inside = lookAt({-0.5, 0.0, 0.0}, {1.0, 0.0, 0.0});
  settings.light_R = Eigen::Vector3d(-0.6, 0.0, 0.8);
  expectShade(inside, 0.6, "inside, the back of the +x face");
  settings.light_R = Eigen::Vector3d(0.0, 0.0, 1.0);
  expectShade(inside, 0.0, "inside, light along the face");
}

TEST(RayCaster, ProjectsWithinATenthOfAPixelThroughZoomedIntrinsics) {
  RayCaster caster(meshRobotModel(sphereMesh(0.03f, 48, {1, 1, 1}), "ball"));
  const CameraModel base = CameraModel::fromVerticalFov(640, 480, 60.0 * M_PI / 180.0);
  // A 2.7x zoom whose crop is off the image centre: the principal point moves.
  const CameraModel zoomed = base.cropped({260.5, 180.25, 640 / 2.7, 480 / 2.7}, 640, 480);
  for (const Eigen::Vector3d& at :
       {Eigen::Vector3d(-4.0, 0.3, 0.4), Eigen::Vector3d(-5.0, -0.2, 0.6)}) {
    const Eigen::Isometry3d robot_T_camera = lookAt(at, Eigen::Vector3d::Zero());
    RobotLayer layer;
    caster.render(zoomed, robot_T_camera, {}, layer);
    const cv::Moments m = cv::moments(layer.alpha, false);
    ASSERT_GT(m.m00, 10.0);
    const Eigen::Vector2d centroid(m.m10 / m.m00, m.m01 / m.m00);
    const Eigen::Vector2d expected =
        *zoomed.project(robot_T_camera.inverse() * Eigen::Vector3d::Zero());
    EXPECT_LT((centroid - expected).norm(), 0.1)
        << centroid.transpose() << " vs " << expected.transpose();
  }
}

// The interpolated undistortion grid against undistorting every ray exactly,
// for `lens` seen from robot_T_camera: coverage within a mean of 1e-4 and at
// most two of 16 samples flipped at an edge, and nothing drawn outside the
// screen region the box gave.
void expectGridMatchesExact(const RayCaster& caster, const CameraModel& lens,
                            const Eigen::Isometry3d& robot_T_camera, int min_pixels) {
  const char* what = toString(lens.distortion().model);
  RobotLayer grid;
  RobotLayer exact;
  caster.render(lens, robot_T_camera, {}, grid);
  ShadingSettings reference;
  reference.exact_distortion = true;
  caster.render(lens, robot_T_camera, reference, exact);
  cv::Mat diff;
  cv::absdiff(grid.alpha, exact.alpha, diff);
  double worst = 0.0;
  cv::minMaxLoc(diff, nullptr, &worst);
  const double mean = cv::mean(diff)[0];
  std::printf("%s grid vs exact: mean |d alpha| %.6f, worst %.4f, robot pixels %d, bounds %dx%d\n",
              what, mean, worst, cv::countNonZero(exact.alpha > 0), exact.bounds.width,
              exact.bounds.height);
  EXPECT_GT(cv::countNonZero(exact.alpha > 0.5f), min_pixels) << what;
  EXPECT_LT(mean, 1e-4) << what;
  EXPECT_LE(worst, 0.13) << what;
  cv::Mat outside = exact.alpha > 0;
  outside(exact.bounds).setTo(0);
  EXPECT_EQ(cv::countNonZero(outside), 0) << what;
}

// A real lens (plumb_bob, k1 -0.28).
TEST(RayCaster, DistortedCamerasMatchExactUndistortion) {
  RayCaster caster(defaultRobotModel());
  const CameraModel lens(640, 480, 520.0, 515.0, 318.5, 242.25,
                         {-0.28, 0.09, 0.0012, -0.0008, -0.01});
  expectGridMatchesExact(caster, lens, lookAt({-3.0, 1.5, 1.6}, {0.6, 0.0, 0.3}), 5000);
}

// The wide lenses camera_info names: a fisheye (equidistant) and a
// rational-polynomial lens, with the robot near the image's edge where they
// bend most (looking 50 degrees to its left).
TEST(RayCaster, WideLensesMatchExactUndistortion) {
  RayCaster caster(defaultRobotModel());
  const CameraModel fisheye(640, 480, 260.0, 260.5, 319.5, 239.5,
                            Distortion::equidistant(-0.013, 0.0021, -0.0008, 0.0001));
  const CameraModel rational(
      640, 480, 400.0, 400.5, 319.5, 239.5,
      Distortion::rationalPolynomial(2.1, 0.35, 0.0007, -0.0004, 0.002, 2.45, 0.85, 0.05));
  const Eigen::Isometry3d robot_T_camera = lookAt({-2.0, 2.6, 1.4}, {2.5, 3.4, 0.3});
  expectGridMatchesExact(caster, fisheye, robot_T_camera, 2000);
  expectGridMatchesExact(caster, rational, robot_T_camera, 500);
}

// A small ball drawn through a fisheye lands where the lens projects its
// centre, off axis as well as on it.
TEST(RayCaster, ProjectsThroughAFisheyeWithinATenthOfAPixel) {
  RayCaster caster(meshRobotModel(sphereMesh(0.03f, 48, {1, 1, 1}), "ball"));
  const CameraModel fisheye(640, 480, 260.0, 260.5, 319.5, 239.5,
                            Distortion::equidistant(-0.013, 0.0021, -0.0008, 0.0001));
  ShadingSettings exact;
  exact.exact_distortion = true;
  for (const Eigen::Vector3d& off :
       {Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.0, 2.5, 1.0)}) {
    // The camera 3 m behind, looking along +x: `off` moves the ball away
    // from the axis (2.5 m left, 1 m up: 42 degrees off).
    const Eigen::Isometry3d robot_T_camera =
        lookAt(Eigen::Vector3d(-3.0, 0.0, 0.0) - off, Eigen::Vector3d(0.0, 0.0, 0.0) - off);
    RobotLayer layer;
    caster.render(fisheye, robot_T_camera, exact, layer);
    const cv::Moments m = cv::moments(layer.alpha, false);
    ASSERT_GT(m.m00, 5.0);
    const Eigen::Vector2d centroid(m.m10 / m.m00, m.m01 / m.m00);
    const Eigen::Vector2d expected =
        *fisheye.project(robot_T_camera.inverse() * Eigen::Vector3d::Zero());
    EXPECT_LT((centroid - expected).norm(), 0.1)
        << centroid.transpose() << " vs " << expected.transpose();
  }
}

TEST(RayCaster, DepthIsTheCameraZOfTheHit) {
  RayCaster caster(meshRobotModel(boxMesh({1, 1, 1}, {1, 1, 1}), "box"));
  // Looking along +x from x = -5: the front face is at x = -0.5, depth 4.5.
  const Eigen::Isometry3d robot_T_camera = lookAt({-5.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  RobotLayer layer;
  caster.render(kCamera, robot_T_camera, {}, layer);
  EXPECT_NEAR(layer.depth.at<float>(120, 160), 4.5f, 1e-4);
  EXPECT_EQ(layer.id.at<int>(120, 160), 1);
  EXPECT_TRUE(std::isinf(layer.depth.at<float>(5, 5)));
  EXPECT_EQ(layer.id.at<int>(5, 5), 0);
}

TEST(RayCaster, SteeredWheelsMoveWithoutTouchingTheRest) {
  RayCaster caster(defaultRobotModel());
  const Eigen::Isometry3d robot_T_camera = lookAt({3.5, 2.5, 1.5}, {0.5, 0.0, 0.3});
  RobotLayer rest;
  RobotLayer steered;
  RobotLayer back;
  caster.render(kCamera, robot_T_camera, {}, rest);
  caster.setPartTransforms(steeredPartTransforms(caster.model(), 0.5, 0.4));
  caster.render(kCamera, robot_T_camera, {}, steered);
  caster.setPartTransforms(steeredPartTransforms(caster.model(), 0.0, 0.0));
  caster.render(kCamera, robot_T_camera, {}, back);
  EXPECT_EQ(cv::norm(rest.alpha, back.alpha, cv::NORM_INF), 0.0);  // nothing drifted
  // Only front-wheel pixels (in either render) change.
  int changed = 0;
  for (int y = 0; y < kCamera.height(); ++y) {
    for (int x = 0; x < kCamera.width(); ++x) {
      if (rest.id.at<int>(y, x) == steered.id.at<int>(y, x)) continue;
      ++changed;
      const int a = rest.id.at<int>(y, x) - 1;
      const int b = steered.id.at<int>(y, x) - 1;
      const auto wheel = [&](int part) {
        return part >= 0 && (caster.model().parts[part].role == PartRole::kFrontLeftWheel ||
                             caster.model().parts[part].role == PartRole::kFrontRightWheel);
      };
      EXPECT_TRUE(wheel(a) || wheel(b)) << "pixel " << x << "," << y;
    }
  }
  EXPECT_GT(changed, 20);
}

TEST(RayCaster, HandlesCamerasBehindAndInsideTheModel) {
  RayCaster caster(meshRobotModel(boxMesh({1, 1, 1}, {1, 1, 1}), "box"));
  RobotLayer layer;
  // Looking away from the box: nothing, and no rays.
  RenderStats stats = caster.render(kCamera, lookAt({-5, 0, 0}, {-10, 0, 0}), {}, layer);
  EXPECT_EQ(stats.primary_rays, 0u);
  EXPECT_EQ(cv::countNonZero(layer.alpha > 0), 0);
  // Inside the box: part of it behind the camera; every pixel sees a wall.
  stats = caster.render(kCamera, lookAt({0, 0, 0}, {1, 0.2, 0}), {}, layer);
  EXPECT_EQ(stats.bounds, cv::Rect(0, 0, 320, 240));
  EXPECT_EQ(cv::countNonZero(layer.alpha > 0.99f), 320 * 240);
  // Outside, looking at it: full coverage inside the silhouette.
  caster.render(kCamera, lookAt({-5, 0, 0}, {0, 0, 0}), {}, layer);
  EXPECT_FLOAT_EQ(layer.alpha.at<float>(120, 160), 1.0f);
  EXPECT_THROW(caster.setPartTransforms({}), RasterError);
  EXPECT_THROW(RayCaster(RobotModel{}), RasterError);
}

// A pose that would make non-finite rays is refused
// with an error, never handed to Embree (whose assertion aborted the process).
TEST(RayCaster, RefusesACameraPoseThatMakesNoRays) {
  RayCaster caster(defaultRobotModel());
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 1.0);
  RobotLayer layer;
  Eigen::Isometry3d near_front = Eigen::Isometry3d::Identity();
  near_front.translation() = Eigen::Vector3d(0.5, 0.0, -5.0);
  caster.render(camera, near_front, {}, layer);
  ASSERT_GT(cv::countNonZero(layer.alpha > 0.5f), 0);
  // Too far for a float ray (the engine met this when a background camera
  // lay 2e6 m from the robot, found by fuzzing): nothing is drawn, and what
  // the last frame drew is cleared.
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(1e20, 0.0, 0.0);
  const RenderStats stats = caster.render(camera, far, {}, layer);
  EXPECT_EQ(stats.primary_rays, 0u);
  EXPECT_EQ(layer.bounds.area(), 0);
  EXPECT_EQ(cv::countNonZero(layer.alpha > 0.0f), 0);
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.linear()(0, 0) = std::nan("");
  EXPECT_THROW(caster.render(camera, nan, {}, layer), RasterError);
  Eigen::Isometry3d fine = Eigen::Isometry3d::Identity();
  fine.translation() = Eigen::Vector3d(0.5, 0.0, -5.0);
  EXPECT_NO_THROW(caster.render(camera, fine, {}, layer));
}

// An error Embree reported during render() was
// recorded and never thrown, so a broken layer was composited as if whole.
TEST(RayCaster, ThrowsAnErrorEmbreeReportsWhileRendering) {
  RayCaster caster(defaultRobotModel());
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 1.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(0.5, 0.0, -5.0);
  RobotLayer layer;
  RayCasterTesting::provokeDeviceError(caster);
  try {
    caster.render(camera, pose, {}, layer);
    ADD_FAILURE() << "render() did not throw the device's error";
  } catch (const RasterError& error) {
    EXPECT_NE(std::string(error.what()).find("RayCaster::render: Embree error"), std::string::npos)
        << error.what();
  }
  // The error is reported once; the next frame renders.
  EXPECT_NO_THROW(caster.render(camera, pose, {}, layer));
}

}  // namespace
}  // namespace spir
