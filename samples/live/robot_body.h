#pragma once
// The robot itself, as the live link's robot side (RobotNode) drives it: its
// description, a controller tick, the operator's inputs and its camera. The
// simulated robot of the samples is one (SimulatedRobot); a real robot's
// odometry, drive and camera would be another behind the same interface, and
// RobotNode's link shaping and DDS stay as they are.
//
// Times are seconds of the robot's run (0 at its start); states are stamped
// on that clock (RobotNode adds the wall clock's epoch on the wire).
//
// Thread safety: tick() and drive() are called from RobotNode's loop;
// capture() from its camera worker, one call at a time, while the loop goes
// on calling tick(). An implementation keeps the two apart.
#include <spir/engine/config.h>
#include <spir/engine/kinematics.h>
#include <spir/engine/pose_history.h>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include <Eigen/Core>

#include <vector>

namespace spir::live {

class RobotBody {
 public:
  virtual ~RobotBody() = default;
  /// Kinematics, dynamics, camera (intrinsics and mount).
  virtual const RobotDescription& description() const = 0;
  /// s between ticks.
  virtual double period() const = 0;
  /// The operator's inputs, arrived at run time t (increasing); they act from
  /// the next tick.
  virtual void drive(double t, const DriveInputs& inputs) = 0;
  /// One controller tick ending at run time t: the state then (stamped t).
  virtual RobotState tick(double t) = 0;
  /// The camera's frame at `state` (CV_8UC3 BGR, the description's camera size).
  virtual cv::Mat capture(const RobotState& state) = 0;
  /// A closed centre line of the course driven, for the session log; empty
  /// when there is none.
  virtual std::vector<Eigen::Vector2d> centreLine() const { return {}; }
  /// What the body knows of its drive, for summary.json (e.g. the truth).
  virtual nlohmann::json summary() const { return nlohmann::json::object(); }
};

}  // namespace spir::live
