#include "spir/engine/zoom.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace spir {
namespace {

const Eigen::AlignedBox3d kBody(Eigen::Vector3d(-0.3, -0.35, 0.0), Eigen::Vector3d(1.3, 0.35, 0.7));
constexpr double kHeight = 0.7;

CameraModel camera() {
  return CameraModel::fromVerticalFov(640, 480, 60.0 * M_PI / 180.0);
}
Pose3 mount() {
  return poseFromXyzRpy({1.0, 0.0, 1.1}, {0.0, 0.2, 0.0}) * bodyToOptical();
}

// The robot's on-screen height in the output image: the vertical extent of
// its projected body box.
double screenHeight(const Zoom& zoom, const Pose3& camera_T_robot) {
  double lo = 1e18;
  double hi = -1e18;
  for (int i = 0; i < 8; ++i) {
    const auto p = zoom.output.project(
        camera_T_robot * kBody.corner(static_cast<Eigen::AlignedBox3d::CornerType>(i)));
    EXPECT_TRUE(p.has_value());
    lo = std::min(lo, p->y());
    hi = std::max(hi, p->y());
  }
  return hi - lo;
}

TEST(Zoom, FieldOfViewAndFactorMatchHandComputedValues) {
  // h = 0.7 m, d = 6 m, k = 0.25: tan(theta / 2) = 0.7 / 3.
  EXPECT_NEAR(zoomFieldOfView(0.7, 6.0, 0.25), 2.0 * std::atan(0.7 / 3.0), 1e-15);
  EXPECT_NEAR(zoomFieldOfView(0.7, 6.0, 0.25), 0.4584639, 1e-6);
  // theta0 = 60 deg: s = tan(30 deg) / (0.7 / 3) = 2.474358...
  EXPECT_NEAR(zoomFactor(M_PI / 3.0, zoomFieldOfView(0.7, 6.0, 0.25)), 2.474358, 1e-6);
  EXPECT_NEAR(zoomFactor(0.5, 0.5), 1.0, 1e-15);
}

// A camera looking straight at the robot's body centre from depth d.
Pose3 robotAhead(double depth) {
  // camera_T_robot puts body.center() at (0, 0, depth): optical z forward.
  Pose3 camera_T_robot = bodyToOptical().inverse();
  camera_T_robot.translation() =
      Eigen::Vector3d(0, 0, depth) - camera_T_robot.linear() * kBody.center();
  return camera_T_robot;
}

TEST(Zoom, PaperModeCropsAboutTheImageCentre) {
  const ZoomSettings settings{ZoomMode::kPaper, 0.25, 4.0, true, ZoomDistance::kDepth};
  const Zoom zoom = computeZoom(camera(), robotAhead(6.0), kBody, kHeight, settings, 640, 480);
  EXPECT_NEAR(zoom.d, 6.0, 1e-12);
  EXPECT_NEAR(zoom.s, 2.474358, 1e-6);
  EXPECT_FALSE(zoom.clamped);
  EXPECT_NEAR(zoom.theta, 0.4584639, 1e-6);
  EXPECT_NEAR(zoom.crop.width, 640 / zoom.s, 1e-9);
  EXPECT_NEAR(zoom.crop.height, 480 / zoom.s, 1e-9);
  EXPECT_NEAR(zoom.crop.x + zoom.crop.width / 2, 319.5, 1e-9);
  EXPECT_NEAR(zoom.crop.y + zoom.crop.height / 2, 239.5, 1e-9);
  EXPECT_NEAR(zoom.output.fy(), camera().fy() * zoom.s, 1e-9);
  EXPECT_NEAR(zoom.output.cx(), 319.5, 1e-9);
  EXPECT_NEAR(zoom.output.verticalFov(), zoom.theta, 1e-12);
  // The robot fills k of the view height: a flat object of height h at depth d
  // spans k * H pixels.
  const auto top = zoom.output.project({0, -kHeight / 2, 6.0});
  const auto bottom = zoom.output.project({0, kHeight / 2, 6.0});
  EXPECT_NEAR((bottom->y() - top->y()) / 480.0, 0.25, 1e-9);
}

TEST(Zoom, FactorIsClampedToSMinAndSMax) {
  ZoomSettings settings{ZoomMode::kPaper, 0.25, 2.0, true};
  settings.s_min = 1.0;  // the paper's rule: never past the image
  const Zoom far = computeZoom(camera(), robotAhead(30.0), kBody, kHeight, settings, 640, 480);
  EXPECT_DOUBLE_EQ(far.s, 2.0);
  EXPECT_TRUE(far.clamped);
  const Zoom near = computeZoom(camera(), robotAhead(1.0), kBody, kHeight, settings, 640, 480);
  EXPECT_DOUBLE_EQ(near.s, 1.0);
  EXPECT_TRUE(near.clamped);
  EXPECT_FALSE(near.padded);
  settings.s_min = 0.5;
  const Zoom closer = computeZoom(camera(), robotAhead(0.5), kBody, kHeight, settings, 640, 480);
  EXPECT_DOUBLE_EQ(closer.s, 0.5);
  EXPECT_TRUE(closer.clamped);
  // Behind the camera: no zoom, flagged.
  Pose3 behind = robotAhead(5.0);
  behind.translation().z() = -5.0;
  const Zoom back = computeZoom(camera(), behind, kBody, kHeight, settings, 640, 480);
  EXPECT_DOUBLE_EQ(back.s, 1.0);
  EXPECT_TRUE(back.clamped);
  EXPECT_DOUBLE_EQ(back.d, 0.0);
}

// Too close for the image's own field of view: the view widens past the
// image (s < 1, padded) and the robot keeps k of the view's height; paper
// mode stays centred, robot-centred keeps the whole image inside the crop.
TEST(Zoom, BelowOneWidensPastTheImageAndKeepsTheHeight) {
  for (const ZoomMode mode : {ZoomMode::kPaper, ZoomMode::kRobotCentred}) {
    const ZoomSettings settings{mode, 0.25, 4.0, true};
    Pose3 near = robotAhead(1.2);
    near.translation().x() += 0.2;  // a little right of the axis
    const Zoom zoom = computeZoom(camera(), near, kBody, kHeight, settings, 640, 480);
    EXPECT_LT(zoom.s, 1.0) << toString(mode);
    EXPECT_GT(zoom.s, settings.s_min);
    EXPECT_FALSE(zoom.clamped);
    EXPECT_TRUE(zoom.padded);
    EXPECT_NEAR(zoom.crop.width, 640.0 / zoom.s, 1e-9);
    EXPECT_LE(zoom.crop.x, -0.5);
    EXPECT_GE(zoom.crop.x + zoom.crop.width, 639.5);
    EXPECT_LE(zoom.crop.y, -0.5);
    EXPECT_GE(zoom.crop.y + zoom.crop.height, 479.5);
    // The apparent distance makes the box's projected height k of the view.
    EXPECT_NEAR(screenHeight(zoom, near) / 480.0, 0.25, 1e-9) << toString(mode);
  }
  // A crop inside the image is not padded, however near its edge.
  const Zoom inside = computeZoom(camera(), robotAhead(6.0), kBody, kHeight, {}, 640, 480);
  EXPECT_GT(inside.s, 1.0);
  EXPECT_FALSE(inside.padded);
}

// Given an outline, the zoom holds the outline's projected height at k of
// the view (the box is then only the fallback).
TEST(Zoom, OutlineSetsTheApparentDistance) {
  const ZoomSettings settings{ZoomMode::kPaper, 0.25, 8.0, true};
  // A lower, narrower shape inside the box: a ridge along the body.
  const std::vector<Eigen::Vector3d> outline = {
      {-0.3, 0.0, 0.0}, {1.3, 0.0, 0.0}, {0.5, -0.2, 0.35}, {0.5, 0.2, 0.35}};
  for (const double depth : {1.5, 3.0, 9.0}) {
    const Pose3 at = robotAhead(depth);
    const Zoom zoom = computeZoom(camera(), at, kBody, kHeight, settings, 640, 480, outline);
    double lo = 1e18;
    double hi = -1e18;
    for (const Eigen::Vector3d& p : outline) {
      const Eigen::Vector2d px = *zoom.output.project(at * p);
      lo = std::min(lo, px.y());
      hi = std::max(hi, px.y());
    }
    EXPECT_NEAR((hi - lo) / 480.0, 0.25, 1e-9) << depth << " m";
    const Zoom boxed = computeZoom(camera(), at, kBody, kHeight, settings, 640, 480);
    EXPECT_GT(zoom.s, boxed.s) << depth << " m";  // the ridge looks smaller: more zoom
  }
  // An outline point behind the camera: the box decides, as without one.
  std::vector<Eigen::Vector3d> behind = outline;
  behind.push_back({-50.0, 0.0, 0.0});
  const Pose3 at = robotAhead(3.0);
  EXPECT_DOUBLE_EQ(computeZoom(camera(), at, kBody, kHeight, settings, 640, 480, behind).s,
                   computeZoom(camera(), at, kBody, kHeight, settings, 640, 480).s);
}

TEST(Zoom, OffModeIsTheUnzoomedView) {
  const ZoomSettings settings{ZoomMode::kOff, 0.25, 4.0, true};
  const Zoom zoom = computeZoom(camera(), robotAhead(6.0), kBody, kHeight, settings, 640, 480);
  EXPECT_DOUBLE_EQ(zoom.s, 1.0);
  EXPECT_EQ(zoom.output, camera());
  EXPECT_EQ(zoom.crop, (PixelRect{-0.5, -0.5, 640, 480}));
}

TEST(Zoom, OutputAspectTakesTheLargestCentredCrop) {
  const ZoomSettings settings{ZoomMode::kOff, 0.25, 4.0, true};
  const Zoom wide = computeZoom(camera(), robotAhead(6.0), kBody, kHeight, settings, 1280, 720);
  EXPECT_DOUBLE_EQ(wide.crop.width, 640.0);
  EXPECT_DOUBLE_EQ(wide.crop.height, 360.0);
  EXPECT_DOUBLE_EQ(wide.crop.y, 59.5);
  EXPECT_NEAR(wide.output.fx(), camera().fx() * 2.0, 1e-9);
  EXPECT_NEAR(wide.theta0, 2.0 * std::atan(180.0 / camera().fy()), 1e-12);
}

TEST(Zoom, RobotCentredCropFollowsTheRobotAndStaysInside) {
  ZoomSettings settings{ZoomMode::kRobotCentred, 0.25, 4.0, true};
  Pose3 offset = robotAhead(6.0);
  offset.translation().x() += 1.0;  // robot to the right of the optical axis
  const Zoom zoom = computeZoom(camera(), offset, kBody, kHeight, settings, 640, 480);
  const Eigen::Vector2d robot = *camera().project(offset * kBody.center());
  EXPECT_NEAR(zoom.crop.x + zoom.crop.width / 2, robot.x(), 1e-9);
  EXPECT_NEAR(zoom.crop.y + zoom.crop.height / 2, robot.y(), 1e-9);
  // The robot projects to the output's centre, and its size rule still holds.
  const Eigen::Vector2d centre = *zoom.output.project(offset * kBody.center());
  EXPECT_NEAR(centre.x(), 319.5, 1e-6);
  EXPECT_NEAR(centre.y(), 239.5, 1e-6);
  const Zoom paper =
      computeZoom(camera(), offset, kBody, kHeight, {ZoomMode::kPaper, 0.25, 4.0, true}, 640, 480);
  EXPECT_DOUBLE_EQ(zoom.s, paper.s);
  // Near the edge, the clamped crop stays inside the image; the padded one does not.
  Pose3 edge = robotAhead(6.0);
  edge.translation().x() += 3.0;
  const Zoom clamped = computeZoom(camera(), edge, kBody, kHeight, settings, 640, 480);
  EXPECT_LE(clamped.crop.x + clamped.crop.width, 639.5 + 1e-9);
  EXPECT_GE(clamped.crop.x, -0.5 - 1e-9);
  settings.clamp_to_image = false;
  const Zoom padded = computeZoom(camera(), edge, kBody, kHeight, settings, 640, 480);
  EXPECT_GT(padded.crop.x + padded.crop.width, 639.5);
}

// The paper's point: across a background switch the CG robot keeps its size
// with zoom on, and jumps with zoom off. The robot drives along +x; just
// before the switch the background was captured 14 m back, just after it,
// 6 m back (a new record arrived), the robot having moved 2 cm.
TEST(Zoom, RobotHeightIsConstantAcrossASwitchWithZoomOn) {
  const Pose3 world_T_camera_old = planarPose(-4.0, 0.0, 0.0) * mount();
  const Pose3 world_T_camera_new = planarPose(4.0, 0.0, 0.0) * mount();
  const Pose3 before = planarPose(9.99, 0.0, 0.0);
  const Pose3 after = planarPose(10.01, 0.0, 0.0);
  const Pose3 old_T_before = world_T_camera_old.inverse() * before;
  const Pose3 new_T_after = world_T_camera_new.inverse() * after;

  const ZoomSettings on{ZoomMode::kPaper, 0.25, 6.0, true};
  const Zoom zoom_before = computeZoom(camera(), old_T_before, kBody, kHeight, on, 640, 480);
  const Zoom zoom_after = computeZoom(camera(), new_T_after, kBody, kHeight, on, 640, 480);
  ASSERT_FALSE(zoom_before.clamped);
  ASSERT_FALSE(zoom_after.clamped);
  const double h_before = screenHeight(zoom_before, old_T_before);
  const double h_after = screenHeight(zoom_after, new_T_after);
  const double change_on = std::abs(h_after - h_before) / h_before;
  EXPECT_LT(change_on, 0.02) << "zoom on: " << h_before << " px -> " << h_after << " px";
  EXPECT_NEAR(h_before / 480.0, 0.25, 0.005);  // k of the view height

  const ZoomSettings off{ZoomMode::kOff, 0.25, 6.0, true};
  const double g_before = screenHeight(
      computeZoom(camera(), old_T_before, kBody, kHeight, off, 640, 480), old_T_before);
  const double g_after =
      screenHeight(computeZoom(camera(), new_T_after, kBody, kHeight, off, 640, 480), new_T_after);
  const double change_off = std::abs(g_after - g_before) / g_before;
  EXPECT_GT(change_off, 0.5) << "zoom off: " << g_before << " px -> " << g_after << " px";
  // The paper's literal depth: right from afar, off up close (documented in zoom.h).
  ZoomSettings depth = on;
  depth.distance = ZoomDistance::kDepth;
  const double d_before = screenHeight(
      computeZoom(camera(), old_T_before, kBody, kHeight, depth, 640, 480), old_T_before);
  const double d_after = screenHeight(
      computeZoom(camera(), new_T_after, kBody, kHeight, depth, 640, 480), new_T_after);
  const double change_depth = std::abs(d_after - d_before) / d_before;
  EXPECT_GT(change_depth, 0.1);
  RecordProperty("height_change_zoom_on_percent", std::to_string(100 * change_on));
  RecordProperty("height_change_zoom_off_percent", std::to_string(100 * change_off));
  std::printf(
      "robot height across the switch: zoom on %.1f -> %.1f px (%.2f %%), "
      "zoom on with depth d %.1f -> %.1f px (%.1f %%), zoom off %.1f -> %.1f px (%.1f %%)\n",
      h_before, h_after, 100 * change_on, d_before, d_after, 100 * change_depth, g_before, g_after,
      100 * change_off);
}

// From afar the two ways of measuring d agree: a switch from 40 m to 30 m
// keeps the height within 2 % with the paper's depth as well (measured at
// 15 m -> 11 m it is 3.3 % off, hence kApparent by default).
TEST(Zoom, PaperDepthKeepsTheHeightFromAfar) {
  const Pose3 robot_before = planarPose(40.99, 0.0, 0.0);
  const Pose3 robot_after = planarPose(41.01, 0.0, 0.0);
  const Pose3 old_T = (planarPose(0.0, 0, 0) * mount()).inverse() * robot_before;
  const Pose3 new_T = (planarPose(10.0, 0, 0) * mount()).inverse() * robot_after;
  ZoomSettings depth{ZoomMode::kPaper, 0.05, 6.0, true, ZoomDistance::kDepth};
  const Zoom a = computeZoom(camera(), old_T, kBody, kHeight, depth, 640, 480);
  const Zoom b = computeZoom(camera(), new_T, kBody, kHeight, depth, 640, 480);
  ASSERT_FALSE(a.clamped);
  ASSERT_FALSE(b.clamped);
  const double ha = screenHeight(a, old_T);
  const double hb = screenHeight(b, new_T);
  EXPECT_LT(std::abs(hb - ha) / ha, 0.02) << ha << " px -> " << hb << " px";
  EXPECT_GT(a.d, b.d + 9.5);  // 10 m apart along the ground, 9.8 m in depth
}

TEST(Zoom, RejectsBadSettings) {
  EXPECT_THROW(computeZoom(camera(), robotAhead(6), kBody, kHeight,
                           {ZoomMode::kPaper, 1.0, 4.0, true}, 640, 480),
               std::invalid_argument);
  EXPECT_THROW(computeZoom(camera(), robotAhead(6), kBody, kHeight,
                           {ZoomMode::kPaper, 0.25, 0.5, true}, 640, 480),
               std::invalid_argument);
  for (const double s_min : {0.0, -0.5, 1.5, std::nan("")}) {
    ZoomSettings bad;
    bad.s_min = s_min;
    EXPECT_THROW(validate(bad), std::invalid_argument) << s_min;
  }
  EXPECT_THROW(computeZoom(camera(), robotAhead(6), kBody, 0.0, {}, 640, 480),
               std::invalid_argument);
  EXPECT_THROW(computeZoom(camera(), robotAhead(6), kBody, kHeight, {}, 0, 480),
               std::invalid_argument);
}

}  // namespace
}  // namespace spir

namespace spir {
namespace {

TEST(HeightSteadiness, CoefficientOfVariationAndSwitchJumps) {
  HeightSteadiness steady;
  EXPECT_EQ(steady.cv(), 0.0);  // nothing measured
  for (int i = 0; i < 10; ++i) steady.add(40.0, 7);
  EXPECT_EQ(steady.frames(), 10u);
  EXPECT_DOUBLE_EQ(steady.meanPx(), 40.0);
  EXPECT_DOUBLE_EQ(steady.cv(), 0.0);
  EXPECT_EQ(steady.switches(), 0u);

  // 10 and 20 alternating: mean 15, standard deviation 5; every frame has
  // its own background, so each after the first is a switch, the jumps
  // alternating 100 % and 50 %.
  HeightSteadiness jumpy;
  for (int i = 0; i < 10; ++i) jumpy.add(i % 2 == 0 ? 10.0 : 20.0, static_cast<std::uint64_t>(i));
  EXPECT_DOUBLE_EQ(jumpy.meanPx(), 15.0);
  EXPECT_NEAR(jumpy.cv(), 5.0 / 15.0, 1e-12);
  EXPECT_EQ(jumpy.switches(), 9u);
  EXPECT_NEAR(jumpy.meanSwitchJump(), (5 * 1.0 + 4 * 0.5) / 9.0, 1e-12);

  // Heights that are no measurement are ignored.
  jumpy.add(0.0, 100);
  jumpy.add(std::nan(""), 101);
  EXPECT_EQ(jumpy.frames(), 10u);
  EXPECT_EQ(jumpy.switches(), 9u);
  // A switch is counted between measured frames: frames on background 9
  // that were not measured (the robot cut by the border) do not hide it.
  jumpy.add(10.0, 12);
  EXPECT_EQ(jumpy.switches(), 10u);
}

TEST(HeightSteadiness, MedianAndExtremesAgainstIt) {
  HeightSteadiness none;
  EXPECT_EQ(none.medianPx(), 0.0);
  EXPECT_EQ(none.maxOverMedian(), 0.0);
  HeightSteadiness odd;
  for (const double h : {50.0, 40.0, 65.0, 40.0, 45.0}) odd.add(h, 1);
  EXPECT_DOUBLE_EQ(odd.medianPx(), 45.0);
  EXPECT_DOUBLE_EQ(odd.maxOverMedian(), 65.0 / 45.0);
  EXPECT_DOUBLE_EQ(odd.minOverMedian(), 40.0 / 45.0);
  HeightSteadiness even;
  for (const double h : {10.0, 30.0, 20.0, 40.0}) even.add(h, 1);
  even.add(-1.0, 1);  // not a measurement
  EXPECT_DOUBLE_EQ(even.medianPx(), 25.0);
  EXPECT_DOUBLE_EQ(even.maxOverMedian(), 1.6);
}

}  // namespace
}  // namespace spir
