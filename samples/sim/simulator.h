#pragma once
// The synthetic drive behind spir_sim and the ground-truth tests: the
// driving-school world, a robot that follows the commands of a seeded
// pure-pursuit driver at up to 1 m/s (sent at the command rate, reaching the
// robot after the command delay, acting through the robot's response model
// and an optional disturbance: plant.h), its onboard camera, and the true
// third-person view of world and robot from any camera. Everything is drawn
// by raster's one ray caster. The driver is a script that sees the true
// state when it sends; it is not a model of an operator.
//
// Frames: world W (z up), robot R (rear axle on the ground), camera optical
// frames; metres, radians, seconds of robot time from 0.
//
// Thread safety: a Simulator is read-only after construction except for the
// render scratch; call render*() from one thread at a time.

#include <spir/log/log.h>
#include "sim/course.h"
#include "sim/plant.h"

#include <spir/raster/ray_caster.h>
#include <spir/raster/robot_model.h>

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>

namespace spir::samples {

struct SimSettings {
  double duration = 267.0;  ///< s of driving (one 252.8 m lap at 1 m/s with 5 % slip)
  double speed = 1.0;       ///< m/s, the robot's top speed
  std::uint64_t seed = 1;   ///< the driver's wander (0: exactly on the centre line)
  int width = 640;          ///< onboard camera, pixels
  int height = 480;
  double horizontal_fov = 60.0 * M_PI / 180.0;  ///< rad (the paper's front camera: 60 deg)
  /// kPinhole: an undistorted camera (fov below 180 deg); kFisheye: an
  /// equidistant lens (theta_d = theta: f = (width / 2) / (fov / 2)), a wide
  /// angle camera up to 180 deg across its width.
  enum class Lens { kPinhole, kFisheye } lens = Lens::kPinhole;
  double image_rate = 10.0;    ///< Hz
  double pose_rate = 50.0;     ///< Hz (a multiple of image_rate)
  int jpeg_quality = 90;       ///< of the logged images (the link re-encodes)
  double command_rate = 25.0;  ///< Hz, the driver's commands (the pose rate a multiple)
  Seconds command_delay{0.5};  ///< station to robot (the paper links' preset)
  Disturbance disturbance = Disturbance::typical();
};

class Simulator {
 public:
  /// Throws std::invalid_argument for non-positive sizes, rates or speed, or
  /// a pose rate that is not a whole multiple of the image rate.
  explicit Simulator(SimSettings settings);

  /// The robot a simulator with `settings` drives (the default UGV with the
  /// settings' camera, a controller tick per pose), without building one.
  static RobotDescription robotFor(const SimSettings& settings);

  const SimSettings& settings() const { return settings_; }
  const Course& course() const { return course_; }
  const RobotDescription& robot() const { return robot_; }
  const CameraModel& camera() const { return camera_; }

  /// The true states at the pose rate, from t = 0 to the duration. Speed and
  /// steering are what the robot's odometry reports (plant.h).
  const std::vector<RobotState>& truth() const { return truth_; }
  /// The driver's commands, stamped when sent (station clock = robot clock).
  const std::vector<OperatorCommand>& commands() const { return commands_; }
  /// The true state at robot time t (interpolated; clamped to the drive).
  RobotState truthAt(RobotTime t) const;

  /// What the onboard camera sees at `state` (CV_8UC3 BGR).
  void renderOnboard(const RobotState& state, cv::Mat& out);
  /// The true third-person view: the world and the real robot at `robot`
  /// (front wheels steered) seen by `camera` at world_T_camera. `robot_mask`
  /// (optional) gets CV_8UC1 255 where the robot is the nearest surface with
  /// coverage > 0.5.
  void renderThirdPerson(const CameraModel& camera, const Pose3& world_T_camera,
                         const RobotState& robot, cv::Mat& out, cv::Mat* robot_mask = nullptr);

  /// Writes the drive as a log (images at the image rate, poses at the pose
  /// rate, the centre line): a directory, or an MCAP session when `dir` ends
  /// in ".mcap". `progress` (optional) gets the fraction done.
  /// Returns the number of images written.
  std::size_t writeLog(const std::filesystem::path& dir,
                       const std::function<void(double)>& progress = {});

 private:
  SimSettings settings_;
  Course course_;
  RobotDescription robot_;
  CameraModel camera_;
  std::vector<RobotState> truth_;
  std::vector<OperatorCommand> commands_;
  RayCaster world_;
  RayCaster robot_caster_;
  RobotLayer world_layer_;
  RobotLayer robot_layer_;
  std::vector<Eigen::Isometry3d> part_transforms_;
};

}  // namespace spir::samples
