#include "spir/engine/robot_file.h"

#include "spir/engine/config.h"
#include "spir/util/file.h"

#include <algorithm>

namespace spir {

namespace {

// Every package://NAME/ the URDF names resolves to the folder above the
// URDF's own (ROS's package layout: NAME/urdf/robot.urdf, NAME/meshes/...);
// the meshes are loaded with `mesh`'s options.
UrdfOptions rosPackageLayout(const std::filesystem::path& urdf, const MeshLoadOptions& mesh) {
  UrdfOptions options;
  options.mesh = mesh;
  const std::filesystem::path package_root = urdf.parent_path().parent_path();
  for (const std::string& name : urdfPackageNames(readUrdfText(urdf, options.max_bytes))) {
    options.packages.emplace_back(name, package_root);
  }
  return options;
}

// Wheelbase, track and wheel radius from where the URDF's wheel joints place
// the wheel parts, where it has front and rear, left and right ones: the
// rolling radius is the wheel centre's height above the ground (frame R's
// origin is on the ground).
void kinematicsFromWheels(const RobotModel& model, RobotDescription& robot) {
  double front = 0, rear = 0, left = 0, right = 0, height = 0;
  int n_front = 0, n_rear = 0, n_left = 0, n_right = 0;
  for (const RobotPart& part : model.parts) {
    if (part.role == PartRole::kBody) continue;
    const Eigen::Vector3d centre = part.robot_T_part.translation();
    const bool is_front =
        part.role == PartRole::kFrontLeftWheel || part.role == PartRole::kFrontRightWheel;
    const bool is_left =
        part.role == PartRole::kFrontLeftWheel || part.role == PartRole::kRearLeftWheel;
    (is_front ? front : rear) += centre.x();
    ++(is_front ? n_front : n_rear);
    (is_left ? left : right) += centre.y();
    ++(is_left ? n_left : n_right);
    height += centre.z();
  }
  if (n_front == 0 || n_rear == 0 || n_left == 0 || n_right == 0) return;
  const double wheelbase = front / n_front - rear / n_rear;
  const double track = left / n_left - right / n_right;
  const double radius = height / (n_front + n_rear);
  if (wheelbase > 0.0) robot.kinematics.wheelbase = wheelbase;
  if (track > 0.0) robot.kinematics.track = track;
  if (radius > 0.0) robot.wheel_radius = radius;
}

// The body box from the model's bounds, and, for a URDF, the wheel geometry
// and the drive type.
void describeFromModel(const RobotModel& model, bool urdf, const std::string& what,
                       RobotDescription& robot) {
  const Eigen::AlignedBox3d bounds = model.bounds();
  if (!(bounds.max().z() > 0.0)) {
    throw MeshError(what, "the model lies below the ground (its top at z = " +
                              std::to_string(bounds.max().z()) + " m in R)");
  }
  robot.body = bounds;
  if (!urdf) return;
  kinematicsFromWheels(model, robot);
  robot.kinematics.type =
      model.steered_front_wheels ? DriveType::kAckermann : DriveType::kSkidSteer;
}

}  // namespace

RobotDescription loadRobot(const std::filesystem::path& path, const RobotDescription& base) {
  const std::string ext = lowerExtension(path);
  if (ext == ".yaml" || ext == ".yml") return loadRobotDescription(path);
  RobotDescription robot = base;
  robot.mesh.clear();
  robot.urdf.clear();
  robot.mesh_placement = {};
  robot.confined_to.clear();  // the user named this file
  robot.name = path.stem().string();
  (ext == ".urdf" ? robot.urdf : robot.mesh) = std::filesystem::absolute(path).lexically_normal();
  describeFromModel(robotModelFor(robot), !robot.urdf.empty(), path.string(), robot);
  return robot;
}

RobotFromUrdf robotFromUrdfText(const std::string& xml, const std::string& source,
                                const std::vector<std::filesystem::path>& package_path,
                                const RobotDescription& base, const std::string& frame_link) {
  UrdfOptions options;
  options.preferred_frame_link = frame_link;
  // A URDF that came without a file (a recording, the network) names meshes
  // that load only from the package path the user gave.
  options.mesh.allowed = AllowedFolders{package_path, false};
  for (const std::string& name : urdfPackageNames(xml.substr(0, options.max_bytes))) {
    for (const std::filesystem::path& dir : package_path) {
      std::error_code ec;
      if (std::filesystem::is_directory(dir / name, ec)) {
        options.packages.emplace_back(name, dir / name);
        break;
      }
    }
  }
  RobotFromUrdf out{base, parseUrdfModel(xml, source, std::filesystem::path(), options)};
  out.description.mesh.clear();
  out.description.urdf.clear();
  out.description.mesh_placement = {};
  out.description.confined_to.clear();
  out.description.name = out.model.name.empty() ? source : out.model.name;
  describeFromModel(out.model, true, source, out.description);
  return out;
}

RobotModel robotModelFor(const RobotDescription& robot) {
  MeshLoadOptions files;
  if (!robot.confined_to.empty()) files.allowed = AllowedFolders{{robot.confined_to}, true};
  if (!robot.urdf.empty()) {
    if (const std::string refusal = outsideAllowedFolders(robot.urdf, files); !refusal.empty()) {
      throw MeshError(robot.urdf.string(), refusal);
    }
    return loadUrdfModel(robot.urdf, rosPackageLayout(robot.urdf, files));
  }
  if (!robot.mesh.empty()) {
    TriangleMesh file = loadMesh(robot.mesh, files);
    if (robot.mesh_placement.isIdentity()) return meshRobotModel(std::move(file), robot.name);
    TriangleMesh placed;
    placed.append(file, robot.mesh_placement.robot_T_file().cast<float>());
    return meshRobotModel(std::move(placed), robot.name);
  }
  UgvShape shape;
  shape.body = robot.body;
  shape.wheelbase =
      robot.kinematics.wheelbase > 0.0 ? robot.kinematics.wheelbase : 0.6 * robot.body.sizes().x();
  shape.track = robot.kinematics.track;
  shape.wheel_radius = robot.wheel_radius;
  shape.wheel_width = std::clamp(shape.track * (0.14 / 0.6), 0.05, 0.3);  // the default UGV's ratio
  return defaultRobotModel(shape);
}

}  // namespace spir
