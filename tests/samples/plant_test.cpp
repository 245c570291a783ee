// The simulated robot (plant.h) against the engine's prediction: without a
// disturbance the prediction from any received state is the simulator's
// truth; with one, it stays within a stated bound; and with the step inputs
// of a keyboard, predicting from commands beats holding the reported inputs.

#include "sim/plant.h"
#include "replay/replay.h"
#include "sim/simulator.h"

#include <spir/engine/guide_lines.h>
#include <spir/engine/prediction.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

namespace spir::samples {
namespace {

struct Errors {
  double worst = 0.0;
  double mean = 0.0;
};

// Predicts from every 7th true state to 0.52 s later (the paper's 0.5 s pose
// delay plus a display tick) and compares with the truth then.
Errors predictionError(const std::vector<RobotState>& truth,
                       const std::vector<OperatorCommand>& commands, const RobotDescription& robot,
                       PredictionMode mode, Seconds delay) {
  PredictionSettings settings;
  settings.mode = mode;
  Errors e;
  int n = 0;
  for (std::size_t i = 50; i + 40 < truth.size(); i += 7) {
    const RobotTime to = truth[i].stamp + Seconds(0.52);
    const Prediction p = predict(robot.kinematics, robot.dynamics, truth[i], to, settings, commands,
                                 {ClockOffset{}, delay});
    const double error =
        (p.state.world_T_robot.translation() - truthAt(truth, to).world_T_robot.translation())
            .head<2>()
            .norm();
    e.worst = std::max(e.worst, error);
    e.mean += error;
    ++n;
  }
  e.mean /= n;
  return e;
}

SimSettings sim(const Disturbance& disturbance) {
  SimSettings s;
  s.duration = 60.0;
  s.width = 64;  // no image is rendered here; keep the world small anyway
  s.height = 48;
  s.disturbance = disturbance;
  return s;
}

TEST(Plant, PredictionFromCommandsIsTheSimulatorsTruthWithoutDisturbance) {
  const Simulator simulator(sim(Disturbance{}));
  const Errors e = predictionError(simulator.truth(), simulator.commands(), simulator.robot(),
                                   PredictionMode::kCommands, simulator.settings().command_delay);
  // Only the truth's interpolation between 20 ms samples differs.
  EXPECT_LT(e.worst, 1e-4) << "m";
  const Errors off = predictionError(simulator.truth(), simulator.commands(), simulator.robot(),
                                     PredictionMode::kOff, simulator.settings().command_delay);
  EXPECT_NEAR(off.mean, 0.52, 0.02) << "m: at 1 m/s the received pose is 0.52 s behind";
  std::printf("no disturbance: prediction from commands worst %.2g m; none mean %.3f m\n", e.worst,
              off.mean);
}

TEST(Plant, DisturbanceKeepsThePredictionWithinBounds) {
  const Simulator simulator(sim(Disturbance::typical()));
  const Errors e = predictionError(simulator.truth(), simulator.commands(), simulator.robot(),
                                   PredictionMode::kCommands, simulator.settings().command_delay);
  EXPECT_GT(e.mean, 1e-3) << "the disturbance must show";
  EXPECT_LT(e.worst, 0.15) << "m after 0.52 s at 1 m/s";
  std::printf("typical disturbance: prediction from commands mean %.3f worst %.3f m\n", e.mean,
              e.worst);
}

TEST(Plant, CommandsBeatDeadReckoningForStepInputs) {
  // A keyboard driver: full speed or stop, and steering in steps, every 1.5 s.
  RobotDescription robot = defaultRobotDescription();
  RobotState start;
  start.stamp = robotTime(0.0);
  const CommandTiming timing{ClockOffset{}, Seconds(0.5)};
  RobotPlant plant(robot, Disturbance{}, start, timing);
  std::vector<OperatorCommand> commands;
  std::vector<RobotState> truth{plant.state()};
  for (int i = 0; i < 3000; ++i) {
    if (i % 75 == 0) {
      const int k = i / 75;
      commands.push_back({stationTime(toSeconds(plant.state().stamp)), k % 3 == 2 ? 0.0 : 1.0,
                          0.4 * ((k % 4) - 1.5) / 1.5});
      plant.send(commands.back());
    }
    truth.push_back(plant.step());
  }
  const Errors by_commands =
      predictionError(truth, commands, robot, PredictionMode::kCommands, Seconds(0.5));
  const Errors held =
      predictionError(truth, commands, robot, PredictionMode::kDeadReckoning, Seconds(0.5));
  EXPECT_LT(by_commands.worst, 1e-4);
  EXPECT_GT(held.mean, 0.03);
  std::printf("step inputs: commands worst %.2g m; dead reckoning mean %.3f worst %.3f m\n",
              by_commands.worst, held.mean, held.worst);
}

// `spir_sim --speed 1e20` aborted in Embree.
// The guide lines' time marks against the plant: each kMark's centre lies
// where the simulated robot's wheel is once the mark's time has passed at
// the held speed and steering, and the kCommitted start ends where the
// wheel is when a command sent now arrives; both within a pixel, projected
// through a 1280x720 view from 5 m behind and 2.5 m above the start.
void checkMarksAgainstThePlant(const RobotDescription& robot, const RobotState& start) {
  GuideLineSettings settings;
  settings.horizon_seconds = 6.0;
  settings.committed_seconds = 0.6;
  const GuideLines lines = computeGuideLines(robot.kinematics, start, settings);
  const CameraModel camera = CameraModel::fromVerticalFov(1280, 720, M_PI / 3.0);
  const Pose3 world_T_camera = poseFromXyzRpy({-5.0, 0.0, 2.5}, {0.0, 0.35, 0.0}) * bodyToOptical();
  const auto pixel = [&](const Eigen::Vector3d& w) {
    return *camera.project(world_T_camera.inverse() * w);
  };
  RobotPlant plant(robot, Disturbance{}, start, CommandTiming{});
  const double speed = std::abs(start.speed);
  int marks = 0;
  int committed = 0;
  double worst = 0.0;
  for (const GuideLine& line : lines.lines) {
    if (line.kind != GuideKind::kMark && line.kind != GuideKind::kCommitted) continue;
    const double t = line.travel / speed;
    RobotPlant at(robot, Disturbance{}, start, CommandTiming{});
    const long ticks = std::lround(t / at.period());
    ASSERT_NEAR(ticks * at.period(), t, 1e-9) << "the mark falls on a controller tick";
    for (long k = 0; k < ticks; ++k) at.step();
    const Eigen::Vector2d wheel = wheelPosition(robot.kinematics, line.wheel);
    const Eigen::Vector3d truth =
        at.state().world_T_robot * Eigen::Vector3d(wheel.x(), wheel.y(), 0.0);
    const Eigen::Vector3d drawn = line.kind == GuideKind::kMark
                                      ? 0.5 * (line.points_R.front() + line.points_R.back())
                                      : line.points_R.back();
    const double px = (pixel(start.world_T_robot * drawn) - pixel(truth)).norm();
    worst = std::max(worst, px);
    EXPECT_LT(px, 1.0) << (line.kind == GuideKind::kMark ? "mark" : "committed end") << " at " << t
                       << " s";
    (line.kind == GuideKind::kMark ? marks : committed) += 1;
  }
  EXPECT_EQ(marks, 2 * 6);  // 6 s at 1 s a mark, two front wheels
  EXPECT_EQ(committed, 2);
  std::printf("%s: %d marks and %d committed ends, worst %.3f px from the plant's wheels\n",
              robot.name.c_str(), marks, committed, worst);
}

TEST(Plant, PathMarksLandWhereThePlantsWheelsAreAtThoseTimes) {
  RobotDescription ackermann = defaultRobotDescription();
  RobotState start;
  start.world_T_robot = planarPose(0.0, 0.0, 0.0);
  start.speed = 1.0;
  start.steering = 0.12;
  checkMarksAgainstThePlant(ackermann, start);

  RobotDescription skid = defaultRobotDescription();
  skid.name = "skid-steer";
  skid.kinematics.type = DriveType::kSkidSteer;
  RobotState turning;
  turning.world_T_robot = planarPose(0.0, 0.0, 0.0);
  turning.speed = 0.8;
  turning.yaw_rate = -0.2;
  checkMarksAgainstThePlant(skid, turning);
}

TEST(Plant, SimulatorRefusesAnAbsurdSpeed) {
  SimSettings s = sim(Disturbance{});
  s.speed = 1e20;
  EXPECT_THROW(Simulator{s}, std::invalid_argument);
  s.speed = 100.0;
  s.duration = 1.0;
  EXPECT_NO_THROW(Simulator{s});
}

TEST(Plant, RefusesABadDisturbance) {
  Disturbance d;
  d.slip = 1.0;
  EXPECT_THROW(RobotPlant(defaultRobotDescription(), d, RobotState{}, {}), std::invalid_argument);
  d = Disturbance{};
  d.noise_time = 0.0;
  EXPECT_THROW(RobotPlant(defaultRobotDescription(), d, RobotState{}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace spir::samples
