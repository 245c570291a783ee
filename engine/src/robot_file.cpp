#include "spir/engine/robot_file.h"

#include "spir/engine/config.h"
#include "spir/util/file.h"

#include <algorithm>

namespace spir {

namespace {

// Every package://NAME/ the URDF names resolves to the folder above the
// URDF's own (ROS's package layout: NAME/urdf/robot.urdf, NAME/meshes/...).
UrdfOptions rosPackageLayout(const std::filesystem::path& urdf) {
  const std::string text = readUrdfText(urdf, UrdfOptions{}.max_bytes);
  UrdfOptions options;
  const std::filesystem::path package_root = urdf.parent_path().parent_path();
  const std::string marker = "package://";
  for (std::size_t at = text.find(marker); at != std::string::npos;
       at = text.find(marker, at + 1)) {
    const std::size_t begin = at + marker.size();
    const std::size_t end = text.find('/', begin);
    if (end == std::string::npos) break;
    const std::string name = text.substr(begin, end - begin);
    const bool known = std::any_of(options.packages.begin(), options.packages.end(),
                                   [&](const auto& p) { return p.first == name; });
    if (!known) options.packages.emplace_back(name, package_root);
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

}  // namespace

RobotDescription loadRobot(const std::filesystem::path& path, const RobotDescription& base) {
  const std::string ext = lowerExtension(path);
  if (ext == ".yaml" || ext == ".yml") return loadRobotDescription(path);
  RobotDescription robot = base;
  robot.mesh.clear();
  robot.urdf.clear();
  robot.mesh_placement = {};
  robot.name = path.stem().string();
  (ext == ".urdf" ? robot.urdf : robot.mesh) = std::filesystem::absolute(path).lexically_normal();
  const RobotModel model = robotModelFor(robot);
  const Eigen::AlignedBox3d bounds = model.bounds();
  if (!(bounds.max().z() > 0.0)) {
    throw MeshError(path.string(), "the model lies below the ground (its top at z = " +
                                       std::to_string(bounds.max().z()) + " m in R)");
  }
  robot.body = bounds;
  if (!robot.urdf.empty()) kinematicsFromWheels(model, robot);
  return robot;
}

RobotModel robotModelFor(const RobotDescription& robot) {
  if (!robot.urdf.empty()) return loadUrdfModel(robot.urdf, rosPackageLayout(robot.urdf));
  if (!robot.mesh.empty()) {
    TriangleMesh file = loadMesh(robot.mesh);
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
