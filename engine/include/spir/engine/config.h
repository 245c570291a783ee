#pragma once
// Configuration files: ROS camera_info YAML and the robot description YAML.
//
// Every loader throws ConfigError on bad input; its message names the file
// (or source) and the key, e.g.
//   "robot.yaml: kinematics.wheelbase: must be a positive number (got -1)".
// Loaders are pure functions of their input and thread-safe.

#include "spir/engine/link_model.h"
#include "spir/engine/pose.h"
#include "spir/raster/camera.h"
#include "spir/raster/robot_model.h"
#include "spir/util/input_error.h"

#include <Eigen/Geometry>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

namespace spir {

/// The loaders read regular files of at most this many bytes (1 MiB), and
/// refuse others unread.
inline constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;

/// A configuration file or text that cannot be taken: source() names the
/// file (or source), key() the dotted key, as "source: key: problem".
class ConfigError : public InputError {
 public:
  ConfigError(std::string source, std::string key, const std::string& problem)
      : InputError(std::move(source), 0, std::move(key), problem) {}
};

/// The text of a configuration file: a regular file of at most
/// kMaxConfigBytes, else ConfigError ("not a regular file", "larger than").
std::string readConfigFile(const std::filesystem::path& path);

// --- camera_info --------------------------------------------------------------

/// Parses the ROS camera_info YAML layout (image_width, image_height,
/// camera_matrix, distortion_model, distortion_coefficients,
/// rectification_matrix, projection_matrix). distortion_model is
/// "plumb_bob" (up to 5 coefficients, the rest zero-filled),
/// "rational_polynomial" (up to 8, k1 k2 p1 p2 k3 k4 k5 k6), "equidistant"
/// (fisheye, up to 4: k1 k2 k3 k4, as image_geometry and cv::fisheye read
/// them), or empty / "none" with no non-zero coefficient. `source` names
/// the input in errors.
CameraModel parseCameraInfo(const std::string& yaml_text, const std::string& source);
CameraModel loadCameraInfo(const std::filesystem::path& path);
/// camera_info YAML for a model (identity rectification, P = [K | 0]).
std::string toCameraInfoYaml(const CameraModel& camera, const std::string& camera_name);
void saveCameraInfo(const std::filesystem::path& path, const CameraModel& camera,
                    const std::string& camera_name);

// --- robot description --------------------------------------------------------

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

/// How the robot answers a command (SPEC §9): the model the simulator drives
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
  /// the zoom (SPEC §5), measured from the ground.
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

  double height() const { return body.max().z(); }
};

/// The small built-in UGV the demo and the simulator use when no file is given.
RobotDescription defaultRobotDescription();

/// Parses a robot description. Relative mesh, urdf and camera_info paths are
/// resolved against base_dir. Layout:
///
///   name: ugv
///   body: {min: [-0.3, -0.35, 0.0], max: [1.3, 0.35, 0.7]}
///   kinematics: {type: ackermann, wheelbase: 1.0, track: 0.6, max_steering: 0.6}
///   wheel_radius: 0.2
///   dynamics: {speed_time_constant: 0.3, max_acceleration: 1.0,   # optional,
///              max_steering_rate: 1.0, control_period: 0.02}      # each key too
///   camera_mount: {xyz: [1.0, 0.0, 1.1], rpy: [0.0, 0.2, 0.0]}
///   camera_info: camera.yaml        # optional
///   mesh: ugv.stl                   # optional, or  urdf: robot.urdf
///
/// `mesh` may instead be a mapping that places the file in R (MeshPlacement):
///
///   mesh: {file: rover.glb, up: y, scale: 0.001, xyz: [0.2, 0, 0], rpy: [0, 0, 0]}
///
/// (`scale` a number or [sx, sy, sz]; every key but `file` optional).
///
/// camera_mount gives the camera *body* frame (x forward, y left, z up, as in
/// ROS/URDF) in R with URDF roll-pitch-yaw (positive pitch looks down); the
/// optical frame follows by bodyToOptical().
RobotDescription parseRobotDescription(const std::string& yaml_text, const std::string& source,
                                       const std::filesystem::path& base_dir);
RobotDescription loadRobotDescription(const std::filesystem::path& path);

/// The YAML layout above for `robot`, which parseRobotDescription reads back
/// to the same values (to 1e-12). The camera intrinsics are not inlined: pass
/// the camera_info file name to reference (relative to the YAML's folder), or
/// an empty path for none. Mesh and URDF paths are written as given.
std::string toRobotDescriptionYaml(const RobotDescription& robot,
                                   const std::filesystem::path& camera_info = {});

// --- link scenarios -------------------------------------------------------------

/// Parses a link scenario (docs/link-faults.md); every key is optional:
///
///   name: outage-10s
///   base: paper-spir              # the preset to start from (default: ideal)
///   jpeg_quality: 50              # 1..100
///   clock_offset: 0.0             # s, robot = station + offset
///   command_delay: 0.5            # s, the uplink
///   images:                       # and the same keys for poses:
///     interval: 1.4               # s between sent messages
///     latency: 1.9                # s
///     bit_rate: 0                 # bit/s; 0: none
///     jitter: 0                   # s
///     loss: 0.3                   # independent loss per sent message
///     burst: {p_enter: 0, p_leave: 1}
///     reorder: 0                  # held back by reorder_delay (s)
///     reorder_delay: 0.3
///     duplicate: 0                # a copy up to duplicate_delay (s) later
///     duplicate_delay: 0.05
///     outages: [[15, 25]]         # robot-time windows [begin, end) that lose all
///   clock_jump: {at: 20, by: 3600}  # the robot's clock steps (ClockJump)
///
/// Throws ConfigError naming the key for an unknown key, a value that is not
/// finite, or one the link model refuses (probabilities in [0, 1], times in
/// [0, kMaxLinkSeconds]; offsets and jumps within 1e9 s).
LinkScenario parseLinkScenario(const std::string& yaml_text, const std::string& source);
LinkScenario loadLinkScenario(const std::filesystem::path& path);

}  // namespace spir
