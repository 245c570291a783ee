#include "spir/raster/camera.h"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/affine.hpp>

#include <cmath>
#include <random>

namespace spir {
namespace {

// A real-world-like camera: the KITTI-sized intrinsics with moderate
// plumb_bob distortion (k1 -0.28, typical of a wide automotive lens).
CameraModel distortedCamera() {
  return CameraModel(640, 480, 520.0, 515.0, 318.5, 242.25, {-0.28, 0.09, 0.0012, -0.0008, -0.01});
}

TEST(CameraModel, ProjectMatchesOpenCvProjectPoints) {
  const CameraModel camera = distortedCamera();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> lateral(-0.6, 0.6);
  std::uniform_real_distribution<double> depth(0.5, 30.0);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < 500; ++i) {
    const double z = depth(rng);
    points.emplace_back(lateral(rng) * z, lateral(rng) * z * 0.75, z);
  }
  const cv::Matx33d k(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  const Distortion& d = camera.distortion();
  const std::vector<double> coefficients{d.k1, d.k2, d.p1, d.p2, d.k3};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d::zeros(), cv::Vec3d::zeros(), k, coefficients, expected);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto pixel = camera.project({points[i].x, points[i].y, points[i].z});
    ASSERT_TRUE(pixel.has_value());
    EXPECT_NEAR(pixel->x(), expected[i].x, 1e-9) << "point " << i;
    EXPECT_NEAR(pixel->y(), expected[i].y, 1e-9) << "point " << i;
  }
}

TEST(CameraModel, UnprojectInvertsProjectAcrossTheImage) {
  const CameraModel camera = distortedCamera();
  for (double v = 0.0; v < camera.height(); v += 23.0) {
    for (double u = 0.0; u < camera.width(); u += 29.0) {
      const Eigen::Vector3d ray = camera.unproject({u, v});
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      const auto pixel = camera.project(ray * 7.0);
      ASSERT_TRUE(pixel.has_value());
      EXPECT_NEAR(pixel->x(), u, 1e-6) << "at " << u << "," << v;
      EXPECT_NEAR(pixel->y(), v, 1e-6) << "at " << u << "," << v;
    }
  }
}

TEST(CameraModel, UndistortMatchesOpenCv) {
  const CameraModel camera = distortedCamera();
  const cv::Matx33d k =
      cv::Matx33d(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  const Distortion& d = camera.distortion();
  const std::vector<double> coefficients{d.k1, d.k2, d.p1, d.p2, d.k3};
  const std::vector<cv::Point2d> pixels{{10, 12}, {320, 240}, {600, 50}, {630, 470}, {100, 400}};
  std::vector<cv::Point2d> normalised;
  // Many iterations so that OpenCV's fixed-point loop converges fully.
  cv::undistortPoints(
      pixels, normalised, k, coefficients, cv::noArray(), cv::noArray(),
      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-14));
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const Eigen::Vector3d ray = camera.unproject({pixels[i].x, pixels[i].y});
    EXPECT_NEAR(ray.x() / ray.z(), normalised[i].x, 1e-8);
    EXPECT_NEAR(ray.y() / ray.z(), normalised[i].y, 1e-8);
  }
}

// A wide rational-polynomial lens (the 8-coefficient model of OpenCV's
// calibrateCamera with CALIB_RATIONAL_MODEL; 112 degrees across the
// diagonal) and a fisheye (ROS "equidistant", OpenCV's cv::fisheye; 153
// degrees across the diagonal): values of the kind real calibrations give,
// each map monotonic over its image (so it has one inverse there).
CameraModel rationalCamera() {
  return CameraModel(
      1280, 720, 800.0, 801.0, 639.5, 359.25,
      Distortion::rationalPolynomial(2.1, 0.35, 0.0007, -0.0004, 0.002, 2.45, 0.85, 0.05));
}

CameraModel fisheyeCamera() {
  return CameraModel(1280, 960, 600.0, 601.0, 640.5, 479.5,
                     Distortion::equidistant(-0.013, 0.0021, -0.0008, 0.0001));
}

// Points in front of the camera spread over `half_angle` (rad) off the axis.
std::vector<cv::Point3d> pointsWithin(double half_angle, int n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> polar(0.0, half_angle);
  std::uniform_real_distribution<double> azimuth(-M_PI, M_PI);
  std::uniform_real_distribution<double> range(0.3, 40.0);
  std::vector<cv::Point3d> points;
  for (int i = 0; i < n; ++i) {
    const double t = polar(rng), a = azimuth(rng), r = range(rng);
    points.emplace_back(r * std::sin(t) * std::cos(a), r * std::sin(t) * std::sin(a),
                        r * std::cos(t));
  }
  return points;
}

cv::Matx33d kOf(const CameraModel& camera) {
  return {camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1};
}

void expectProjectionsMatch(const CameraModel& camera, const std::vector<cv::Point3d>& points,
                            const std::vector<cv::Point2d>& expected, double tolerance) {
  ASSERT_EQ(points.size(), expected.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto pixel = camera.project({points[i].x, points[i].y, points[i].z});
    ASSERT_TRUE(pixel.has_value());
    EXPECT_NEAR(pixel->x(), expected[i].x, tolerance) << "point " << i;
    EXPECT_NEAR(pixel->y(), expected[i].y, tolerance) << "point " << i;
  }
}

TEST(CameraModel, RationalPolynomialMatchesOpenCvProjectPoints) {
  const CameraModel camera = rationalCamera();
  const std::vector<cv::Point3d> points = pointsWithin(1.0, 500);  // 57 degrees off axis
  const Distortion& d = camera.distortion();
  const std::vector<double> coefficients{d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6};
  std::vector<cv::Point2d> expected;
  cv::projectPoints(points, cv::Vec3d::zeros(), cv::Vec3d::zeros(), kOf(camera), coefficients,
                    expected);
  expectProjectionsMatch(camera, points, expected, 1e-8);
}

TEST(CameraModel, EquidistantMatchesOpenCvFisheyeProjectPoints) {
  const CameraModel camera = fisheyeCamera();
  const std::vector<cv::Point3d> points = pointsWithin(1.45, 500);  // 83 degrees off axis
  // (beyond the image: the map itself is checked, as far as the lens sees)
  const Distortion& d = camera.distortion();
  const cv::Vec4d coefficients(d.k1, d.k2, d.k3, d.k4);
  std::vector<cv::Point2d> expected;
  cv::fisheye::projectPoints(points, expected, cv::Affine3d::Identity(), kOf(camera), coefficients);
  expectProjectionsMatch(camera, points, expected, 1e-8);
}

TEST(CameraModel, EveryModelUndistortsAsOpenCvDoes) {
  const std::vector<cv::Point2d> pixels{{10, 12}, {640, 360}, {1200, 50}, {1270, 700}, {100, 600}};
  {
    const CameraModel camera = rationalCamera();
    const Distortion& d = camera.distortion();
    const std::vector<double> coefficients{d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6};
    std::vector<cv::Point2d> normalised;
    cv::undistortPoints(
        pixels, normalised, kOf(camera), coefficients, cv::noArray(), cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 500, 1e-15));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3d ray = camera.unproject({pixels[i].x, pixels[i].y});
      EXPECT_NEAR(ray.x() / ray.z(), normalised[i].x, 1e-7) << "rational, pixel " << i;
      EXPECT_NEAR(ray.y() / ray.z(), normalised[i].y, 1e-7) << "rational, pixel " << i;
    }
  }
  {
    const CameraModel camera = fisheyeCamera();
    const Distortion& d = camera.distortion();
    std::vector<cv::Point2d> normalised;
    cv::fisheye::undistortPoints(
        pixels, normalised, kOf(camera), cv::Vec4d(d.k1, d.k2, d.k3, d.k4), cv::noArray(),
        cv::noArray(),
        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-15));
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      const Eigen::Vector3d ray = camera.unproject({pixels[i].x, pixels[i].y});
      // Relative: towards 90 degrees x/z grows fast.
      const double scale = std::max(1.0, std::hypot(normalised[i].x, normalised[i].y));
      EXPECT_NEAR(ray.x() / ray.z(), normalised[i].x, 1e-7 * scale) << "fisheye, pixel " << i;
      EXPECT_NEAR(ray.y() / ray.z(), normalised[i].y, 1e-7 * scale) << "fisheye, pixel " << i;
    }
  }
}

TEST(CameraModel, EveryModelUnprojectsWhatItProjects) {
  for (const CameraModel& camera : {rationalCamera(), fisheyeCamera()}) {
    const char* what = toString(camera.distortion().model);
    for (double v = 0.0; v < camera.height(); v += 37.0) {
      for (double u = 0.0; u < camera.width(); u += 41.0) {
        const Eigen::Vector3d ray = camera.unproject({u, v});
        EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
        const auto pixel = camera.project(ray * 3.0);
        ASSERT_TRUE(pixel.has_value()) << what << " at " << u << "," << v;
        EXPECT_NEAR(pixel->x(), u, 1e-6) << what << " at " << u << "," << v;
        EXPECT_NEAR(pixel->y(), v, 1e-6) << what << " at " << u << "," << v;
      }
    }
  }
  // The fisheye sees 75 degrees off its axis in its corners.
  const CameraModel fisheye = fisheyeCamera();
  const Eigen::Vector3d corner = fisheye.unproject({0.0, 0.0});
  EXPECT_GT(std::acos(corner.z()), 1.25);
}

// The zoom's crop keeps the model: a crop of a fisheye projects where the
// resampled crop shows the point.
TEST(CameraModel, CroppingAFisheyeKeepsItsModel) {
  const CameraModel camera = fisheyeCamera();
  const PixelRect crop{400.25, 300.5, 320.0, 240.0};
  const CameraModel zoomed = camera.cropped(crop, 640, 480);
  EXPECT_EQ(zoomed.distortion(), camera.distortion());
  for (const cv::Point3d& p : pointsWithin(0.5, 50)) {
    const auto full = camera.project({p.x, p.y, p.z});
    const auto in_crop = zoomed.project({p.x, p.y, p.z});
    ASSERT_TRUE(full && in_crop);
    // The crop's outer edge (crop.x) becomes the output's (-0.5), scaled 2x.
    EXPECT_NEAR(in_crop->x(), (full->x() - crop.x) * 2.0 - 0.5, 1e-9);
    EXPECT_NEAR(in_crop->y(), (full->y() - crop.y) * 2.0 - 0.5, 1e-9);
  }
}

TEST(CameraModel, ProjectBoxFollowsTheBentEdgesOfAFisheye) {
  const CameraModel camera = fisheyeCamera();
  // A long box off to the side: its near edge bows outwards in the image.
  const Eigen::AlignedBox3d box(Eigen::Vector3d(2.0, -0.5, 1.0), Eigen::Vector3d(3.0, 0.5, 9.0));
  const BoxProjection seen = camera.projectBox(box, Eigen::Isometry3d::Identity());
  ASSERT_TRUE(seen.allInFront());
  // Densely sampled edges: the bounds the box's image really has.
  Eigen::AlignedBox2d dense;
  for (int a = 0; a < 8; ++a) {
    for (int bit = 1; bit < 8; bit <<= 1) {
      const Eigen::Vector3d p = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(a));
      const Eigen::Vector3d q = box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(a ^ bit));
      for (int k = 0; k <= 1000; ++k) dense.extend(*camera.project(p + (q - p) * (k / 1000.0)));
    }
  }
  Eigen::AlignedBox2d corners;
  for (int a = 0; a < 8; ++a) {
    corners.extend(*camera.project(box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(a))));
  }
  // The corners alone miss a bulge of several pixels; projectBox does not.
  EXPECT_GT((dense.min() - corners.min()).cwiseAbs().maxCoeff() +
                (dense.max() - corners.max()).cwiseAbs().maxCoeff(),
            3.0);
  EXPECT_LT((dense.min() - seen.pixels.min()).cwiseAbs().maxCoeff(), 0.25);
  EXPECT_LT((dense.max() - seen.pixels.max()).cwiseAbs().maxCoeff(), 0.25);
}

TEST(CameraModel, PointsBehindOrOnTheCameraPlaneDoNotProject) {
  const CameraModel camera = distortedCamera();
  EXPECT_FALSE(camera.project({0.1, 0.1, -1.0}).has_value());
  EXPECT_FALSE(camera.project({0.1, 0.1, 0.0}).has_value());
  EXPECT_FALSE(camera.project({0.0, 0.0, std::nan("")}).has_value());
  EXPECT_FALSE(camera.project({0.0, 0.0, 0.5}, 1.0).has_value());
  EXPECT_TRUE(camera.project({0.0, 0.0, 1.5}, 1.0).has_value());
}

TEST(CameraModel, ProjectBoxBoundsTheCornersInFront) {
  const CameraModel camera = CameraModel::fromVerticalFov(640, 480, 1.0);
  const Eigen::AlignedBox3d box(Eigen::Vector3d(-0.5, -0.25, 0.0), Eigen::Vector3d(0.5, 0.25, 1.0));
  // 10 m ahead of the camera, box frame = camera frame shifted along z.
  const Eigen::Isometry3d ahead(Eigen::Translation3d(0.0, 0.0, 10.0));
  const BoxProjection seen = camera.projectBox(box, ahead);
  ASSERT_TRUE(seen.allInFront());
  const double f = camera.fy();
  // The nearest face (z = 10) spans the widest: x = +-0.5 m, y = +-0.25 m.
  EXPECT_NEAR(seen.pixels.min().x(), camera.cx() - f * 0.5 / 10.0, 1e-9);
  EXPECT_NEAR(seen.pixels.max().x(), camera.cx() + f * 0.5 / 10.0, 1e-9);
  EXPECT_NEAR(seen.pixels.min().y(), camera.cy() - f * 0.25 / 10.0, 1e-9);
  EXPECT_NEAR(seen.pixels.max().y(), camera.cy() + f * 0.25 / 10.0, 1e-9);
  // Straddling the camera plane: the four far corners only.
  const Eigen::Isometry3d straddling(Eigen::Translation3d(0.0, 0.0, -0.5));
  const BoxProjection half = camera.projectBox(box, straddling);
  EXPECT_EQ(half.in_front, 4);
  EXPECT_TRUE(half.anyInFront());
  EXPECT_FALSE(half.allInFront());
  // Behind: nothing, and empty bounds.
  const BoxProjection behind =
      camera.projectBox(box, Eigen::Isometry3d(Eigen::Translation3d(0, 0, -5)));
  EXPECT_FALSE(behind.anyInFront());
  EXPECT_TRUE(behind.pixels.isEmpty());
  // min_depth moves the limit: at 0.6 m, the corners at 0.5 m are not in front.
  EXPECT_EQ(camera.projectBox(box, straddling, 0.6).in_front, 0);
}

TEST(CameraModel, VerticalFovRoundTrips) {
  const double fov = 60.0 * M_PI / 180.0;
  const CameraModel camera = CameraModel::fromVerticalFov(640, 480, fov);
  EXPECT_NEAR(camera.verticalFov(), fov, 1e-12);
  EXPECT_NEAR(camera.fy(), 240.0 / std::tan(fov / 2), 1e-9);
  EXPECT_DOUBLE_EQ(camera.cx(), 319.5);
  EXPECT_DOUBLE_EQ(camera.cy(), 239.5);
  // The optical axis hits the image centre.
  EXPECT_NEAR(camera.project({0, 0, 3})->x(), 319.5, 1e-12);
  EXPECT_THROW(CameraModel::fromVerticalFov(640, 480, 0.0), std::invalid_argument);
  EXPECT_THROW(CameraModel::fromVerticalFov(640, 480, M_PI), std::invalid_argument);
}

TEST(CameraModel, FullImageCropAtSameSizeIsTheSameCamera) {
  const CameraModel camera = distortedCamera();
  EXPECT_EQ(camera.cropped({-0.5, -0.5, 640, 480}, 640, 480), camera);
}

// A crop of (x, y, w, h) resampled to W x H maps a pixel u of the source to
// u' = (u - x) * W / w - 0.5 (edges to edges); the cropped camera must project
// every point exactly there.
TEST(CameraModel, CroppedCameraProjectsWhereTheResampledCropShowsThePoint) {
  const CameraModel camera = distortedCamera();
  const PixelRect crop{150.25, 90.5, 320.0, 240.0};
  const CameraModel zoomed = camera.cropped(crop, 1280, 720);
  EXPECT_EQ(zoomed.width(), 1280);
  EXPECT_EQ(zoomed.height(), 720);
  EXPECT_EQ(zoomed.distortion(), camera.distortion());
  const double sx = 1280 / crop.width;
  const double sy = 720 / crop.height;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> lateral(-0.5, 0.5);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(lateral(rng) * 4, lateral(rng) * 3, 4.0 + i * 0.05);
    const Eigen::Vector2d source = *camera.project(p);
    const Eigen::Vector2d output = *zoomed.project(p);
    EXPECT_NEAR(output.x(), (source.x() - crop.x) * sx - 0.5, 1e-9);
    EXPECT_NEAR(output.y(), (source.y() - crop.y) * sy - 0.5, 1e-9);
  }
  // The crop's outer corners land on the output image's outer corners.
  const Eigen::Vector3d corner_ray = camera.unproject({crop.x, crop.y});
  EXPECT_NEAR(zoomed.project(corner_ray)->x(), -0.5, 1e-6);
  EXPECT_NEAR(zoomed.project(corner_ray)->y(), -0.5, 1e-6);
}

TEST(CameraModel, ContainsUsesPixelEdges) {
  const CameraModel camera(4, 3, 1, 1, 1.5, 1);
  EXPECT_TRUE(camera.contains({-0.5, -0.5}));
  EXPECT_TRUE(camera.contains({3.5, 2.5}));
  EXPECT_FALSE(camera.contains({3.51, 1}));
  EXPECT_FALSE(camera.contains({1, -0.51}));
  EXPECT_FALSE(camera.contains({0, 0}, 1.0));
  EXPECT_TRUE(camera.contains({1.5, 1}, 1.0));
}

TEST(CameraModel, RejectsInvalidIntrinsics) {
  EXPECT_THROW(CameraModel(0, 480, 500, 500, 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, -1, 500, 500, 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 0, 500, 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 500, std::nan(""), 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 500, 500, 320, 240, {INFINITY, 0, 0, 0, 0}),
               std::invalid_argument);
  // Finite, positive values that make no camera (and
  // rays that made Embree abort the process).
  EXPECT_THROW(CameraModel(640, 480, 1e-20, 1e-20, 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 500, 500, 1e30, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 500, 500, 320, -1e9), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 1e12, 1e12, 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(100000, 480, 500, 500, 320, 240), std::invalid_argument);
  EXPECT_THROW(CameraModel(640, 480, 500, 500, 320, 240, {1e9, 0, 0, 0, 0}), std::invalid_argument);
  EXPECT_NO_THROW(CameraModel(640, 480, 0.7, 0.7, 320, 240));   // 179.8 deg
  EXPECT_NO_THROW(CameraModel(640, 480, 6e6, 6e6, -3e4, 240));  // 0.006 deg, far off-centre
  EXPECT_THROW(distortedCamera().cropped({0, 0, 0, 10}, 640, 480), std::invalid_argument);
  EXPECT_THROW(distortedCamera().cropped({0, 0, 10, 10}, 0, 480), std::invalid_argument);
}

}  // namespace
}  // namespace spir
