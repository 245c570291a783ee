#include "spir/engine/guide_lines.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spir {

Eigen::Vector2d wheelPosition(const Kinematics& kinematics, Wheel wheel) {
  const bool front = wheel == Wheel::kFrontLeft || wheel == Wheel::kFrontRight;
  const bool left = wheel == Wheel::kFrontLeft || wheel == Wheel::kRearLeft;
  const double y = (left ? 0.5 : -0.5) * kinematics.track;
  if (kinematics.type == DriveType::kSkidSteer) {
    return {(front ? 0.5 : -0.5) * kinematics.wheelbase, y};
  }
  return {front ? kinematics.wheelbase : 0.0, y};
}

namespace {

Eigen::Vector3d ground(const Eigen::Vector2d& p) {
  return {p.x(), p.y(), 0.0};
}

// A straight segment from a to b, split so no piece exceeds max_segment,
// into `points` (its storage reused).
void sampleSegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                   const GuideLineSettings& settings, std::vector<Eigen::Vector3d>& points) {
  const double length = (b - a).norm();
  const std::size_t pieces =
      std::clamp<std::size_t>(static_cast<std::size_t>(std::ceil(length / settings.max_segment)), 1,
                              settings.max_points - 1);
  points.clear();
  for (std::size_t i = 0; i <= pieces; ++i) {
    points.push_back(ground(a + (b - a) * (static_cast<double>(i) / pieces)));
  }
}

// The arc traced by p rotating about c by `angle` (radians, CCW positive).
void sampleArc(const Eigen::Vector2d& p, const Eigen::Vector2d& c, double angle,
               const GuideLineSettings& settings, std::vector<Eigen::Vector3d>& points) {
  points.clear();
  const double r = (p - c).norm();
  if (r < 1e-12) {
    points.assign(2, ground(p));
    return;
  }
  // Sagitta r (1 - cos(step / 2)) <= tolerance, and arc step r * step <= max_segment.
  const double by_tolerance =
      settings.tolerance >= 2.0 * r ? M_PI : 2.0 * std::acos(1.0 - settings.tolerance / r);
  const double step = std::min(by_tolerance, settings.max_segment / r);
  const std::size_t pieces = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(std::abs(angle) / step)), 1, settings.max_points - 1);
  for (std::size_t i = 0; i <= pieces; ++i) {
    const double phi = angle * static_cast<double>(i) / pieces;
    points.push_back(ground(c + Eigen::Rotation2Dd(phi) * (p - c)));
  }
}

// How a point of the robot moves while R's origin travels s metres along
// its path, the robot holding its speed and steering: straight ahead, or
// turning about the centre of rotation by `per_metre` radians a metre.
struct PathMotion {
  bool straight = true;
  double direction = 1.0;  // -1 reversing
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  double per_metre = 0.0;
  double longest = 0.0;  // m of travel for a whole turn (arcs stop there)

  Eigen::Vector2d at(const Eigen::Vector2d& p, double s) const {
    if (straight) return p + Eigen::Vector2d(direction * s, 0.0);
    return centre + Eigen::Rotation2Dd(per_metre * s) * (p - centre);
  }
  // Across the path at a point on it (unit length).
  Eigen::Vector2d across(const Eigen::Vector2d& q) const {
    if (straight || (q - centre).norm() < 1e-9) return Eigen::Vector2d::UnitY();
    return (q - centre).normalized();
  }
};

PathMotion pathMotion(const Kinematics& kinematics, const RobotState& state,
                      const GuideLines& lines, double direction) {
  PathMotion m;
  m.direction = direction;
  m.straight = lines.centre.straight;
  if (m.straight) return m;
  m.centre = lines.centre.point_R;
  // On the spot (radius 0) a skid-steer base turns half a track's arc a metre.
  const double lever = std::max(std::abs(lines.centre.radius), 0.5 * kinematics.track);
  double sign = direction;
  if (lines.centre.radius < 0.0) sign = -sign;
  if (lines.centre.radius == 0.0 && state.yaw_rate < 0.0) sign = -sign;
  m.per_metre = sign / lever;
  m.longest = 2.0 * M_PI * lever;
  return m;
}

// The path of the point at p over `length` metres of R's origin travel.
void tracePath(const PathMotion& motion, const Eigen::Vector2d& p, double length,
               const GuideLineSettings& settings, std::vector<Eigen::Vector3d>& points) {
  if (motion.straight) {
    sampleSegment(p, motion.at(p, length), settings, points);
  } else {
    sampleArc(p, motion.centre, motion.per_metre * length, settings, points);
  }
}

// Each path's committed start and its marks, after the paths in out.lines.
void addTimeOnPaths(const Kinematics& kinematics, const RobotState& state,
                    const GuideLineSettings& settings, const PathMotion& motion, double length,
                    std::size_t paths, GuideLines& out) {
  constexpr Wheel kPathWheels[4] = {Wheel::kFrontLeft, Wheel::kFrontRight, Wheel::kRearLeft,
                                    Wheel::kRearRight};
  const double speed = std::abs(state.speed);
  const double committed = std::min(settings.committed_seconds * speed, length);
  const double spacing = settings.marks == MarkSpacing::kSeconds  ? settings.mark_every * speed
                         : settings.marks == MarkSpacing::kMetres ? settings.mark_every
                                                                  : 0.0;
  std::size_t marks = 0;
  if (spacing > 1e-6) {
    marks =
        std::min(settings.max_marks, static_cast<std::size_t>(std::floor(length / spacing + 1e-9)));
  }
  std::size_t next = 2 + paths;
  out.lines.resize(next + (committed > 0.0 ? paths : 0) + paths * marks);
  for (std::size_t i = 0; i < paths; ++i) {
    const Eigen::Vector2d p = wheelPosition(kinematics, kPathWheels[i]);
    if (committed > 0.0) {
      GuideLine& line = out.lines[next++];
      line.kind = GuideKind::kCommitted;
      line.wheel = kPathWheels[i];
      line.travel = committed;
      tracePath(motion, p, committed, settings, line.points_R);
    }
    for (std::size_t k = 1; k <= marks; ++k) {
      GuideLine& line = out.lines[next++];
      line.kind = GuideKind::kMark;
      line.wheel = kPathWheels[i];
      line.travel = spacing * static_cast<double>(k);
      const Eigen::Vector2d q = motion.at(p, line.travel);
      const Eigen::Vector2d half = 0.5 * settings.mark_length * motion.across(q);
      line.points_R.assign({ground(q - half), ground(q + half)});
    }
  }
}

}  // namespace

void validate(const GuideLineSettings& settings) {
  if (settings.max_points < 2 || !(settings.tolerance > 0.0) || !(settings.max_segment > 0.0) ||
      !(settings.min_length >= 0.0) || !(settings.horizon_metres >= 0.0) ||
      !(settings.max_axle_length > 0.0) || !(settings.straight_axle_length > 0.0) ||
      !(settings.mark_every > 0.0 && settings.mark_every <= 1e4) ||
      !(settings.mark_length > 0.0 && settings.mark_length <= 100.0) || settings.max_marks > 1000 ||
      !(settings.committed_seconds >= 0.0 && settings.committed_seconds <= 60.0)) {
    throw std::invalid_argument("GuideLineSettings: inconsistent settings");
  }
}

void computeGuideLines(const Kinematics& kinematics, const RobotState& state,
                       const GuideLineSettings& settings, GuideLines& out) {
  validate(settings);
  out.centre = centreOfRotation(kinematics, state);
  out.reversing = state.speed < 0.0;
  const double direction = out.reversing ? -1.0 : 1.0;
  const double horizon =
      std::max(settings.horizon_seconds > 0.0 ? settings.horizon_seconds * std::abs(state.speed)
                                              : settings.horizon_metres,
               settings.min_length);
  // Two axle lines, then two or four wheel paths; existing storage is reused.
  constexpr Wheel kPathWheels[4] = {Wheel::kFrontLeft, Wheel::kFrontRight, Wheel::kRearLeft,
                                    Wheel::kRearRight};
  const std::size_t paths = settings.rear_wheel_paths ? 4 : 2;
  out.lines.resize(2 + paths);

  // (a) Front-axle extensions: from just outside the wheel, along the axle, to
  // the centre of rotation (or a fixed length outwards when straight).
  for (std::size_t i = 0; i < 2; ++i) {
    const Wheel wheel = kPathWheels[i];
    const Eigen::Vector2d p = wheelPosition(kinematics, wheel);
    Eigen::Vector2d towards;
    double length;
    if (out.centre.straight) {
      towards = Eigen::Vector2d(0.0, wheel == Wheel::kFrontLeft ? 1.0 : -1.0);
      length = settings.straight_axle_length;
    } else {
      const Eigen::Vector2d to_centre = out.centre.point_R - p;
      towards = to_centre.normalized();
      length = std::min(to_centre.norm(), settings.max_axle_length);
    }
    // A straight axle line points outwards: its overhang lies inside, by the wheel.
    GuideLine& line = out.lines[i];
    line.kind = GuideKind::kAxleExtension;
    line.wheel = wheel;
    sampleSegment(p - settings.axle_overhang * towards, p + length * towards, settings,
                  line.points_R);
  }

  // (b) Wheel paths over the horizon, measured along R's origin path (on the
  // spot, along the wheels' own track).
  const PathMotion motion = pathMotion(kinematics, state, out, direction);
  const double length = motion.straight ? horizon : std::min(horizon, motion.longest);
  for (std::size_t i = 0; i < paths; ++i) {
    GuideLine& line = out.lines[2 + i];
    line.kind = GuideKind::kWheelPath;
    line.wheel = kPathWheels[i];
    line.travel = 0.0;
    tracePath(motion, wheelPosition(kinematics, line.wheel), length, settings, line.points_R);
  }
  addTimeOnPaths(kinematics, state, settings, motion, length, paths, out);
}

GuideLines computeGuideLines(const Kinematics& kinematics, const RobotState& state,
                             const GuideLineSettings& settings) {
  GuideLines out;
  computeGuideLines(kinematics, state, settings, out);
  return out;
}

}  // namespace spir
