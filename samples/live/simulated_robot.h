#pragma once
// The samples' simulated robot as a RobotBody: the default UGV on the
// driving-school course (samples/sim: Simulator for the world and the
// camera, RobotPlant for the body, with the typical disturbance), driven by
// the operator's inputs or by the samples' pure-pursuit script. It measures
// its true drive against the course's centre line.
//
// Thread safety: as RobotBody says (the camera renders with the Simulator's
// own scratch, which tick() does not touch).
#include "live/robot_body.h"

#include "sim/course.h"
#include "sim/plant.h"
#include "sim/simulator.h"

#include <memory>
#include <optional>
#include <string>

namespace spir::live {

class SimulatedRobot : public RobotBody {
 public:
  /// `size` the camera's WIDTHxHEIGHT; `script` drives by the samples'
  /// driver at `speed` m/s instead of the operator's inputs. Throws
  /// std::invalid_argument for a bad size or speed.
  SimulatedRobot(const std::string& size, bool script, double speed);

  const RobotDescription& description() const override { return robot_; }
  double period() const override { return plant_->period(); }
  void drive(double t, const DriveInputs& inputs) override;
  RobotState tick(double t) override;
  cv::Mat capture(const RobotState& state) override;
  std::vector<Eigen::Vector2d> centreLine() const override { return sim_.course().centreLine(); }
  nlohmann::json summary() const override;

 private:
  samples::Simulator sim_;
  RobotDescription robot_;
  std::unique_ptr<samples::RobotPlant> plant_;
  std::optional<samples::Driver> script_;
  double last_stamp_ = -1.0;  // the plant takes commands in increasing stamps
  double distance_ = 0.0;
  double off_line_max_ = 0.0;
  double off_line_sum_ = 0.0;
  std::uint64_t off_line_samples_ = 0;
  double arc_hint_ = 0.0;
};

}  // namespace spir::live
