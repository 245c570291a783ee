#pragma once
// The driving-school course of the samples (docs/spec.md §7): a closed road lap of
// about 250 m inside a 120 m x 80 m area, and a scripted driver for it.
// Frames: world W, z up, metres, radians.

#include <spir/engine/config.h>
#include <spir/engine/pose_history.h>
#include <spir/engine/prediction.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace spir::samples {

class Course {
 public:
  /// A rounded rectangle, 85 m x 50 m with 10 m corner radii: a 252.8 m lap
  /// centred on the origin of the 120 m x 80 m area, driven counter-clockwise
  /// from the start of the bottom straight (-32.5, -25) heading +x. The centre
  /// line is sampled every ~0.1 m.
  static Course drivingSchool();

  double length() const { return length_; }
  /// The centre line as a closed polyline (last point != first).
  const std::vector<Eigen::Vector2d>& centreLine() const { return points_; }
  /// The pose on the centre line at arc length s (wrapped to the lap).
  Pose3 poseAt(double s) const;
  /// Shortest distance from p to the centre line (the paper's position
  /// error), searched within 10 m of the arc length `hint` (keep the last
  /// answer of nearestArcLength as the hint while following the lap).
  double distanceTo(const Eigen::Vector2d& p, double hint) const;
  /// Arc length of the centre-line point nearest p, searched near `hint`.
  double nearestArcLength(const Eigen::Vector2d& p, double hint) const;
  /// Arc length of p's foot on the centre line: its projection on the
  /// polyline segments beside the nearest point, so it moves continuously
  /// with p (nearestArcLength moves in steps of the point spacing). The same
  /// unwrapped count as nearestArcLength (it may pass the lap's length).
  double projectedArcLength(const Eigen::Vector2d& p, double hint) const;

 private:
  struct Foot {
    double arc;               // m, unwrapped
    double squared_distance;  // m^2
  };
  Foot footOf(const Eigen::Vector2d& p, double hint) const;

  std::vector<Eigen::Vector2d> points_;
  std::vector<double> headings_;
  double spacing_ = 0.1;
  double length_ = 0.0;
};

/// Pure pursuit: the bicycle-model steering angle that takes a robot at `p`
/// (W) onto an arc through `target` (W) at about `lookahead` metres,
/// delta = atan(2 L sin(alpha) / lookahead) with alpha the target's bearing
/// from the heading, clamped to the kinematics' limit.
double purePursuitSteering(const PlanarPose& p, const Eigen::Vector2d& target, double lookahead,
                           const Kinematics& kinematics);

/// A deterministic pure-pursuit driver with Ackermann kinematics. With a
/// non-zero seed it wanders like a person would: its target drifts up to
/// 0.3 m off the centre line, in a seeded sinusoid of ~40 m wavelength.
class Driver {
 public:
  Driver(const Course& course, const Kinematics& kinematics, double speed, double lookahead,
         std::uint64_t seed = 0);
  /// What it asks for at `state`: the top speed and the pure-pursuit steering.
  DriveInputs command(const RobotState& state);
  /// The state after dt seconds with its command in force at once (one
  /// exact arc of the bicycle model; no response model).
  RobotState step(const RobotState& state, double dt);

 private:
  const Course& course_;
  Kinematics kinematics_;
  double speed_;
  double lookahead_;
  double arc_ = 0.0;
  double wander_amplitude_ = 0.0;    // m
  double wander_wavelength_ = 40.0;  // m
  double wander_phase_ = 0.0;        // rad
};

}  // namespace spir::samples
