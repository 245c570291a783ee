#pragma once
// A robot from the files users have: a robot description YAML, a URDF or a
// mesh file, and the visual model a description names. Every file is read
// within its budget (spir/util/file.h: regular files only). Pure functions of
// their files; thread-safe.

#include "spir/engine/robot_description.h"
#include "spir/raster/robot_model.h"

#include <filesystem>
#include <string>
#include <vector>

namespace spir {

/// The visual model a description names: its URDF (package://NAME/ resolved
/// to the folder above the URDF's own folder, ROS's package layout), its mesh
/// file, or else the built-in UGV sized to its body box, wheelbase, track and
/// wheel radius. Every file lies inside `robot.confined_to` when that is set
/// (a log's robot). Throws MeshError naming the file.
RobotModel robotModelFor(const RobotDescription& robot);

/// A robot from any file a user has: a robot description YAML (.yaml, .yml:
/// loadRobotDescription), a URDF (.urdf) or a mesh file (any other extension
/// Assimp reads). A URDF or mesh gives the drawn model and the body box (the
/// model's bounds in R); a URDF with front and rear, left and right wheel
/// links also gives the wheelbase, track and wheel radius (from where its
/// joints place the wheels); everything else (drive type, dynamics, camera
/// mount and intrinsics) comes from `base`, e.g. the log's description.
/// Throws ConfigError or MeshError naming the file.
RobotDescription loadRobot(const std::filesystem::path& path, const RobotDescription& base);

/// A robot described by URDF text that came without a file, as a ROS robot
/// publishes it on /robot_description: the model and the description that
/// loadRobot would give for it as a file. package://NAME/ resolves to the
/// first DIR/NAME among `package_path` (ROS's package layout); paths
/// without a scheme must be absolute. Every mesh file, however it is named
/// (package://, file:// or a path), must lie inside a `package_path`
/// folder as written (links in it are the user's): text from a recording
/// or the network reads no other file. The drive type is Ackermann when a
/// front wheel hangs from a revolute joint about a vertical axis, else skid
/// steer. R is the link `frame_link` (e.g. the odometry's child_frame_id)
/// when the URDF has it, else base_footprint, else the root. Throws
/// MeshError naming `source`.
struct RobotFromUrdf {
  RobotDescription description;
  RobotModel model;
};
RobotFromUrdf robotFromUrdfText(const std::string& xml, const std::string& source,
                                const std::vector<std::filesystem::path>& package_path,
                                const RobotDescription& base, const std::string& frame_link = {});

}  // namespace spir
