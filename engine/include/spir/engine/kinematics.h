#pragma once
// The robot's kinematics (docs/spec.md §6, §9): the centre of rotation, the inputs a
// controller tracks and the yaw rate they make (the bicycle model for
// Ackermann robots, speed and yaw rate for skid-steer ones), the response to
// commands, the exact constant-curvature arc, and the steered wheels' angles.
// Frame R: origin at the rear-axle centre (Ackermann) or a skid-steer base's
// centre of rotation, on the ground, x forward, y left; metres, radians,
// seconds. All functions are pure and thread-safe.

#include "spir/engine/pose_history.h"
#include "spir/engine/robot_description.h"

#include <Eigen/Core>

#include <utility>

namespace spir {

struct CentreOfRotation {
  bool straight = true;  ///< driving straight: no finite centre
  /// Signed turning radius at R's origin (m; > 0 turning left). 0: turning on
  /// the spot (skid-steer). Meaningless when straight.
  double radius = 0.0;
  Eigen::Vector2d point_R = Eigen::Vector2d::Zero();  ///< (0, radius) in R
};

/// Bicycle model: R = L / tan(delta); straight when |tan(delta)| < 1e-9.
CentreOfRotation ackermannCentre(double wheelbase, double steering);
/// Skid-steer: R = v / omega; straight when |omega| < 1e-9 (or R > 1e6 m);
/// radius 0 when turning on the spot (v = 0, omega != 0).
CentreOfRotation skidSteerCentre(double speed, double yaw_rate);
/// The centre for the robot's drive type and state (steering for Ackermann,
/// speed and yaw rate for skid-steer). Steering is clamped to the kinematic
/// limit.
CentreOfRotation centreOfRotation(const Kinematics& kinematics, const RobotState& state);

/// The two inputs a controller tracks. steering: the bicycle-model angle (rad)
/// for Ackermann robots, the yaw rate (rad/s) for skid-steer ones.
struct DriveInputs {
  double speed = 0.0;
  double steering = 0.0;
};

/// The reported inputs of a state (steering or yaw rate, by drive type).
DriveInputs inputsOf(const Kinematics& kinematics, const RobotState& state);
/// The yaw rate (rad/s) the inputs make.
double turnRate(const Kinematics& kinematics, const DriveInputs& inputs);
/// One controller tick of `dt` s: the inputs moved towards `target` by the
/// response model; an Ackermann angle is kept within max_steering.
DriveInputs respond(const Kinematics& kinematics, const Dynamics& dynamics,
                    const DriveInputs& current, const DriveInputs& target, double dt);
/// The bicycle-model angle (rad) that turns at `yaw_rate` (rad/s) at
/// `speed` (m/s): atan(L omega / v), the inverse of turnRate for an
/// Ackermann robot; 0 at |speed| below min_speed, where it is not defined.
double bicycleSteering(double wheelbase, double speed, double yaw_rate, double min_speed = 1e-3);
/// The pose after driving `distance` m along an arc that turns the heading by
/// `turn` rad (exact; a straight line when turn = 0, on the spot when
/// distance = 0), in the pose's own ground plane.
Pose3 advanceArc(const Pose3& world_T_robot, double distance, double turn);

/// Per-wheel steering angles (left, right) of an Ackermann robot for a
/// bicycle-model angle: atan(L / (R -+ track / 2)); zero when straight or
/// skid-steer.
std::pair<double, double> ackermannWheelAngles(const Kinematics& kinematics, double steering);

}  // namespace spir
