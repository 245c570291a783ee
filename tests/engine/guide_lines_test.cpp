#include "spir/engine/guide_lines.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace spir {
namespace {

Kinematics ackermann() {
  return {DriveType::kAckermann, 1.0, 0.6, 0.6};
}
Kinematics skidSteer() {
  return {DriveType::kSkidSteer, 0.512, 0.5708, 0.0};
}  // the Husky

RobotState state(double speed, double steering, double yaw_rate = 0.0) {
  RobotState s;
  s.speed = speed;
  s.steering = steering;
  s.yaw_rate = yaw_rate;
  return s;
}

const GuideLine& line(const GuideLines& lines, GuideKind kind, Wheel wheel) {
  for (const GuideLine& l : lines.lines) {
    if (l.kind == kind && l.wheel == wheel) return l;
  }
  ADD_FAILURE() << "no such line";
  return lines.lines.front();
}

double pathLength(const std::vector<Eigen::Vector3d>& points) {
  double length = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

// Distance from point p to the line through a and b (2D).
double distanceToLine(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                      const Eigen::Vector2d& b) {
  const Eigen::Vector2d d = (b - a).normalized();
  const Eigen::Vector2d v = p - a;
  return std::abs(v.x() * d.y() - v.y() * d.x());
}

TEST(GuideLines, CentreOfRotationClosedForms) {
  const CentreOfRotation left = ackermannCentre(1.0, 0.3);
  EXPECT_FALSE(left.straight);
  EXPECT_NEAR(left.radius, 1.0 / std::tan(0.3), 1e-12);
  EXPECT_NEAR(left.point_R.y(), 3.2327281437658275, 1e-12);
  EXPECT_EQ(left.point_R.x(), 0.0);
  EXPECT_LT(ackermannCentre(1.0, -0.3).radius, 0.0);
  EXPECT_TRUE(ackermannCentre(1.0, 0.0).straight);
  const CentreOfRotation skid = skidSteerCentre(0.5, 0.25);
  EXPECT_NEAR(skid.radius, 2.0, 1e-15);
  EXPECT_TRUE(skidSteerCentre(1.0, 0.0).straight);
  const CentreOfRotation spin = skidSteerCentre(0.0, 0.8);
  EXPECT_FALSE(spin.straight);
  EXPECT_EQ(spin.radius, 0.0);
  // Steering beyond the kinematic limit is clamped to it.
  EXPECT_NEAR(centreOfRotation(ackermann(), state(1, 1.2)).radius, 1.0 / std::tan(0.6), 1e-12);
}

TEST(GuideLines, BothFrontAxleLinesPassThroughTheCentre) {
  const Kinematics k = ackermann();
  const GuideLines lines = computeGuideLines(k, state(1.0, 0.35), {});
  const Eigen::Vector2d icr = lines.centre.point_R;
  for (Wheel wheel : {Wheel::kFrontLeft, Wheel::kFrontRight}) {
    const GuideLine& axle = line(lines, GuideKind::kAxleExtension, wheel);
    const Eigen::Vector2d a = axle.points_R.front().head<2>();
    const Eigen::Vector2d b = axle.points_R.back().head<2>();
    EXPECT_LT(distanceToLine(icr, a, b), 1e-12);
    EXPECT_LT(distanceToLine(wheelPosition(k, wheel), a, b), 1e-12);
    EXPECT_NEAR((b - icr).norm(), 0.0, 1e-12);  // ends at the centre
    for (const Eigen::Vector3d& p : axle.points_R) EXPECT_EQ(p.z(), 0.0);
  }
  // Ackermann: each front wheel's axle is perpendicular to its own steering
  // angle atan(L / (R -+ w/2)); the inner wheel turns more.
  const double r = lines.centre.radius;
  const auto wheelAngle = [&](Wheel wheel) {
    const Eigen::Vector2d d = icr - wheelPosition(k, wheel);
    return std::atan2(d.x(), d.y()) * -1.0;  // angle of the axle from the y axis
  };
  EXPECT_NEAR(wheelAngle(Wheel::kFrontLeft), std::atan(k.wheelbase / (r - k.track / 2)), 1e-12);
  EXPECT_NEAR(wheelAngle(Wheel::kFrontRight), std::atan(k.wheelbase / (r + k.track / 2)), 1e-12);
}

TEST(GuideLines, WheelPathsAreArcsAboutTheCentreOverTheHorizon) {
  const Kinematics k = ackermann();
  GuideLineSettings settings;
  settings.horizon_metres = 5.0;
  settings.rear_wheel_paths = true;
  const GuideLines lines = computeGuideLines(k, state(1.0, 0.3), settings);
  const Eigen::Vector2d icr = lines.centre.point_R;
  const double angle = 5.0 / lines.centre.radius;  // origin travels 5 m
  for (Wheel wheel : {Wheel::kFrontLeft, Wheel::kFrontRight, Wheel::kRearLeft, Wheel::kRearRight}) {
    const GuideLine& path = line(lines, GuideKind::kWheelPath, wheel);
    const Eigen::Vector2d start = wheelPosition(k, wheel);
    const double r = (start - icr).norm();
    EXPECT_LT((path.points_R.front().head<2>() - start).norm(), 1e-12);
    for (const Eigen::Vector3d& p : path.points_R) {
      EXPECT_NEAR((p.head<2>() - icr).norm(), r, 1e-9);  // on the circle
    }
    // The end point: the start rotated about the centre by the horizon angle.
    const Eigen::Vector2d end = icr + Eigen::Rotation2Dd(angle) * (start - icr);
    EXPECT_LT((path.points_R.back().head<2>() - end).norm(), 1e-9);
    // Smooth: no chord strays more than the tolerance from the arc.
    for (std::size_t i = 1; i < path.points_R.size(); ++i) {
      const Eigen::Vector2d mid = 0.5 * (path.points_R[i] + path.points_R[i - 1]).head<2>();
      EXPECT_LE(r - (mid - icr).norm(), settings.tolerance + 1e-12);
      EXPECT_LE((path.points_R[i] - path.points_R[i - 1]).norm(), settings.max_segment + 1e-12);
    }
    EXPECT_LE(path.points_R.size(), settings.max_points);
    EXPECT_NEAR(pathLength(path.points_R), r * angle, 0.01);
  }
}

TEST(GuideLines, StraightDrivingGivesParallelAxleLinesAndStraightPaths) {
  GuideLineSettings settings;
  settings.horizon_seconds = 3.0;  // at 1.2 m/s: 3.6 m
  const GuideLines lines = computeGuideLines(ackermann(), state(1.2, 0.0), settings);
  EXPECT_TRUE(lines.centre.straight);
  const GuideLine& left = line(lines, GuideKind::kAxleExtension, Wheel::kFrontLeft);
  const GuideLine& right = line(lines, GuideKind::kAxleExtension, Wheel::kFrontRight);
  for (const GuideLine* axle : {&left, &right}) {
    for (const auto& p : axle->points_R) EXPECT_NEAR(p.x(), 1.0, 1e-12);  // along the front axle
    EXPECT_NEAR(std::abs(axle->points_R.back().y() - axle->points_R.front().y()),
                settings.straight_axle_length + settings.axle_overhang, 1e-12);
  }
  EXPECT_GT(left.points_R.back().y(), 0.0);
  EXPECT_LT(right.points_R.back().y(), 0.0);
  const GuideLine& path = line(lines, GuideKind::kWheelPath, Wheel::kFrontLeft);
  EXPECT_NEAR(path.points_R.back().x() - path.points_R.front().x(), 3.6, 1e-12);
  for (const auto& p : path.points_R) EXPECT_NEAR(p.y(), 0.3, 1e-12);
}

TEST(GuideLines, ReversingPathsRunBackwards) {
  const GuideLines lines = computeGuideLines(ackermann(), state(-0.5, 0.3), {});
  EXPECT_TRUE(lines.reversing);
  const GuideLine& path = line(lines, GuideKind::kWheelPath, Wheel::kFrontLeft);
  // Backing up while steered left, the front swings right (clockwise about the centre).
  EXPECT_LT(path.points_R.back().x(), path.points_R.front().x());
  const Eigen::Vector2d icr = lines.centre.point_R;
  const Eigen::Vector2d a = path.points_R.front().head<2>() - icr;
  const Eigen::Vector2d b = path.points_R[1].head<2>() - icr;
  EXPECT_LT(a.x() * b.y() - a.y() * b.x(), 0.0);
}

TEST(GuideLines, HorizonNeverBelowTheMinimumLength) {
  GuideLineSettings settings;
  settings.horizon_seconds = 2.0;
  settings.min_length = 1.5;
  const GuideLines at_rest = computeGuideLines(ackermann(), state(0.0, 0.0), settings);
  EXPECT_NEAR(pathLength(line(at_rest, GuideKind::kWheelPath, Wheel::kFrontRight).points_R), 1.5,
              1e-12);
}

TEST(GuideLines, SkidSteerTurnsAboutVOverOmegaAndSpinsOnTheSpot) {
  const Kinematics k = skidSteer();
  const GuideLines turning = computeGuideLines(k, state(0.5, 0.0, 0.25), {});
  EXPECT_NEAR(turning.centre.point_R.y(), 2.0, 1e-12);
  for (Wheel wheel : {Wheel::kFrontLeft, Wheel::kFrontRight}) {
    const GuideLine& axle = line(turning, GuideKind::kAxleExtension, wheel);
    EXPECT_LT(distanceToLine(turning.centre.point_R, axle.points_R.front().head<2>(),
                             axle.points_R.back().head<2>()),
              1e-12);
  }
  const GuideLines spin = computeGuideLines(k, state(0.0, 0.0, -0.8), {});
  EXPECT_EQ(spin.centre.radius, 0.0);
  const GuideLine& path = line(spin, GuideKind::kWheelPath, Wheel::kFrontLeft);
  const double r = wheelPosition(k, Wheel::kFrontLeft).norm();
  for (const auto& p : path.points_R) EXPECT_NEAR(p.head<2>().norm(), r, 1e-9);
  // Clockwise for a negative yaw rate.
  const Eigen::Vector2d a = path.points_R[0].head<2>();
  const Eigen::Vector2d b = path.points_R[1].head<2>();
  EXPECT_LT(a.x() * b.y() - a.y() * b.x(), 0.0);
}

TEST(GuideLines, VeryLargeRadiiStayBoundedAndTightCurvesStaySmooth) {
  GuideLineSettings settings;
  const GuideLines gentle = computeGuideLines(ackermann(), state(1.0, 1e-4), settings);
  EXPECT_FALSE(gentle.centre.straight);
  const GuideLine& axle = line(gentle, GuideKind::kAxleExtension, Wheel::kFrontLeft);
  EXPECT_LE(pathLength(axle.points_R), settings.max_axle_length + settings.axle_overhang + 1e-9);
  settings.horizon_metres = 200.0;  // many turns around a tight circle: capped at one
  const GuideLines tight = computeGuideLines(ackermann(), state(1.0, 0.6), settings);
  for (const GuideLine& l : tight.lines) EXPECT_LE(l.points_R.size(), settings.max_points);
  EXPECT_THROW(computeGuideLines(ackermann(), state(1, 0), {.max_points = 1}),
               std::invalid_argument);
}

}  // namespace
}  // namespace spir

namespace spir {
namespace {

TEST(GuideLines, MarksEveryMetreOrSecondAndNoneAtRest) {
  const Kinematics k = defaultRobotDescription().kinematics;
  RobotState s;
  s.speed = 2.0;
  GuideLineSettings settings;
  settings.horizon_metres = 5.0;
  settings.marks = MarkSpacing::kMetres;
  const auto count = [](const GuideLines& g, GuideKind kind) {
    return std::count_if(g.lines.begin(), g.lines.end(),
                         [&](const GuideLine& l) { return l.kind == kind; });
  };
  GuideLines g = computeGuideLines(k, s, settings);
  EXPECT_EQ(count(g, GuideKind::kMark), 2 * 5);  // 1..5 m, two front wheels
  EXPECT_EQ(count(g, GuideKind::kCommitted), 0);
  settings.marks = MarkSpacing::kSeconds;  // 2 m a second: at 2 and 4 m
  settings.committed_seconds = 0.5;
  g = computeGuideLines(k, s, settings);
  EXPECT_EQ(count(g, GuideKind::kMark), 2 * 2);
  ASSERT_EQ(count(g, GuideKind::kCommitted), 2);
  for (const GuideLine& l : g.lines) {
    if (l.kind == GuideKind::kCommitted) {
      EXPECT_DOUBLE_EQ(l.travel, 1.0);
    }
    if (l.kind == GuideKind::kMark) {
      EXPECT_NEAR((l.points_R.front() - l.points_R.back()).norm(), settings.mark_length, 1e-12);
    }
  }
  s.speed = 0.0;  // at rest: no time to mark, nothing committed
  g = computeGuideLines(k, s, settings);
  EXPECT_EQ(count(g, GuideKind::kMark), 0);
  EXPECT_EQ(count(g, GuideKind::kCommitted), 0);
  settings.mark_every = 0.0;
  EXPECT_THROW(validate(settings), std::invalid_argument);
  settings.mark_every = 1.0;
  settings.committed_seconds = std::nan("");
  EXPECT_THROW(validate(settings), std::invalid_argument);
}

}  // namespace
}  // namespace spir
