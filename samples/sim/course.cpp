#include "sim/course.h"

#include <random>

#include <algorithm>
#include <cmath>

namespace spir::samples {

Course Course::drivingSchool() {
  constexpr double kWidth = 85.0;
  constexpr double kHeight = 50.0;
  constexpr double kRadius = 10.0;
  struct Segment {
    double length;
    double curvature;  // 0: straight; 1 / radius: a left turn
  };
  const double sx = kWidth - 2 * kRadius;
  const double sy = kHeight - 2 * kRadius;
  const double arc = 0.5 * M_PI * kRadius;
  const Segment lap[8] = {{sx, 0}, {arc, 1 / kRadius}, {sy, 0}, {arc, 1 / kRadius},
                          {sx, 0}, {arc, 1 / kRadius}, {sy, 0}, {arc, 1 / kRadius}};
  Course course;
  for (const Segment& segment : lap) course.length_ += segment.length;
  const int n = static_cast<int>(std::round(course.length_ / course.spacing_));
  course.spacing_ = course.length_ / n;

  // Start at the middle of the bottom straight of the area's centred rectangle.
  Eigen::Vector2d start(-sx / 2, -kHeight / 2);
  double heading = 0.0;
  double s0 = 0.0;  // arc length at the start of the current segment
  int index = 0;
  for (const Segment& segment : lap) {
    for (; index < n && index * course.spacing_ < s0 + segment.length; ++index) {
      const double ds = index * course.spacing_ - s0;
      if (segment.curvature == 0.0) {
        course.points_.push_back(start +
                                 ds * Eigen::Vector2d(std::cos(heading), std::sin(heading)));
        course.headings_.push_back(wrapAngle(heading));
      } else {
        const double r = 1.0 / segment.curvature;
        const double h = heading + ds * segment.curvature;
        course.points_.push_back(start + r * Eigen::Vector2d(std::sin(h) - std::sin(heading),
                                                             std::cos(heading) - std::cos(h)));
        course.headings_.push_back(wrapAngle(h));
      }
    }
    // Exact end of the segment: the start of the next one.
    if (segment.curvature == 0.0) {
      start += segment.length * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    } else {
      const double r = 1.0 / segment.curvature;
      const double h = heading + segment.length * segment.curvature;
      start +=
          r * Eigen::Vector2d(std::sin(h) - std::sin(heading), std::cos(heading) - std::cos(h));
      heading = h;
    }
    s0 += segment.length;
  }
  return course;
}

Pose3 Course::poseAt(double s) const {
  s = std::fmod(s, length_);
  if (s < 0) s += length_;
  const double f = s / spacing_;
  const std::size_t i = static_cast<std::size_t>(f) % points_.size();
  const std::size_t j = (i + 1) % points_.size();
  const double a = f - std::floor(f);
  const Eigen::Vector2d p = (1 - a) * points_[i] + a * points_[j];
  const double heading = headings_[i] + a * wrapAngle(headings_[j] - headings_[i]);
  return planarPose(p.x(), p.y(), heading);
}

double Course::nearestArcLength(const Eigen::Vector2d& p, double hint) const {
  const long n = static_cast<long>(points_.size());
  const long centre = static_cast<long>(std::lround(hint / spacing_));
  long best = centre;
  double best_d = 1e300;
  for (long k = centre - 100; k <= centre + 100; ++k) {  // +-10 m around the hint
    const long i = ((k % n) + n) % n;
    const double d = (points_[i] - p).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  return best * spacing_;
}

// p's foot on the two polyline segments at the nearest centre-line point:
// its arc length (unwrapped, as nearestArcLength's) and squared distance.
Course::Foot Course::footOf(const Eigen::Vector2d& p, double hint) const {
  const long n = static_cast<long>(points_.size());
  const long nearest = static_cast<long>(std::lround(nearestArcLength(p, hint) / spacing_));
  Foot foot{nearest * spacing_, 1e300};
  for (long k = nearest - 1; k <= nearest; ++k) {
    const Eigen::Vector2d a = points_[((k % n) + n) % n];
    const Eigen::Vector2d b = points_[(((k + 1) % n) + n) % n];
    const double t = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    const double d = (a + t * (b - a) - p).squaredNorm();
    if (d < foot.squared_distance) foot = {(static_cast<double>(k) + t) * spacing_, d};
  }
  return foot;
}

double Course::projectedArcLength(const Eigen::Vector2d& p, double hint) const {
  return footOf(p, hint).arc;
}

double Course::distanceTo(const Eigen::Vector2d& p, double hint) const {
  return std::sqrt(footOf(p, hint).squared_distance);
}

double purePursuitSteering(const PlanarPose& p, const Eigen::Vector2d& target, double lookahead,
                           const Kinematics& kinematics) {
  const double alpha = wrapAngle(std::atan2(target.y() - p.y, target.x() - p.x) - p.yaw);
  const double limit = kinematics.max_steering;
  return std::clamp(std::atan(2.0 * kinematics.wheelbase * std::sin(alpha) / lookahead), -limit,
                    limit);
}

Driver::Driver(const Course& course, const Kinematics& kinematics, double speed, double lookahead,
               std::uint64_t seed)
    : course_(course), kinematics_(kinematics), speed_(speed), lookahead_(lookahead) {
  if (seed != 0) {
    std::mt19937_64 rng(seed);
    const auto unit = [&rng] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
    wander_amplitude_ = 0.15 + 0.15 * unit();
    wander_wavelength_ = 32.0 + 16.0 * unit();
    wander_phase_ = 2.0 * M_PI * unit();
  }
}

DriveInputs Driver::command(const RobotState& state) {
  const PlanarPose p = toPlanar(state.world_T_robot);
  arc_ = course_.nearestArcLength({p.x, p.y}, arc_);
  const Pose3 ahead = course_.poseAt(arc_ + lookahead_);
  const double offset =
      wander_amplitude_ *
      std::sin(2.0 * M_PI * (arc_ + lookahead_) / wander_wavelength_ + wander_phase_);
  const Eigen::Vector3d target =
      ahead.translation() + offset * (ahead.linear() * Eigen::Vector3d::UnitY());
  return {speed_, purePursuitSteering(p, target.head<2>(), lookahead_, kinematics_)};
}

RobotState Driver::step(const RobotState& state, double dt) {
  const DriveInputs wanted = command(state);
  RobotState next;
  next.stamp = state.stamp + Seconds(dt);
  next.speed = wanted.speed;
  next.steering = wanted.steering;
  next.yaw_rate = turnRate(kinematics_, wanted);
  next.world_T_robot = advanceArc(state.world_T_robot, wanted.speed * dt, next.yaw_rate * dt);
  return next;
}

}  // namespace spir::samples
