#pragma once
// Where the robot is now (docs/spec.md §9): the newest received state integrated
// forward to the display time through the robot's kinematic and response
// models.
//
// The robot's controller ticks every Dynamics::control_period, starting at
// the state's stamp. At each tick it moves its inputs (speed, steering) from
// their values towards a target by the response model (robot_description.h, Dynamics),
// then drives one exact constant-curvature arc with them until the next tick:
// no Euler drift, and a constant input is one exact circle.
//
// Modes:
//   kOff            the newest received pose, as the paper draws it;
//   kDeadReckoning  the reported speed and steering held (one exact arc);
//   kCommands       the operator's commands as they reach the robot: at each
//                   tick the target is the newest command that has arrived
//                   (sent at station time c, arriving at robot time
//                   clock.toRobot(c) + uplink_delay); before any has, the
//                   reported inputs are held.
// The horizon (display time minus the state's stamp) is clamped to
// [0, max_horizon]: a state newer than the display time is drawn as it is,
// and when data stops the robot is not driven off into the distance.
//
// Planar: the motion is in the robot's ground plane and leaves z, roll and
// pitch of the received pose as they were. Metres, radians, seconds.
// Everything here is a pure function and thread-safe.

#include "spir/engine/command.h"
#include "spir/engine/kinematics.h"
#include "spir/engine/pose_history.h"
#include "spir/engine/robot_description.h"

#include <optional>
#include <string_view>
#include <vector>

namespace spir {

enum class PredictionMode { kOff, kDeadReckoning, kCommands };
const char* toString(PredictionMode mode);  ///< "off", "dead-reckoning", "commands"
std::optional<PredictionMode> predictionModeFromString(std::string_view name);

struct PredictionSettings {
  PredictionMode mode = PredictionMode::kOff;
  Seconds max_horizon{2.0};  ///< s, >= 0
};

/// How the operator's commands reach the robot.
struct CommandTiming {
  ClockOffset clock;          ///< robot = station + offset
  Seconds uplink_delay{0.0};  ///< station to robot, >= 0
};

/// True when `command` has reached the robot by robot time `now`: sent at
/// station time c, it arrives at clock.toRobot(c) + uplink_delay (compared
/// with 1 us of tolerance, so that a log's rounded stamps give the same tick).
bool hasArrived(const OperatorCommand& command, RobotTime now, const CommandTiming& timing);

struct Prediction {
  RobotState state;      ///< at the predicted stamp; inputs as in force then
  Seconds horizon{0.0};  ///< how far it was predicted past the newest state
  PredictionMode mode = PredictionMode::kOff;
};

/// The robot's state at robot time `to`, predicted from `newest` (see the
/// modes above). `commands` are the operator's commands by increasing stamp,
/// e.g. CommandHistory::window() from the command in force at the state's
/// stamp to the newest one that can act by `to`; only kCommands reads them.
Prediction predict(const Kinematics& kinematics, const Dynamics& dynamics, const RobotState& newest,
                   RobotTime to, const PredictionSettings& settings,
                   const std::vector<OperatorCommand>& commands, const CommandTiming& timing);

}  // namespace spir
