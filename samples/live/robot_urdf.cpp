#include "live/robot_urdf.h"

#include <spir/raster/colour.h>
#include <spir/util/format.h>

namespace spir::live {
namespace {

std::string xyz(const Eigen::Vector3d& v) {
  return formatExact(v.x()) + " " + formatExact(v.y()) + " " + formatExact(v.z());
}

bool isWheel(PartRole role) {
  return role != PartRole::kBody;
}

}  // namespace

std::string urdfFor(const RobotModel& model, DriveType drive) {
  std::string out = "<?xml version=\"1.0\"?>\n<robot name=\"" +
                    (model.name.empty() ? std::string("spir_robot") : model.name) +
                    "\">\n  <link name=\"base_link\"/>\n";
  for (std::size_t i = 0; i < model.parts.size(); ++i) {
    const RobotPart& part = model.parts[i];
    const TriangleMesh& mesh = model.meshes[part.mesh];
    const Eigen::AlignedBox3f b = mesh.bounds();
    const Eigen::Vector3d size = b.sizes().cast<double>();
    const Eigen::Vector3d centre = part.robot_T_part * b.center().cast<double>();
    const Eigen::Vector3f linear = part.colour.value_or(
        mesh.materials.empty() ? Eigen::Vector3f(0.5f, 0.5f, 0.5f) : mesh.materials[0].diffuse);
    const std::string name = part.name.empty() ? "part_" + std::to_string(i) : part.name;
    std::string geometry;
    std::string rpy = "0 0 0";
    if (isWheel(part.role)) {
      geometry = "<cylinder radius=\"" + formatExact(0.5 * size.z()) + "\" length=\"" +
                 formatExact(size.y()) + "\"/>";
      rpy = formatExact(M_PI / 2) + " 0 0";  // URDF cylinders run along z
    } else {
      geometry = "<box size=\"" + xyz(size) + "\"/>";
    }
    const bool steered =
        drive == DriveType::kAckermann &&
        (part.role == PartRole::kFrontLeftWheel || part.role == PartRole::kFrontRightWheel);
    const std::string joint_type =
        steered ? "revolute" : (isWheel(part.role) ? "continuous" : "fixed");
    const std::string axis = steered ? "0 0 1" : "0 1 0";
    out += "  <link name=\"" + name + "\">\n    <visual>\n      <origin xyz=\"0 0 0\" rpy=\"" +
           rpy + "\"/>\n      <geometry>" + geometry + "</geometry>\n      <material name=\"" +
           name + "_colour\"><color rgba=\"" + formatExact(linearToSrgb(linear.x())) + " " +
           formatExact(linearToSrgb(linear.y())) + " " + formatExact(linearToSrgb(linear.z())) +
           " 1\"/></material>\n    </visual>\n  </link>\n";
    out += "  <joint name=\"" + name + "_joint\" type=\"" + joint_type +
           "\">\n    <parent link=\"base_link\"/>\n    <child link=\"" + name +
           "\"/>\n    <origin xyz=\"" + xyz(centre) + "\" rpy=\"0 0 0\"/>\n";
    if (joint_type != "fixed") out += "    <axis xyz=\"" + axis + "\"/>\n";
    if (steered) out += "    <limit lower=\"-0.7\" upper=\"0.7\" effort=\"10\" velocity=\"1\"/>\n";
    out += "  </joint>\n";
  }
  return out + "</robot>\n";
}

}  // namespace spir::live
