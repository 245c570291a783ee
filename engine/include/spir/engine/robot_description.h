#pragma once
// What the engine knows of a robot: its body, kinematics, response to
// commands, camera mount and visual model. Plain values, no I/O (reading and
// writing them as YAML is config.h's; loading a URDF or mesh robot_file.h's).
// Frame R (docs/spec.md §2): origin at the rear-axle centre on the ground, x
// forward, y left, z up; metres, radians, seconds. Copyable; no shared state.

#include "spir/engine/pose.h"
#include "spir/raster/camera.h"
#include "spir/raster/robot_model.h"

#include <Eigen/Geometry>

#include <filesystem>
#include <optional>
#include <string>

namespace spir {

enum class DriveType {
  kAckermann,  ///< steered front wheels; centre of rotation from the steering angle
  kSkidSteer,  ///< centre of rotation from (speed, yaw rate)
};

struct Kinematics {
  DriveType type = DriveType::kAckermann;
  double wheelbase =
      UgvShape{}.wheelbase;  ///< m, rear to front axle (Ackermann); axle spacing (skid-steer)
  double track = UgvShape{}.track;  ///< m, between left and right wheel centres
  double max_steering = 0.6;        ///< rad, bicycle-model limit (Ackermann only)
};

/// How the robot answers a command (docs/spec.md §9): the model the simulator drives
/// and the engine predicts with. The robot's controller runs every
/// `control_period`; at each tick it takes the newest command that has
/// arrived and moves its inputs towards it:
///
///   speed    v += clamp((v_cmd - v) (1 - exp(-dt / speed_time_constant)),
///                       -max_acceleration dt, +max_acceleration dt)
///   steering d += clamp(d_cmd - d, -max_steering_rate dt, +max_steering_rate dt)
///
/// (steering is the bicycle-model angle for Ackermann robots, in rad, and the
/// yaw rate for skid-steer ones, in rad/s; its rate limit is then rad/s^2),
/// then drives one exact constant-curvature arc at the new inputs for dt.
struct Dynamics {
  double speed_time_constant = 0.3;  ///< s, first-order speed lag (0: none)
  double max_acceleration = 1.0;     ///< m/s^2, > 0
  double max_steering_rate = 1.0;    ///< rad/s (Ackermann) or rad/s^2 (skid-steer), > 0
  double control_period = 0.02;      ///< s, the controller's tick, > 0
};

/// The axis a mesh file calls up.
enum class UpAxis {
  kZ,  ///< ROS, URDF, most CAD exports: x forward, y left, z up already
  kY,  ///< glTF (and many game assets): +Y up, +Z forward, +X left
};

/// Where a mesh file sits in R when it is given without a URDF:
///   p_R = robot_T_mesh * (up turn) * (scale .* p_file)
/// The up turn takes a Y-up file's (+Z forward, +X left, +Y up) to R's (x
/// forward, y left, z up); scale is per axis (0.001 for a millimetre file).
struct MeshPlacement {
  Pose3 robot_T_mesh = Pose3::Identity();
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  ///< > 0 on each axis
  UpAxis up = UpAxis::kZ;

  /// The whole map from file coordinates to R.
  Eigen::Affine3d robot_T_file() const;
  bool isIdentity() const;
};

/// What the engine knows of the robot. Frame R: origin at the rear-axle
/// centre on the ground, x forward, y left, z up; metres and radians.
struct RobotDescription {
  std::string name = "robot";
  /// The body's bounding box in R. Its top (max z) is the robot height h of
  /// the zoom (docs/spec.md §5), measured from the ground.
  Eigen::AlignedBox3d body = UgvShape{}.body;
  Kinematics kinematics;
  Dynamics dynamics;  ///< the response to commands (defaults when not given)
  double wheel_radius = UgvShape{}.wheel_radius;  ///< m
  /// Camera mount, optical frame C to R.
  Pose3 robot_T_camera = Pose3::Identity();
  /// Optional intrinsics of the onboard camera.
  std::optional<CameraModel> camera;
  /// Optional visual model; absolute paths once loaded. Empty: the built-in model.
  std::filesystem::path mesh;
  MeshPlacement mesh_placement;  ///< where `mesh` sits in R
  std::filesystem::path urdf;
  /// When not empty, the folder every file of the model must lie inside:
  /// the mesh or URDF, the URDF's meshes and the meshes' textures and side
  /// files (MeshLoadOptions::allowed, links followed). A log's robot is confined to
  /// the log's folder; empty (a robot the user names): anywhere.
  std::filesystem::path confined_to;

  double height() const { return body.max().z(); }
};

/// The small built-in UGV the demo and the simulator use when no file is given.
RobotDescription defaultRobotDescription();

}  // namespace spir
