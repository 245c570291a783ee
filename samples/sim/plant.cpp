#include "sim/plant.h"

#include <cmath>
#include <stdexcept>

namespace spir::samples {

Disturbance Disturbance::typical() {
  Disturbance d;
  d.slip = 0.05;
  d.steering_bias = 0.02;
  d.speed_noise = 0.05;
  d.steering_noise = 0.02;
  d.noise_time = 1.0;
  return d;
}

RobotPlant::RobotPlant(const RobotDescription& robot, const Disturbance& disturbance,
                       const RobotState& initial, const CommandTiming& timing)
    : robot_(robot),
      disturbance_(disturbance),
      timing_(timing),
      state_(initial),
      inputs_(inputsOf(robot.kinematics, initial)),
      target_(inputs_),
      start_(initial.stamp),
      rng_(disturbance.seed) {
  const Disturbance& d = disturbance_;
  if (!(d.slip >= 0.0 && d.slip < 1.0) || !(d.speed_noise >= 0.0) || !(d.steering_noise >= 0.0) ||
      !(d.noise_time > 0.0) || !std::isfinite(d.steering_bias)) {
    throw std::invalid_argument(
        "disturbance: slip in [0, 1), noise >= 0, correlation time > 0, finite bias");
  }
}

void RobotPlant::send(const OperatorCommand& command) {
  in_flight_.push_back(command);
}

double RobotPlant::gaussian() {
  const auto unit = [this] { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; };
  const double u = 1.0 - unit();  // (0, 1]
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * unit());
}

const RobotState& RobotPlant::step() {
  const double dt = period();
  const RobotTime now = start_ + Seconds(static_cast<double>(tick_) * dt);
  while (!in_flight_.empty() && hasArrived(in_flight_.front(), now, timing_)) {
    target_ = {in_flight_.front().speed, in_flight_.front().steering};
    in_flight_.pop_front();
  }
  const Kinematics& k = robot_.kinematics;
  inputs_ = respond(k, robot_.dynamics, inputs_, target_, dt);

  // What the ground does with the controller's inputs.
  const Disturbance& d = disturbance_;
  if (d.any()) {
    const double keep = std::exp(-dt / d.noise_time);
    const double fresh = std::sqrt(1.0 - keep * keep);
    speed_noise_ = keep * speed_noise_ + fresh * d.speed_noise * gaussian();
    steering_noise_ = keep * steering_noise_ + fresh * d.steering_noise * gaussian();
  }
  const DriveInputs ground{inputs_.speed * (1.0 - d.slip) + speed_noise_,
                           inputs_.steering + d.steering_bias + steering_noise_};
  const double turn = turnRate(k, ground) * dt;
  state_.world_T_robot = advanceArc(state_.world_T_robot, ground.speed * dt, turn);
  ++tick_;
  state_.stamp = start_ + Seconds(static_cast<double>(tick_) * dt);
  state_.speed = inputs_.speed;
  if (k.type == DriveType::kSkidSteer) {
    state_.steering = 0.0;
  } else {
    state_.steering = inputs_.steering;
  }
  state_.yaw_rate = turn / dt;
  return state_;
}

}  // namespace spir::samples
