#include "live/simulated_robot.h"

#include "replay/front_view.h"

#include <algorithm>
#include <stdexcept>

namespace spir::live {
namespace {

samples::SimSettings simSettings(const std::string& size, double speed) {
  samples::SimSettings s;
  if (const std::string why = samples::sizeRefusal(size, s.width, s.height); !why.empty()) {
    throw std::invalid_argument("--size '" + size + "': " + why);
  }
  s.duration = 1.0;  // the Simulator's own scripted drive is not used live
  s.speed = speed;
  return s;
}

}  // namespace

SimulatedRobot::SimulatedRobot(const std::string& size, bool script, double speed)
    : sim_(simSettings(size, speed)), robot_(sim_.robot()) {
  RobotState start;
  start.stamp = robotTime(0.0);
  start.world_T_robot = sim_.course().poseAt(0.0);
  plant_ = std::make_unique<samples::RobotPlant>(robot_, samples::Disturbance::typical(), start,
                                                 CommandTiming{});
  if (script) script_.emplace(sim_.course(), robot_.kinematics, speed, 4.0, 0);
}

void SimulatedRobot::drive(double t, const DriveInputs& inputs) {
  if (script_) return;  // the script drives
  // Two inputs in one poll of the loop are sent 1 us apart.
  const double stamp = std::max(t, last_stamp_ + 1e-6);
  last_stamp_ = stamp;
  plant_->send({stationTime(stamp), inputs.speed, inputs.steering});
}

RobotState SimulatedRobot::tick(double t) {
  if (script_) {
    const DriveInputs inputs = script_->command(plant_->state());
    last_stamp_ = std::max(t, last_stamp_ + 1e-6);
    plant_->send({stationTime(last_stamp_), inputs.speed, inputs.steering});
  }
  const Eigen::Vector3d before = plant_->state().world_T_robot.translation();
  const RobotState& state = plant_->step();
  distance_ += (state.world_T_robot.translation() - before).norm();
  const Eigen::Vector2d p = state.world_T_robot.translation().head<2>();
  arc_hint_ = sim_.course().nearestArcLength(p, arc_hint_);
  const double off = sim_.course().distanceTo(p, arc_hint_);
  off_line_max_ = std::max(off_line_max_, off);
  off_line_sum_ += off;
  ++off_line_samples_;
  return state;
}

cv::Mat SimulatedRobot::capture(const RobotState& state) {
  cv::Mat frame;
  sim_.renderOnboard(state, frame);
  return frame;
}

nlohmann::json SimulatedRobot::summary() const {
  const double mean =
      off_line_samples_ ? off_line_sum_ / static_cast<double>(off_line_samples_) : 0.0;
  return {{"drive",
           {{"distance_m", distance_},
            {"off_centre_line_mean_m", mean},
            {"off_centre_line_max_m", off_line_max_},
            {"driver", script_ ? "script" : "commands"},
            {"note", "the simulated robot's true drive; the centre line is the course's"}}}};
}

}  // namespace spir::live
