#include "spir/engine/prediction.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace spir {
namespace {

Kinematics ackermann() {
  return {DriveType::kAckermann, 1.0, 0.6, 0.6};
}
Kinematics skidSteer() {
  return {DriveType::kSkidSteer, 0.5, 0.57, 0.0};
}

RobotState stateAt(double t, double speed, double steering, const Kinematics& k = ackermann()) {
  RobotState s;
  s.stamp = robotTime(t);
  s.world_T_robot = planarPose(2.0, -1.0, 0.3);
  s.speed = speed;
  s.steering = steering;
  s.yaw_rate =
      k.type == DriveType::kSkidSteer ? steering : speed * std::tan(steering) / k.wheelbase;
  return s;
}

PredictionSettings mode(PredictionMode m, double max_horizon = 5.0) {
  PredictionSettings s;
  s.mode = m;
  s.max_horizon = Seconds(max_horizon);
  return s;
}

// Position after driving an arc of radius R (left positive) through angle phi
// from the state's pose.
Eigen::Vector2d onCircle(const RobotState& s, double radius, double phi) {
  return (s.world_T_robot *
          Eigen::Vector3d(radius * std::sin(phi), radius * (1.0 - std::cos(phi)), 0.0))
      .head<2>();
}

TEST(Prediction, OffDrawsTheReceivedPose) {
  const RobotState s = stateAt(10.0, 1.0, 0.2);
  const Prediction p =
      predict(ackermann(), {}, s, robotTime(10.5), mode(PredictionMode::kOff), {}, {});
  EXPECT_EQ(p.mode, PredictionMode::kOff);
  EXPECT_EQ(p.horizon.count(), 0.0);
  EXPECT_TRUE(p.state.world_T_robot.isApprox(s.world_T_robot, 1e-15));
}

TEST(Prediction, DeadReckoningDrivesTheExactCircle) {
  const double steering = 0.3;
  const RobotState s = stateAt(10.0, 1.2, steering);
  const Prediction p =
      predict(ackermann(), {}, s, robotTime(11.5), mode(PredictionMode::kDeadReckoning), {}, {});
  const double radius = 1.0 / std::tan(steering);
  const double phi = 1.2 * 1.5 / radius;
  EXPECT_NEAR(p.horizon.count(), 1.5, 1e-12);
  EXPECT_LT((p.state.world_T_robot.translation().head<2>() - onCircle(s, radius, phi)).norm(),
            1e-12);
  EXPECT_NEAR(wrapAngle(yawOf(p.state.world_T_robot) - 0.3 - phi), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(toSeconds(p.state.stamp), 11.5);
}

TEST(Prediction, CommandsEqualToTheStateDriveTheSameCircleInTicks) {
  // 75 controller ticks of exact arcs add up to the one arc: no Euler drift.
  const RobotState s = stateAt(10.0, 1.0, -0.25);
  const std::vector<OperatorCommand> commands = {{stationTime(9.0), 1.0, -0.25}};
  const Prediction ticks =
      predict(ackermann(), {}, s, robotTime(11.5), mode(PredictionMode::kCommands), commands, {});
  const Prediction arc =
      predict(ackermann(), {}, s, robotTime(11.5), mode(PredictionMode::kDeadReckoning), {}, {});
  EXPECT_LT(
      (ticks.state.world_T_robot.translation() - arc.state.world_T_robot.translation()).norm(),
      1e-12);
  EXPECT_NEAR(ticks.state.steering, -0.25, 1e-15);
}

TEST(Prediction, ACommandActsOnlyAfterTheUplinkDelay) {
  // Straight at 1 m/s; the operator turns left at station time 10.0; with a
  // 0.5 s uplink (clock offset 2 s) it reaches the robot at robot time 12.5.
  const RobotState s = stateAt(12.0, 1.0, 0.0);
  const std::vector<OperatorCommand> commands = {{stationTime(8.0), 1.0, 0.0},
                                                 {stationTime(10.0), 1.0, 0.4}};
  const CommandTiming timing{ClockOffset(Seconds(2.0)), Seconds(0.5)};
  Dynamics instant;
  instant.max_steering_rate = 1e6;
  const auto at = [&](double t) {
    return predict(ackermann(), instant, s, robotTime(t), mode(PredictionMode::kCommands), commands,
                   timing)
        .state;
  };
  // Up to the arrival it drives straight on.
  const RobotState before = at(12.5);
  EXPECT_NEAR(before.world_T_robot.translation().x(),
              (s.world_T_robot * Eigen::Vector3d(0.5, 0.0, 0.0)).x(), 1e-12);
  EXPECT_NEAR(yawOf(before.world_T_robot), 0.3, 1e-12);
  EXPECT_NEAR(before.steering, 0.0, 1e-15);
  // Then it turns left by the new steering (the rate limit is off).
  const RobotState after = at(13.5);
  EXPECT_NEAR(after.steering, 0.4, 1e-12);
  EXPECT_NEAR(wrapAngle(yawOf(after.world_T_robot) - 0.3), 1.0 * std::tan(0.4) / 1.0, 1e-9);
}

TEST(Prediction, ResponseLagsAndIsRateLimited) {
  Dynamics d;
  d.speed_time_constant = 0.5;
  d.max_acceleration = 0.5;
  d.max_steering_rate = 0.4;
  // Far from the target the acceleration limit binds; near it the lag does.
  DriveInputs in = respond(ackermann(), d, {0.0, 0.0}, {1.0, 0.5}, 0.02);
  EXPECT_NEAR(in.speed, 0.5 * 0.02, 1e-15);
  EXPECT_NEAR(in.steering, 0.4 * 0.02, 1e-15);
  in = respond(ackermann(), d, {0.99, 0.0}, {1.0, 0.0}, 0.02);
  EXPECT_NEAR(in.speed, 0.99 + 0.01 * (1.0 - std::exp(-0.02 / 0.5)), 1e-15);
  // The Ackermann target is clamped to the steering limit.
  for (int i = 0; i < 1000; ++i) in = respond(ackermann(), d, in, {1.0, 2.0}, 0.02);
  EXPECT_NEAR(in.steering, 0.6, 1e-12);
  // Skid-steer: steering is the yaw rate, with no angle limit.
  DriveInputs yaw{0.0, 0.0};
  for (int i = 0; i < 1000; ++i) yaw = respond(skidSteer(), d, yaw, {0.0, 1.5}, 0.02);
  EXPECT_NEAR(yaw.steering, 1.5, 1e-12);
}

TEST(Prediction, TicksMatchAFineEulerIntegrationOfTheSameInputs) {
  // A speed-up and a steering sweep through the response model; the same
  // inputs held per tick and integrated by 1 us Euler steps land within 1e-5.
  const Kinematics k = ackermann();
  Dynamics d;
  const RobotState s = stateAt(0.0, 0.2, -0.1);
  std::vector<OperatorCommand> commands;
  for (int i = 0; i < 40; ++i) {
    commands.push_back({stationTime(-0.2 + 0.05 * i), 1.0, 0.5 * std::sin(0.3 * i)});
  }
  const double horizon = 1.37;
  const Prediction p =
      predict(k, d, s, robotTime(horizon), mode(PredictionMode::kCommands), commands, {});

  double x = 0.0, y = 0.0, yaw = 0.0;
  DriveInputs in = inputsOf(k, s);
  DriveInputs target = in;
  std::size_t next = 0;
  for (int tick = 0; tick * d.control_period < horizon; ++tick) {
    const double t0 = tick * d.control_period;
    while (next < commands.size() && toSeconds(commands[next].stamp) <= t0) {
      target = {commands[next].speed, commands[next].steering};
      ++next;
    }
    in = respond(k, d, in, target, d.control_period);
    const double t1 = std::min(horizon, t0 + d.control_period);
    const int steps = static_cast<int>(std::round((t1 - t0) / 1e-6));
    const double h = (t1 - t0) / steps;
    for (int i = 0; i < steps; ++i) {
      x += in.speed * std::cos(yaw) * h;
      y += in.speed * std::sin(yaw) * h;
      yaw += turnRate(k, in) * h;
    }
  }
  const Eigen::Vector3d expected = s.world_T_robot * Eigen::Vector3d(x, y, 0.0);
  EXPECT_LT((p.state.world_T_robot.translation() - expected).norm(), 1e-5);
  EXPECT_NEAR(wrapAngle(yawOf(p.state.world_T_robot) - 0.3 - yaw), 0.0, 1e-6);
}

TEST(Prediction, HorizonIsClampedBothWays) {
  const RobotState s = stateAt(10.0, 1.0, 0.0);
  const Prediction far = predict(ackermann(), {}, s, robotTime(100.0),
                                 mode(PredictionMode::kDeadReckoning, 2.0), {}, {});
  EXPECT_DOUBLE_EQ(far.horizon.count(), 2.0);
  EXPECT_NEAR((far.state.world_T_robot.translation() - s.world_T_robot.translation()).norm(), 2.0,
              1e-12);
  const Prediction behind =
      predict(ackermann(), {}, s, robotTime(9.0), mode(PredictionMode::kCommands, 2.0), {}, {});
  EXPECT_EQ(behind.horizon.count(), 0.0);
  EXPECT_TRUE(behind.state.world_T_robot.isApprox(s.world_T_robot, 1e-15));
  const Prediction nan = predict(ackermann(), {}, s, robotTime(std::nan("")),
                                 mode(PredictionMode::kDeadReckoning, 2.0), {}, {});
  EXPECT_EQ(nan.horizon.count(), 0.0);
}

TEST(Prediction, SkidSteerTurnsOnTheSpot) {
  const RobotState s = stateAt(0.0, 0.0, 1.0, skidSteer());
  const Prediction p =
      predict(skidSteer(), {}, s, robotTime(1.0), mode(PredictionMode::kDeadReckoning), {}, {});
  EXPECT_LT((p.state.world_T_robot.translation() - s.world_T_robot.translation()).norm(), 1e-12);
  EXPECT_NEAR(wrapAngle(yawOf(p.state.world_T_robot) - 0.3), 1.0, 1e-12);
  // By commands, its yaw rate ramps at the steering-rate limit (rad/s^2).
  Dynamics d;
  d.max_steering_rate = 2.0;
  const RobotState rest = stateAt(0.0, 0.0, 0.0, skidSteer());
  const std::vector<OperatorCommand> spin = {{stationTime(-1.0), 0.0, 1.0}};
  const Prediction q =
      predict(skidSteer(), d, rest, robotTime(1.0), mode(PredictionMode::kCommands), spin, {});
  EXPECT_NEAR(q.state.yaw_rate, 1.0, 1e-12);
  // 25 ticks ramping 0.04 rad/s each, then 25 at 1 rad/s.
  const double ramp = 0.02 * 0.04 * (25.0 * 26.0 / 2.0);
  EXPECT_NEAR(wrapAngle(yawOf(q.state.world_T_robot) - 0.3), ramp + 0.5, 1e-9);
}

TEST(Prediction, ModesHaveNames) {
  for (PredictionMode m :
       {PredictionMode::kOff, PredictionMode::kDeadReckoning, PredictionMode::kCommands}) {
    EXPECT_EQ(predictionModeFromString(toString(m)), m);
  }
  EXPECT_FALSE(predictionModeFromString("psychic"));
}

TEST(CommandHistory, RejectsAndCountsBadCommands) {
  CommandHistory history;
  EXPECT_EQ(history.insert({stationTime(1.0), 1.0, 0.1}), CommandInsert::kStored);
  EXPECT_EQ(history.insert({stationTime(std::nan("")), 1.0, 0.1}), CommandInsert::kNonFiniteStamp);
  EXPECT_EQ(history.insert({stationTime(2.0), INFINITY, 0.1}), CommandInsert::kNonFiniteValue);
  EXPECT_EQ(history.insert({stationTime(2.0), 1.0, std::nan("")}), CommandInsert::kNonFiniteValue);
  EXPECT_EQ(history.insert({stationTime(2.0), 1e6, 0.0}), CommandInsert::kOutOfRange);
  EXPECT_EQ(history.insert({stationTime(2.0), 1.0, -1e3}), CommandInsert::kOutOfRange);
  EXPECT_EQ(history.insert({stationTime(1.0), 1.0, 0.1}), CommandInsert::kNotNewer);
  EXPECT_EQ(history.insert({stationTime(0.5), 1.0, 0.1}), CommandInsert::kNotNewer);
  EXPECT_EQ(history.size(), 1u);
  EXPECT_EQ(history.count(CommandInsert::kStored), 1u);
  EXPECT_EQ(history.count(CommandInsert::kNonFiniteValue), 2u);
  EXPECT_EQ(history.count(CommandInsert::kOutOfRange), 2u);
  EXPECT_EQ(history.count(CommandInsert::kNotNewer), 2u);
  EXPECT_EQ(history.rejected(), 7u);
  EXPECT_DOUBLE_EQ(history.newest()->speed, 1.0);
  for (std::size_t i = 0; i < kCommandInsertCount; ++i) {
    EXPECT_STRNE(toString(static_cast<CommandInsert>(i)), "unknown");
  }
}

TEST(CommandHistory, WindowStartsWithTheCommandInForceAndIsBounded) {
  CommandHistory::Options options;
  options.capacity = 5;
  CommandHistory history(options);
  for (int i = 0; i < 8; ++i) history.insert({stationTime(i), 0.1 * i, 0.0});
  EXPECT_EQ(history.size(), 5u);  // 3 .. 7 kept
  std::vector<OperatorCommand> window;
  history.window(stationTime(4.5), stationTime(6.0), window);
  ASSERT_EQ(window.size(), 3u);  // 4 (in force at 4.5), 5, 6
  EXPECT_DOUBLE_EQ(toSeconds(window.front().stamp), 4.0);
  EXPECT_DOUBLE_EQ(toSeconds(window.back().stamp), 6.0);
  history.window(stationTime(0.0), stationTime(3.5), window);
  ASSERT_EQ(window.size(), 1u);  // nothing in force at 0 is kept; 3 follows
  EXPECT_DOUBLE_EQ(toSeconds(window.front().stamp), 3.0);
  EXPECT_THROW(CommandHistory(CommandHistory::Options{0, 1.0, 1.0}), std::invalid_argument);
}

// The bicycle model both ways: the angle that makes a yaw rate makes it.
TEST(Kinematics, BicycleSteeringInvertsTheTurnRate) {
  const Kinematics k{DriveType::kAckermann, 1.2, 0.6, 0.6};
  for (double v : {0.5, 1.0, -0.8, 3.0}) {
    for (double omega : {0.0, 0.1, -0.4}) {
      const double steering = bicycleSteering(k.wheelbase, v, omega);
      EXPECT_NEAR(turnRate(k, {v, steering}), omega, 1e-12) << v << " " << omega;
    }
  }
  EXPECT_EQ(bicycleSteering(k.wheelbase, 0.0, 0.3), 0.0);  // not defined at rest
  EXPECT_EQ(bicycleSteering(k.wheelbase, 0.4, 0.3, 0.5), 0.0);
  // The steered wheels: the inner one turns more, and a straight line or a
  // skid-steer robot turns none.
  const auto [left, right] = ackermannWheelAngles(k, 0.3);
  EXPECT_GT(left, 0.3);
  EXPECT_LT(right, 0.3);
  EXPECT_NEAR(std::tan(left), k.wheelbase / (k.wheelbase / std::tan(0.3) - 0.3), 1e-12);
}

}  // namespace
}  // namespace spir
