#pragma once
// Configuration files: ROS camera_info YAML and the robot description YAML
// (reading and writing; the types they fill are robot_description.h's and
// raster's CameraModel).
//
// Every loader throws ConfigError on bad input; its message names the file
// (or source) and the key, e.g.
//   "robot.yaml: kinematics.wheelbase: must be a positive number (got -1)".
// Loaders are pure functions of their input and thread-safe.

#include "spir/engine/robot_description.h"
#include "spir/raster/camera.h"
#include "spir/util/input_error.h"

#include <Eigen/Geometry>

#include <array>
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

/// The rules every YAML file spir reads keeps beyond YAML itself, checked
/// on the text: no key twice in one mapping (YAML readers would silently
/// take one of them), and nesting within the parser's depth limit (refused
/// as such, not as a "bad file"). Throws ConfigError(source, the dotted key,
/// "key given twice") or ConfigError(source, "", "nested deeper than ...").
/// Every reader here calls it (through its parser); exposed for readers
/// outside the engine that parse YAML themselves.
void checkYamlStructure(const std::string& yaml_text, const std::string& source);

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
/// camera_info's rules, the same for the YAML file and the ROS message: the
/// lens by distortion_model (plumb_bob up to 5 coefficients, the rest 0;
/// rational_polynomial up to 8; equidistant up to 4; none or empty with
/// every coefficient 0). Throws std::invalid_argument saying what is wrong.
Distortion cameraInfoDistortion(const std::string& model, const std::vector<double>& d);
/// The camera for an image of width x height pixels from K (row-major 3x3,
/// no skew, positive focal lengths). Throws std::invalid_argument.
CameraModel cameraFromCameraInfo(int width, int height, const std::array<double, 9>& k,
                                 const Distortion& distortion);
CameraModel loadCameraInfo(const std::filesystem::path& path);
/// camera_info YAML for a model (identity rectification, P = [K | 0]).
std::string toCameraInfoYaml(const CameraModel& camera, const std::string& camera_name);
void saveCameraInfo(const std::filesystem::path& path, const CameraModel& camera,
                    const std::string& camera_name);

// --- robot description (types: robot_description.h) ---------------------------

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

}  // namespace spir
