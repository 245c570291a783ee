#include "spir/engine/prediction.h"

#include <algorithm>
#include <cmath>

namespace spir {

const char* toString(PredictionMode mode) {
  switch (mode) {
    case PredictionMode::kOff:
      return "off";
    case PredictionMode::kDeadReckoning:
      return "dead-reckoning";
    case PredictionMode::kCommands:
      return "commands";
  }
  return "unknown";
}

std::optional<PredictionMode> predictionModeFromString(std::string_view name) {
  for (PredictionMode m :
       {PredictionMode::kOff, PredictionMode::kDeadReckoning, PredictionMode::kCommands}) {
    if (name == toString(m)) return m;
  }
  return std::nullopt;
}

namespace {

// A planar motion relative to a start frame: position and heading.
struct Planar {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;

  // Drives `distance` along an arc turning by `turn`: the chord has length
  // distance * sin(turn / 2) / (turn / 2) and points half-way round the turn.
  void advance(double distance, double turn) {
    const double half = 0.5 * turn;
    const double sinc = std::abs(half) < 1e-6 ? 1.0 - half * half / 6.0 : std::sin(half) / half;
    const double chord = distance * sinc;
    x += chord * std::cos(yaw + half);
    y += chord * std::sin(yaw + half);
    yaw += turn;
  }
  Pose3 applyTo(const Pose3& world_T_start) const {
    return world_T_start * planarPose(x, y, wrapAngle(yaw));
  }
};

void setInputs(const Kinematics& kinematics, const DriveInputs& inputs, RobotState& state) {
  state.speed = inputs.speed;
  if (kinematics.type == DriveType::kSkidSteer) {
    state.yaw_rate = inputs.steering;
  } else {
    state.steering = inputs.steering;
    state.yaw_rate = turnRate(kinematics, inputs);
  }
}

}  // namespace

Pose3 advanceArc(const Pose3& world_T_robot, double distance, double turn) {
  Planar motion;
  motion.advance(distance, turn);
  return motion.applyTo(world_T_robot);
}

bool hasArrived(const OperatorCommand& command, RobotTime now, const CommandTiming& timing) {
  return timing.clock.toRobot(command.stamp) + timing.uplink_delay <= now + Seconds(1e-6);
}

Prediction predict(const Kinematics& kinematics, const Dynamics& dynamics, const RobotState& newest,
                   RobotTime to, const PredictionSettings& settings,
                   const std::vector<OperatorCommand>& commands, const CommandTiming& timing) {
  Prediction out;
  out.state = newest;
  out.mode = settings.mode;
  if (settings.mode == PredictionMode::kOff) return out;
  const double ahead = (to - newest.stamp).count();
  const double horizon =
      std::isfinite(ahead) ? std::clamp(ahead, 0.0, settings.max_horizon.count()) : 0.0;
  out.horizon = Seconds(horizon);
  out.state.stamp = newest.stamp + out.horizon;
  const DriveInputs reported = inputsOf(kinematics, newest);

  if (settings.mode == PredictionMode::kDeadReckoning) {
    out.state.world_T_robot = advanceArc(newest.world_T_robot, reported.speed * horizon,
                                         turnRate(kinematics, reported) * horizon);
    return out;
  }

  // Commands: controller ticks from the state's stamp.
  const double period = dynamics.control_period;
  Planar motion;
  DriveInputs inputs = reported;
  DriveInputs target = reported;  // held until a command has arrived
  std::size_t next = 0;
  for (long tick = 0;; ++tick) {
    const double begin = static_cast<double>(tick) * period;
    if (begin >= horizon) break;
    const RobotTime now = newest.stamp + Seconds(begin);
    for (; next < commands.size() && hasArrived(commands[next], now, timing); ++next) {
      target = {commands[next].speed, commands[next].steering};
    }
    inputs = respond(kinematics, dynamics, inputs, target, period);
    const double dt = std::min(period, horizon - begin);
    motion.advance(inputs.speed * dt, turnRate(kinematics, inputs) * dt);
  }
  out.state.world_T_robot = motion.applyTo(newest.world_T_robot);
  setInputs(kinematics, inputs, out.state);
  return out;
}

}  // namespace spir
