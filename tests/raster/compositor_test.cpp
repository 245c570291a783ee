#include "spir/raster/compositor.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>

namespace spir {
namespace {

const CameraModel kBase = CameraModel::fromVerticalFov(640, 480, 60.0 * M_PI / 180.0);

// A grey background with a Gaussian blob (sigma 2 px) centred at (u, v).
cv::Mat blobImage(double u, double v) {
  cv::Mat image(480, 640, CV_8UC3, cv::Scalar(40, 40, 40));
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const double g = std::exp(-((x - u) * (x - u) + (y - v) * (y - v)) / (2 * 4.0));
      if (g > 1e-4) image.at<cv::Vec3b>(y, x) = cv::Vec3b::all(static_cast<uchar>(40 + 200 * g));
    }
  }
  return image;
}

Eigen::Vector2d blobCentre(const cv::Mat& image) {
  cv::Mat grey;
  cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  cv::Mat signal;
  cv::subtract(grey, cv::Scalar(40), signal);
  const cv::Moments m = cv::moments(signal, false);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

TEST(Compositor, ZoomedBackgroundAgreesWithTheCroppedCamera) {
  const Eigen::Vector3d point(0.4, -0.25, 5.0);  // a point in the camera frame
  const Eigen::Vector2d source = *kBase.project(point);
  const cv::Mat background = blobImage(source.x(), source.y());
  const PixelRect crop{200.3, 120.7, 640 / 2.5, 480 / 2.5};
  const CameraModel zoomed = kBase.cropped(crop, 640, 480);
  cv::Mat out(480, 640, CV_8UC3);
  Compositor compositor;
  compositor.compose(background, crop, nullptr, nullptr, nullptr, out);
  const Eigen::Vector2d expected = *zoomed.project(point);
  EXPECT_LT((blobCentre(out) - expected).norm(), 0.15)
      << blobCentre(out).transpose() << " vs " << expected.transpose();
}

TEST(Compositor, CropsPastTheImageArePaddedWithTheBorderColour) {
  const cv::Mat background(480, 640, CV_8UC3, cv::Scalar(200, 100, 50));
  cv::Mat out(240, 320, CV_8UC3);
  CompositorSettings settings;
  settings.border = {1, 2, 3};
  Compositor compositor(settings);
  compositor.compose(background, {400.0, -0.5, 480.0, 360.0}, nullptr, nullptr, nullptr, out);
  EXPECT_EQ(out.at<cv::Vec3b>(100, 10), cv::Vec3b(200, 100, 50));
  EXPECT_EQ(out.at<cv::Vec3b>(100, 310), cv::Vec3b(1, 2, 3));
}

// Padding::kEdge: past the image, each output pixel shows the image's
// nearest edge pixel (cv::BORDER_REPLICATE), on every side and corner.
TEST(Compositor, EdgePaddingStretchesTheImagesOutermostPixels) {
  cv::Mat background(48, 64, CV_8UC3);
  cv::randu(background, 0, 256);
  CompositorSettings settings;
  settings.padding = Padding::kEdge;
  EXPECT_STREQ(toString(settings.padding), "edge");
  const Compositor compositor(settings);
  cv::Mat out(96, 128, CV_8UC3);
  const PixelRect crop{-32.5, -24.5, 128.0, 96.0};  // the image, widened twice about its centre
  compositor.resample(background, crop, out);
  cv::Mat expected;
  cv::copyMakeBorder(background, expected, 24, 24, 32, 32, cv::BORDER_REPLICATE);
  int worst = 0;
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      for (int c = 0; c < 3; ++c) {
        worst =
            std::max(worst, std::abs(out.at<cv::Vec3b>(y, x)[c] - expected.at<cv::Vec3b>(y, x)[c]));
      }
    }
  }
  EXPECT_LE(worst, 1) << "a one-to-one crop, within a level";
  EXPECT_EQ(out.at<cv::Vec3b>(0, 0), background.at<cv::Vec3b>(0, 0));
  EXPECT_EQ(out.at<cv::Vec3b>(95, 127), background.at<cv::Vec3b>(47, 63));
}

// Exact bilinear interpolation in double precision, border colour past the
// image: what the fixed-point resample must match within a level.
cv::Vec3b bilinearReference(const cv::Mat& src, double u, double v, const cv::Vec3b& border) {
  const double x0 = std::floor(u);
  const double y0 = std::floor(v);
  const double a = u - x0;
  const double b = v - y0;
  const auto at = [&](double x, double y) {
    if (x < 0 || y < 0 || x >= src.cols || y >= src.rows) return border;
    return src.at<cv::Vec3b>(static_cast<int>(y), static_cast<int>(x));
  };
  cv::Vec3b out;
  for (int c = 0; c < 3; ++c) {
    const double value = (1 - b) * ((1 - a) * at(x0, y0)[c] + a * at(x0 + 1, y0)[c]) +
                         b * ((1 - a) * at(x0, y0 + 1)[c] + a * at(x0 + 1, y0 + 1)[c]);
    out[c] = cv::saturate_cast<uchar>(value);
  }
  return out;
}

TEST(Compositor, ResampleIsBilinearWithinOneLevel) {
  cv::Mat background(120, 160, CV_8UC3);
  cv::RNG rng(11);
  rng.fill(background, cv::RNG::UNIFORM, 0, 256);  // the hardest case: every pixel differs
  CompositorSettings settings;
  settings.border = {7, 130, 250};
  const Compositor compositor(settings);
  struct Case {
    PixelRect crop;
    cv::Size out;
  };
  const Case cases[] = {
      {{-0.5, -0.5, 160, 120}, {160, 120}},              // identity
      {{30.3, 20.7, 160 / 2.7, 120 / 2.7}, {320, 180}},  // zoom 2.7 off centre, other aspect
      {{-12.25, 90.6, 64.0, 48.0}, {97, 61}},            // past the left and bottom edges
      {{10.1, 5.9, 150.0, 110.0}, {61, 47}},             // shrinking
      {{200.0, -80.0, 20.0, 20.0}, {16, 16}},            // wholly outside: border only
  };
  for (const Case& c : cases) {
    cv::Mat out(c.out, CV_8UC3);
    compositor.resample(background, c.crop, out);
    const double sx = c.crop.width / c.out.width;
    const double sy = c.crop.height / c.out.height;
    int worst = 0;
    for (int y = 0; y < out.rows; ++y) {
      for (int x = 0; x < out.cols; ++x) {
        const cv::Vec3b expected = bilinearReference(background, c.crop.x + (x + 0.5) * sx,
                                                     c.crop.y + (y + 0.5) * sy, settings.border);
        for (int k = 0; k < 3; ++k) {
          worst = std::max(worst, std::abs(out.at<cv::Vec3b>(y, x)[k] - expected[k]));
        }
      }
    }
    EXPECT_LE(worst, 1) << "crop " << c.crop.x << "," << c.crop.y << " " << c.crop.width << "x"
                        << c.crop.height << " to " << c.out.width << "x" << c.out.height;
  }
}

TEST(Compositor, TheRobotHidesLinesBehindItAndNotThoseInFront) {
  const cv::Mat background(100, 100, CV_8UC3, cv::Scalar(0, 0, 0));
  RobotLayer robot;
  robot.colour = cv::Mat(100, 100, CV_8UC3, cv::Scalar(0, 0, 255));
  robot.alpha = cv::Mat(100, 100, CV_32FC1, cv::Scalar(0));
  robot.depth = cv::Mat(100, 100, CV_32FC1, cv::Scalar(INFINITY));
  robot.alpha(cv::Rect(20, 20, 60, 60)).setTo(1.0f);
  robot.depth(cv::Rect(20, 20, 60, 60)).setTo(5.0f);
  robot.bounds = cv::Rect(20, 20, 60, 60);
  LineLayer lines;
  lines.clear(100, 100);
  lines.colour.setTo(cv::Scalar(0, 255, 0));
  lines.alpha(cv::Rect(0, 30, 100, 5)).setTo(1.0f);  // behind the robot
  lines.depth(cv::Rect(0, 30, 100, 5)).setTo(6.0f);
  lines.alpha(cv::Rect(0, 60, 100, 5)).setTo(1.0f);  // in front of it
  lines.depth(cv::Rect(0, 60, 100, 5)).setTo(4.0f);
  lines.bounds = cv::Rect(0, 30, 100, 35);
  cv::Mat out(100, 100, CV_8UC3);
  Compositor compositor;
  compositor.compose(background, {-0.5, -0.5, 100, 100}, &robot, &lines, nullptr, out);
  EXPECT_EQ(out.at<cv::Vec3b>(32, 50), cv::Vec3b(0, 0, 255));  // robot over the far line
  EXPECT_EQ(out.at<cv::Vec3b>(32, 10), cv::Vec3b(0, 255, 0));  // the line beside the robot
  EXPECT_EQ(out.at<cv::Vec3b>(62, 50), cv::Vec3b(0, 255, 0));  // the near line over the robot
  EXPECT_EQ(out.at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(out.at<cv::Vec3b>(5, 5), cv::Vec3b(0, 0, 0));
}

// A square "robot" at depth 5 and a square ghost (at half resolution) that
// overlaps it, nearer (depth 4) or farther (depth 6).
struct GhostScene {
  RobotLayer robot;
  RobotLayer ghost;
  GhostScene(float ghost_depth) {
    robot.colour = cv::Mat(100, 100, CV_8UC3, cv::Scalar(0, 0, 200));
    robot.alpha = cv::Mat(100, 100, CV_32FC1, cv::Scalar(0));
    robot.depth = cv::Mat(100, 100, CV_32FC1, cv::Scalar(INFINITY));
    robot.id = cv::Mat(100, 100, CV_32SC1, cv::Scalar(0));
    robot.alpha(cv::Rect(40, 40, 40, 40)).setTo(1.0f);
    robot.depth(cv::Rect(40, 40, 40, 40)).setTo(5.0f);
    robot.id(cv::Rect(40, 40, 40, 40)).setTo(1);
    robot.bounds = cv::Rect(40, 40, 40, 40);
    ghost.colour = cv::Mat(50, 50, CV_8UC3, cv::Scalar(100, 100, 100));
    ghost.alpha = cv::Mat(50, 50, CV_32FC1, cv::Scalar(0));
    ghost.depth = cv::Mat(50, 50, CV_32FC1, cv::Scalar(INFINITY));
    ghost.alpha(cv::Rect(10, 10, 20, 20)).setTo(1.0f);  // output pixels 20..59
    ghost.depth(cv::Rect(10, 10, 20, 20)).setTo(ghost_depth);
    ghost.bounds = cv::Rect(10, 10, 20, 20);
  }
};

TEST(Compositor, GhostMergesByDepthWithItsOpacityAndTint) {
  const GhostLook look{GhostStyle::kTranslucent, 0.25f, cv::Vec3b(0, 255, 0), 0.5f};
  GhostScene near(4.0f);
  mergeGhost(near.ghost, 2, look, near.robot);
  // Ghost only: its colour half-tinted (50, 177.5, 50) at alpha 0.25.
  EXPECT_FLOAT_EQ(near.robot.alpha.at<float>(25, 25), 0.25f);
  EXPECT_EQ(near.robot.colour.at<cv::Vec3b>(25, 25), cv::Vec3b(50, 178, 50));
  EXPECT_EQ(near.robot.id.at<int>(25, 25), 0);
  // The nearer ghost over the robot: A = 1, C = 0.25 ghost + 0.75 robot.
  EXPECT_FLOAT_EQ(near.robot.alpha.at<float>(50, 50), 1.0f);
  EXPECT_EQ(near.robot.colour.at<cv::Vec3b>(50, 50), cv::Vec3b(12, 44, 162));  // halves to even
  EXPECT_FLOAT_EQ(near.robot.depth.at<float>(50, 50), 4.0f);
  // The robot where the ghost is not, and the bounds now cover both.
  EXPECT_EQ(near.robot.colour.at<cv::Vec3b>(70, 70), cv::Vec3b(0, 0, 200));
  EXPECT_EQ(near.robot.bounds, cv::Rect(20, 20, 60, 60));

  GhostScene far(6.0f);
  mergeGhost(far.ghost, 2, look, far.robot);
  EXPECT_EQ(far.robot.colour.at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 200));  // hidden
  EXPECT_FLOAT_EQ(far.robot.depth.at<float>(50, 50), 5.0f);
  EXPECT_FLOAT_EQ(far.robot.alpha.at<float>(25, 25), 0.25f);  // still beside it
}

TEST(Compositor, GhostOutlineIsItsSilhouetteOnly) {
  GhostScene scene(6.0f);
  mergeGhost(scene.ghost, 2, {GhostStyle::kOutline, 0.3f, cv::Vec3b(255, 255, 255), 0.5f},
             scene.robot);
  // Ghost pixel (10, 10) is a corner: output pixels 20..21 are opaque white.
  EXPECT_FLOAT_EQ(scene.robot.alpha.at<float>(20, 20), 1.0f);
  EXPECT_EQ(scene.robot.colour.at<cv::Vec3b>(21, 30), cv::Vec3b(255, 255, 255));
  EXPECT_FLOAT_EQ(scene.robot.alpha.at<float>(30, 30), 0.0f);  // inside: nothing
  EXPECT_EQ(scene.robot.colour.at<cv::Vec3b>(50, 50), cv::Vec3b(0, 0, 200));
  EXPECT_THROW(mergeGhost(scene.ghost, 0, {}, scene.robot), std::invalid_argument);
  EXPECT_THROW(mergeGhost(scene.ghost, 1, {}, scene.robot), std::invalid_argument);  // too small
}

// The HUD paints text where each part belongs: the status and label in a
// darkened band at the top, the alarm in red at the bottom, the warning
// above it; nothing elsewhere.
TEST(Compositor, HudPaintsEachPartInItsPlace) {
  const cv::Mat background(480, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  Compositor compositor;
  const auto composed = [&](const HudText& hud) {
    cv::Mat out(480, 640, CV_8UC3);
    compositor.compose(background, {-0.5, -0.5, 640, 480}, nullptr, nullptr, &hud, out);
    return out;
  };
  const auto changed = [](const cv::Mat& a, const cv::Mat& b, const cv::Rect& where) {
    cv::Mat diff, grey;
    cv::absdiff(a(where), b(where), diff);
    cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
    return cv::countNonZero(grey);
  };
  const auto red = [](const cv::Mat& image) {
    cv::Mat mask;
    cv::inRange(image, cv::Scalar(0, 0, 200), cv::Scalar(60, 60, 255), mask);
    return cv::countNonZero(mask);
  };
  const HudText status{"background 5.5 s old   pose 0.40 s old   zoom 1.80x", "paper-spir", "", "",
                       ""};
  HudText longer = status;
  longer.status = "background 5.5 s old   pose 0.40 s old, predicted +0.52 s   zoom 1.80x";
  HudText alarmed = status;
  alarmed.alarm = "STALE";
  HudText warned = status;
  warned.warning = "robot may be out of view";
  const cv::Mat plain = composed(status);
  // The band is darkened behind the text: 90 * 0.45 = 40.
  EXPECT_EQ(plain.at<cv::Vec3b>(28, 635), cv::Vec3b(40, 40, 40));
  EXPECT_EQ(plain.at<cv::Vec3b>(200, 320), cv::Vec3b(90, 90, 90));
  EXPECT_GT(changed(plain, composed(longer), {0, 0, 640, 30}), 50);  // the top line's text
  EXPECT_EQ(changed(plain, composed(longer), {0, 40, 640, 440}), 0);
  EXPECT_EQ(red(plain), 0);
  EXPECT_GT(red(composed(alarmed)), 200);  // the red STALE banner
  EXPECT_EQ(changed(plain, composed(alarmed), {0, 0, 640, 400}), 0);
  EXPECT_GT(changed(plain, composed(warned), {0, 400, 640, 80}), 50);
  // An empty HUD paints nothing at all.
  EXPECT_EQ(changed(background, composed(HudText{}), {0, 0, 640, 480}), 0);
}

TEST(Compositor, WaitingScreenSaysWhatIsMissing) {
  cv::Mat screen(240, 320, CV_8UC3, cv::Scalar(0, 128, 255));
  paintWaitingScreen("waiting for images", screen);
  EXPECT_EQ(screen.size(), cv::Size(320, 240));
  EXPECT_EQ(screen.at<cv::Vec3b>(10, 10), cv::Vec3b(40, 40, 40));
  cv::Mat text;
  cv::inRange(screen, cv::Scalar(100, 100, 100), cv::Scalar(255, 255, 255), text);
  EXPECT_GT(cv::countNonZero(text(cv::Rect(0, 100, 320, 40))), 50);  // the message, mid-height
  EXPECT_EQ(cv::countNonZero(text(cv::Rect(0, 0, 320, 80))), 0);
}

TEST(Compositor, WritesIntoTheCallersBufferBgrOrBgra) {
  const cv::Mat background(480, 640, CV_8UC3, cv::Scalar(10, 20, 30));
  Compositor compositor;
  cv::Mat bgr(240, 320, CV_8UC3);
  const uchar* data = bgr.data;
  for (int i = 0; i < 3; ++i)
    compositor.compose(background, {-0.5, -0.5, 640, 480}, nullptr, nullptr, nullptr, bgr);
  EXPECT_EQ(bgr.data, data);
  cv::Mat bgra(240, 320, CV_8UC4);
  const uchar* data4 = bgra.data;
  compositor.compose(background, {-0.5, -0.5, 640, 480}, nullptr, nullptr, nullptr, bgra);
  EXPECT_EQ(bgra.data, data4);
  EXPECT_EQ(bgra.at<cv::Vec4b>(100, 100), cv::Vec4b(10, 20, 30, 255));
  cv::Mat wrong(240, 320, CV_32FC3);
  EXPECT_THROW(
      compositor.compose(background, {-0.5, -0.5, 640, 480}, nullptr, nullptr, nullptr, wrong),
      std::invalid_argument);
}

// The whole raster path on a fixed scene: textured ground, the built-in UGV
// with its front wheels steered, solid axle lines and dashed paths, the HUD.
// Compared with tests/data/golden/ugv_composite.png: mean absolute difference
// below 0.5 / 255 and fewer than 0.1 % of pixels off by more than 24 (room for
// Embree's CPU-specific code paths at silhouette pixels).
// SPIR_UPDATE_GOLDEN=1 rewrites the file.
TEST(Compositor, GoldenUgvComposite) {
  cv::Mat background(480, 640, CV_8UC3);
  for (int y = 0; y < 480; ++y) {
    for (int x = 0; x < 640; ++x) {
      const bool sky = y < 170;
      const bool check = ((x / 40) + (y / 40)) % 2 == 0;
      background.at<cv::Vec3b>(y, x) =
          sky ? cv::Vec3b(230, 190, 150) : (check ? cv::Vec3b(90, 110, 95) : cv::Vec3b(70, 85, 75));
    }
  }
  RayCaster caster(defaultRobotModel());
  caster.setPartTransforms(steeredPartTransforms(caster.model(), 0.3, 0.24));
  // Camera 4 m behind and 1.6 m above the robot, looking at it.
  const Eigen::Vector3d eye(-4.0, 0.8, 1.6);
  const Eigen::Vector3d f = (Eigen::Vector3d(0.8, 0.0, 0.3) - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  robot_T_camera.linear() << r, f.cross(r), f;
  robot_T_camera.translation() = eye;
  const PixelRect crop{80, 60, 480, 360};
  const CameraModel camera = kBase.cropped(crop, 640, 480);
  RobotLayer robot;
  caster.render(camera, robot_T_camera, {}, robot);
  LineLayer lines;
  lines.clear(640, 480);
  LineStyle axle;
  axle.colour = {0, 220, 255};
  LineStyle path;
  path.colour = {255, 200, 0};
  path.pattern = LinePattern::kDashed;
  // The guide-line construction for a left turn about the centre (0, 3.2):
  // each front wheel's axle line runs to the centre, its path is an arc about it.
  const Eigen::Vector3d centre(0.0, 3.2, 0.0);
  std::vector<Polyline3> polylines;
  for (double side : {0.3, -0.3}) {
    const Eigen::Vector3d wheel(1.0, side, 0.0);
    const Eigen::Vector3d towards = (centre - wheel).normalized();
    polylines.push_back({{wheel - 0.4 * towards, centre}, axle});
    Polyline3 arc{{}, path};
    for (int i = 0; i <= 40; ++i) {
      arc.points.push_back(centre + Eigen::AngleAxisd(0.03 * i, Eigen::Vector3d::UnitZ()) *
                                        (wheel - centre));
    }
    polylines.push_back(arc);
  }
  drawLines(camera, robot_T_camera.inverse(), polylines, lines);
  const HudText hud{"background 1.9 s old   pose 0.50 s old   zoom 1.33x",
                    "paper-spir  images 12  rejected 0", "", "", ""};
  cv::Mat out(480, 640, CV_8UC3);
  Compositor compositor;
  compositor.compose(background, crop, &robot, &lines, &hud, out);

  const std::filesystem::path golden =
      std::filesystem::path(SPIR_TEST_DATA_DIR) / "golden" / "ugv_composite.png";
  if (std::getenv("SPIR_UPDATE_GOLDEN")) cv::imwrite(golden.string(), out);
  const cv::Mat expected = cv::imread(golden.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(expected.empty()) << golden
                                 << " is missing; run this test with SPIR_UPDATE_GOLDEN=1";
  cv::Mat diff;
  cv::absdiff(out, expected, diff);
  const double mean = cv::mean(diff)[0];
  cv::Mat grey;
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  const int off = cv::countNonZero(grey > 24);
  if (mean >= 0.5 || off >= 307) {
    cv::imwrite((test::scratchPath("ugv_composite_actual.png")).string(), out);
  }
  EXPECT_LT(mean, 0.5) << "actual image written to /tmp/ugv_composite_actual.png";
  EXPECT_LT(off, 307);  // 0.1 % of 640 x 480
}

}  // namespace
}  // namespace spir
