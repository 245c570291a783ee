#pragma once
// The simulated robot's body: it follows the operator's commands through the
// response model the engine predicts with (spir/engine/prediction.h), and,
// unlike the model, through an optional disturbance, so that a prediction is
// realistic rather than exact.
//
// A command sent at station time c acts from the first controller tick at or
// after robot time timing.clock.toRobot(c) + timing.uplink_delay (the same
// rule as the engine's prediction, engine/prediction.h). Until a command has
// arrived the robot holds its initial inputs.
//
// Disturbance (all seeded, deterministic on every platform):
//   slip            the ground moves (1 - slip) times the wheel speed;
//   steering_bias   rad added to the steering angle (Ackermann) or rad/s to
//                   the yaw rate (skid-steer) the ground sees;
//   speed_noise,    m/s and rad (or rad/s), standard deviations of
//   steering_noise  Gauss-Markov noise on the same, correlation time
//                   noise_time s.
// The reported state carries what odometry would: the controller's wheel
// speed and steering (without the disturbance) and the true yaw rate and pose.
//
// Frames: W z up, R at the rear axle on the ground; metres, radians, seconds.
// Not thread-safe: one thread drives a plant.

#include <spir/engine/command.h>
#include <spir/engine/config.h>
#include <spir/engine/prediction.h>

#include <cstdint>
#include <deque>
#include <random>

namespace spir::samples {

struct Disturbance {
  double slip = 0.0;
  double steering_bias = 0.0;
  double speed_noise = 0.0;
  double steering_noise = 0.0;
  double noise_time = 1.0;  ///< s, > 0
  std::uint64_t seed = 1;

  /// The default of the samples: 5 % slip, 0.02 rad bias, 0.05 m/s and
  /// 0.02 rad of noise correlated over 1 s.
  static Disturbance typical();
  bool any() const {
    return slip != 0.0 || steering_bias != 0.0 || speed_noise != 0.0 || steering_noise != 0.0;
  }
};

class RobotPlant {
 public:
  /// Throws std::invalid_argument for a slip outside [0, 1), negative noise
  /// or a non-positive correlation time.
  RobotPlant(const RobotDescription& robot, const Disturbance& disturbance,
             const RobotState& initial, const CommandTiming& timing);

  /// A command leaves the station (stamps must increase).
  void send(const OperatorCommand& command);
  /// One controller tick (Dynamics::control_period): the state at its end.
  const RobotState& step();
  const RobotState& state() const { return state_; }
  double period() const { return robot_.dynamics.control_period; }

 private:
  double gaussian();  // N(0, 1) from 53-bit uniforms (Box-Muller)

  RobotDescription robot_;
  Disturbance disturbance_;
  CommandTiming timing_;
  RobotState state_;
  DriveInputs inputs_;
  DriveInputs target_;
  std::deque<OperatorCommand> in_flight_;
  long tick_ = 0;
  RobotTime start_;
  std::mt19937_64 rng_;
  double speed_noise_ = 0.0;
  double steering_noise_ = 0.0;
};

}  // namespace spir::samples
