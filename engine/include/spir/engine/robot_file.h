#pragma once
// A robot from the files users have: a robot description YAML, a URDF or a
// mesh file, and the visual model a description names. Every file is read
// within its budget (spir/util/file.h: regular files only). Pure functions of
// their files; thread-safe.

#include "spir/engine/robot_description.h"
#include "spir/raster/robot_model.h"

#include <filesystem>

namespace spir {

/// The visual model a description names: its URDF (package://NAME/ resolved
/// to the folder above the URDF's own folder, ROS's package layout), its mesh
/// file, or else the built-in UGV sized to its body box, wheelbase, track and
/// wheel radius. Throws MeshError naming the file.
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

}  // namespace spir
