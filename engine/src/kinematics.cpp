#include "spir/engine/kinematics.h"

#include <algorithm>
#include <cmath>

namespace spir {

CentreOfRotation ackermannCentre(double wheelbase, double steering) {
  CentreOfRotation c;
  const double t = std::tan(steering);
  if (std::abs(t) < 1e-9) return c;
  c.straight = false;
  c.radius = wheelbase / t;
  c.point_R = {0.0, c.radius};
  return c;
}

CentreOfRotation skidSteerCentre(double speed, double yaw_rate) {
  CentreOfRotation c;
  if (std::abs(yaw_rate) < 1e-9) return c;
  const double radius = speed / yaw_rate;
  if (std::abs(radius) > 1e6) return c;
  c.straight = false;
  c.radius = radius;
  c.point_R = {0.0, radius};
  return c;
}

CentreOfRotation centreOfRotation(const Kinematics& kinematics, const RobotState& state) {
  if (kinematics.type == DriveType::kSkidSteer) {
    return skidSteerCentre(state.speed, state.yaw_rate);
  }
  const double limit = kinematics.max_steering;
  return ackermannCentre(kinematics.wheelbase, std::clamp(state.steering, -limit, limit));
}

DriveInputs inputsOf(const Kinematics& kinematics, const RobotState& state) {
  return {state.speed, kinematics.type == DriveType::kSkidSteer ? state.yaw_rate : state.steering};
}

double turnRate(const Kinematics& kinematics, const DriveInputs& inputs) {
  if (kinematics.type == DriveType::kSkidSteer) return inputs.steering;
  return inputs.speed * std::tan(inputs.steering) / kinematics.wheelbase;
}

DriveInputs respond(const Kinematics& kinematics, const Dynamics& dynamics,
                    const DriveInputs& current, const DriveInputs& target, double dt) {
  DriveInputs next = current;
  const double lag =
      dynamics.speed_time_constant > 0.0 ? 1.0 - std::exp(-dt / dynamics.speed_time_constant) : 1.0;
  const double dv = dynamics.max_acceleration * dt;
  next.speed += std::clamp((target.speed - current.speed) * lag, -dv, dv);
  double goal = target.steering;
  if (kinematics.type == DriveType::kAckermann) {
    goal = std::clamp(goal, -kinematics.max_steering, kinematics.max_steering);
  }
  const double ds = dynamics.max_steering_rate * dt;
  next.steering += std::clamp(goal - current.steering, -ds, ds);
  return next;
}

std::pair<double, double> ackermannWheelAngles(const Kinematics& kinematics, double steering) {
  if (kinematics.type != DriveType::kAckermann) return {0.0, 0.0};
  const CentreOfRotation c =
      ackermannCentre(kinematics.wheelbase,
                      std::clamp(steering, -kinematics.max_steering, kinematics.max_steering));
  if (c.straight) return {0.0, 0.0};
  const double half = 0.5 * kinematics.track;
  return {std::atan(kinematics.wheelbase / (c.radius - half)),
          std::atan(kinematics.wheelbase / (c.radius + half))};
}

double bicycleSteering(double wheelbase, double speed, double yaw_rate, double min_speed) {
  return std::abs(speed) > min_speed ? std::atan(wheelbase * yaw_rate / speed) : 0.0;
}

// advanceArc is defined in prediction.cpp, beside the planar integrator it
// shares with predict().

}  // namespace spir
