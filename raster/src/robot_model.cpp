#include "spir/raster/robot_model.h"

#include "spir/raster/colour.h"
#include "spir/util/file.h"
#include "spir/util/utf8.h"

#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <optional>

namespace spir {

std::size_t RobotModel::triangleCount() const {
  std::size_t count = 0;
  for (const RobotPart& part : parts) count += meshes[part.mesh].triangleCount();
  return count;
}

Eigen::AlignedBox3d RobotModel::bounds() const {
  Eigen::AlignedBox3d box;
  for (const RobotPart& part : parts) {
    const Eigen::AlignedBox3f b = meshes[part.mesh].bounds();
    for (int i = 0; i < 8; ++i) {
      box.extend(part.robot_T_part *
                 b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(i)).cast<double>());
    }
  }
  return box;
}

RobotModel defaultRobotModel(const UgvShape& shape) {
  RobotModel model;
  model.name = "spir-ugv";
  const Eigen::Vector3f body_colour(0.75f, 0.42f, 0.05f);  // safety orange, linear
  const Eigen::Vector3f dark(0.03f, 0.03f, 0.03f);
  const Eigen::Vector3f grey(0.25f, 0.25f, 0.27f);
  const Eigen::Vector3d lo = shape.body.min();
  const Eigen::Vector3d hi = shape.body.max();
  const double r = shape.wheel_radius;
  const auto add = [&](TriangleMesh mesh, const std::string& name, const Eigen::Vector3d& at,
                       PartRole role) {
    model.meshes.push_back(std::move(mesh));
    RobotPart part;
    part.name = name;
    part.mesh = model.meshes.size() - 1;
    part.robot_T_part.translation() = at;
    part.role = role;
    model.parts.push_back(part);
  };
  // Chassis from just above the wheel centres to 60 % of the height; a cabin on
  // its rear half; a mast carrying the camera above the front axle.
  const double chassis_top = lo.z() + 0.6 * (hi.z() - lo.z());
  const Eigen::Vector3d chassis_size(hi.x() - lo.x(), hi.y() - lo.y() - 2 * shape.wheel_width,
                                     chassis_top - r);
  add(boxMesh(chassis_size.cast<float>(), body_colour), "chassis",
      {0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), r + 0.5 * chassis_size.z()},
      PartRole::kBody);
  const Eigen::Vector3d cabin_size(0.45 * (hi.x() - lo.x()), chassis_size.y() * 0.9,
                                   hi.z() - chassis_top);
  add(boxMesh(cabin_size.cast<float>(), grey), "cabin",
      {lo.x() + 0.5 * cabin_size.x() + 0.05, 0.0, chassis_top + 0.5 * cabin_size.z()},
      PartRole::kBody);
  const auto wheel =
      cylinderMesh(static_cast<float>(r), static_cast<float>(shape.wheel_width), 24, dark);
  const double y = 0.5 * shape.track;
  add(wheel, "front_left_wheel", {shape.wheelbase, y, r}, PartRole::kFrontLeftWheel);
  add(wheel, "front_right_wheel", {shape.wheelbase, -y, r}, PartRole::kFrontRightWheel);
  add(wheel, "rear_left_wheel", {0.0, y, r}, PartRole::kRearLeftWheel);
  add(wheel, "rear_right_wheel", {0.0, -y, r}, PartRole::kRearRightWheel);
  return model;
}

RobotModel meshRobotModel(TriangleMesh mesh, const std::string& name) {
  RobotModel model;
  model.name = name;
  model.meshes.push_back(std::move(mesh));
  RobotPart part;
  part.name = name;
  model.parts.push_back(part);
  return model;
}

namespace {

Eigen::Isometry3d toIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z)
          .normalized()
          .toRotationMatrix();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return t;
}

PartRole roleOf(const std::string& link) {
  const auto has = [&](const char* s) { return link.find(s) != std::string::npos; };
  if (!has("wheel")) return PartRole::kBody;
  if (has("front_left")) return PartRole::kFrontLeftWheel;
  if (has("front_right")) return PartRole::kFrontRightWheel;
  if (has("rear_left")) return PartRole::kRearLeftWheel;
  if (has("rear_right")) return PartRole::kRearRightWheel;
  return PartRole::kBody;
}

}  // namespace

namespace {

// The URDF's text: a regular file within the budget, UTF-8 (TinyXML, under
// liburdfdom, reads a UTF-8 sequence cut short by the end of the text past
// its buffer: found by the URDF fuzz target).
urdf::ModelInterfaceSharedPtr parseUrdfXml(const std::string& xml, const std::string& what) {
  urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(xml);
  if (!model || !model->getRoot()) throw MeshError(what, "not a valid URDF");
  return model;
}

// A steering knuckle: a front wheel below a revolute joint about z.
bool steersFrontWheels(const urdf::ModelInterface& model) {
  for (const auto& [name, link] : model.links_) {
    const PartRole role = roleOf(name);
    if (role != PartRole::kFrontLeftWheel && role != PartRole::kFrontRightWheel) continue;
    for (urdf::LinkConstSharedPtr l = link; l && l->parent_joint; l = l->getParent()) {
      const urdf::JointConstSharedPtr& j = l->parent_joint;
      if (j->type == urdf::Joint::REVOLUTE && std::abs(j->axis.z) > 0.9) return true;
    }
  }
  return false;
}

// Every link's pose in the root frame at zero joint positions, and the links
// root first.
struct LinkTree {
  std::map<std::string, Eigen::Isometry3d> root_T_link;
  std::vector<urdf::LinkConstSharedPtr> order;
};

// Walks the tree from the root. A link met twice closes a cycle (root -> a
// -> b -> c -> a walked forever); the links own their children, so a cycle
// of them would never be freed: it is broken before the error is thrown.
LinkTree walkLinks(urdf::ModelInterface& model, const std::string& what, std::size_t max_links) {
  LinkTree tree;
  tree.order.push_back(model.getRoot());
  tree.root_T_link[tree.order.front()->name] = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < tree.order.size(); ++i) {
    for (const urdf::LinkSharedPtr& child : tree.order[i]->child_links) {
      if (tree.root_T_link.count(child->name)) {
        for (auto& [name, link] : model.links_) {
          link->child_links.clear();
          link->child_joints.clear();
        }
        throw MeshError(what, "the joints form a cycle at link '" + child->name + "'");
      }
      if (tree.order.size() >= max_links) {
        throw MeshError(what, "more than " + std::to_string(max_links) + " links");
      }
      tree.root_T_link[child->name] =
          tree.root_T_link[tree.order[i]->name] *
          toIsometry(child->parent_joint->parent_to_joint_origin_transform);
      tree.order.push_back(child);
    }
  }
  return tree;
}

// R's link: the one asked for, else base_footprint when there is one, else
// the root. Returns robot_T_root.
Eigen::Isometry3d robotFrame(const LinkTree& tree, const UrdfOptions& options,
                             const std::string& what) {
  std::string frame = options.frame_link;
  if (!options.preferred_frame_link.empty() && tree.root_T_link.count(options.preferred_frame_link))
    frame = options.preferred_frame_link;
  if (frame.empty()) {
    frame = tree.root_T_link.count("base_footprint") ? "base_footprint" : tree.order.front()->name;
  }
  const auto it = tree.root_T_link.find(frame);
  if (it == tree.root_T_link.end()) throw MeshError(what, "no link named '" + frame + "'");
  return it->second.inverse();
}

// A mesh file a visual names: package://NAME/ from the options' search path,
// file:// as an absolute path, else relative to the URDF.
std::filesystem::path resolveMeshFile(const std::string& filename, const std::string& link,
                                      const std::string& what,
                                      const std::filesystem::path& relative_to,
                                      const UrdfOptions& options) {
  const std::string scheme = "package://";
  if (filename.rfind(scheme, 0) == 0) {
    const std::string rest = filename.substr(scheme.size());
    const std::string package = rest.substr(0, rest.find('/'));
    for (const auto& [name, dir] : options.packages) {
      if (name == package) return dir / rest.substr(rest.find('/') + 1);
    }
    throw MeshError(what,
                    "link '" + link + "': package '" + package + "' is not in the search path");
  }
  if (filename.rfind("file://", 0) == 0) return std::filesystem::path(filename.substr(7));
  std::filesystem::path p(filename);
  return p.is_relative() ? relative_to / p : p;
}

// The meshes of a URDF's visuals, each file (at each scale) loaded once.
class UrdfMeshes {
 public:
  UrdfMeshes(const std::string& what, const std::filesystem::path& relative_to,
             const UrdfOptions& options, RobotModel& model)
      : what_(what), relative_to_(relative_to), options_(options), model_(model) {}

  // The index in model.meshes of a visual's geometry.
  std::size_t meshFor(const urdf::Geometry& geometry, const std::string& link) {
    if (geometry.type == urdf::Geometry::MESH) {
      return fileMesh(static_cast<const urdf::Mesh&>(geometry), link);
    }
    model_.meshes.push_back(primitive(geometry));
    return model_.meshes.size() - 1;
  }

 private:
  std::size_t fileMesh(const urdf::Mesh& m, const std::string& link) {
    const std::filesystem::path file =
        resolveMeshFile(m.filename, link, what_, relative_to_, options_);
    const std::string key = file.string() + "@" + std::to_string(m.scale.x) + "," +
                            std::to_string(m.scale.y) + "," + std::to_string(m.scale.z);
    if (const auto it = loaded_.find(key); it != loaded_.end()) return it->second;
    TriangleMesh mesh;
    try {
      mesh = loadMesh(file, options_.mesh);
    } catch (const MeshError& e) {
      throw MeshError(what_, "link '" + link + "': " + e.what());
    }
    for (auto& p : mesh.positions) {
      p = p.cwiseProduct(Eigen::Vector3f(m.scale.x, m.scale.y, m.scale.z));
    }
    model_.meshes.push_back(std::move(mesh));
    return loaded_[key] = model_.meshes.size() - 1;
  }

  // Boxes, cylinders (along z in URDF) and spheres, grey.
  static TriangleMesh primitive(const urdf::Geometry& geometry) {
    const Eigen::Vector3f grey(0.5f, 0.5f, 0.5f);
    switch (geometry.type) {
      case urdf::Geometry::BOX: {
        const auto& b = static_cast<const urdf::Box&>(geometry);
        return boxMesh(Eigen::Vector3f(b.dim.x, b.dim.y, b.dim.z), grey);
      }
      case urdf::Geometry::CYLINDER: {
        const auto& c = static_cast<const urdf::Cylinder&>(geometry);
        TriangleMesh along_z;  // cylinderMesh runs along y
        along_z.append(cylinderMesh(c.radius, c.length, 32, grey),
                       Eigen::Affine3f(Eigen::AngleAxisf(M_PI / 2, Eigen::Vector3f::UnitX())));
        return along_z;
      }
      case urdf::Geometry::SPHERE:
        return sphereMesh(static_cast<const urdf::Sphere&>(geometry).radius, 24, grey);
      default:
        return {};
    }
  }

  const std::string& what_;
  const std::filesystem::path& relative_to_;
  const UrdfOptions& options_;
  RobotModel& model_;
  std::map<std::string, std::size_t> loaded_;  // mesh file + scale -> mesh index
};

// A visual's material colour (linear), its own or the URDF's named one.
std::optional<Eigen::Vector3f> visualColour(const urdf::ModelInterface& model,
                                            const urdf::Visual& visual) {
  urdf::MaterialSharedPtr material = visual.material;
  if (!material && !visual.material_name.empty())
    material = model.getMaterial(visual.material_name);
  if (!material) return std::nullopt;
  return srgbToLinear(Eigen::Vector3f(material->color.r, material->color.g, material->color.b));
}

}  // namespace

std::string readUrdfText(const std::filesystem::path& path, std::uintmax_t max_bytes) {
  std::string xml;
  try {
    xml = readBoundedFile(path, max_bytes);
  } catch (const InputError& e) {
    throw MeshError(path.string(), "the URDF: " + e.problem());
  }
  if (!isWellFormedUtf8(xml, true)) throw MeshError(path.string(), "not UTF-8 text");
  return xml;
}

RobotModel loadUrdfModel(const std::filesystem::path& path, const UrdfOptions& options) {
  return parseUrdfModel(readUrdfText(path, options.max_bytes), path.string(), path.parent_path(),
                        options);
}

RobotModel parseUrdfModel(const std::string& xml, const std::string& source,
                          const std::filesystem::path& relative_to, const UrdfOptions& options) {
  if (xml.size() > options.max_bytes) {
    throw MeshError(
        source, "the URDF: larger than the " + std::to_string(options.max_bytes) + "-byte limit");
  }
  if (!isWellFormedUtf8(xml, true)) throw MeshError(source, "not UTF-8 text");
  const urdf::ModelInterfaceSharedPtr urdf_model = parseUrdfXml(xml, source);
  const LinkTree tree = walkLinks(*urdf_model, source, options.max_links);
  const Eigen::Isometry3d robot_T_root = robotFrame(tree, options, source);
  RobotModel model;
  model.name = urdf_model->getName();
  model.steered_front_wheels = steersFrontWheels(*urdf_model);
  UrdfMeshes meshes(source, relative_to, options, model);
  for (const urdf::LinkConstSharedPtr& link : tree.order) {
    for (const urdf::VisualSharedPtr& visual : link->visual_array) {
      if (!visual || !visual->geometry) continue;
      RobotPart part;
      part.name = link->name;
      part.role = roleOf(link->name);
      part.robot_T_part =
          robot_T_root * tree.root_T_link.at(link->name) * toIsometry(visual->origin);
      part.colour = visualColour(*urdf_model, *visual);
      part.mesh = meshes.meshFor(*visual->geometry, link->name);
      model.parts.push_back(part);
    }
  }
  if (model.parts.empty()) throw MeshError(source, "the URDF has no visual elements");
  return model;
}

std::vector<std::string> urdfPackageNames(const std::string& xml) {
  std::vector<std::string> names;
  const std::string marker = "package://";
  for (std::size_t at = xml.find(marker); at != std::string::npos; at = xml.find(marker, at + 1)) {
    const std::size_t begin = at + marker.size();
    const std::size_t end = xml.find('/', begin);
    if (end == std::string::npos) break;
    std::string name = xml.substr(begin, end - begin);
    if (std::find(names.begin(), names.end(), name) == names.end())
      names.push_back(std::move(name));
  }
  return names;
}

void steeredPartTransforms(const RobotModel& model, double front_left, double front_right,
                           std::vector<Eigen::Isometry3d>& out) {
  out.resize(model.parts.size());
  for (std::size_t i = 0; i < model.parts.size(); ++i) {
    const RobotPart& part = model.parts[i];
    Eigen::Isometry3d& t = out[i];
    t = part.robot_T_part;
    const double angle = part.role == PartRole::kFrontLeftWheel    ? front_left
                         : part.role == PartRole::kFrontRightWheel ? front_right
                                                                   : 0.0;
    if (angle != 0.0) {
      // Turn about the robot's vertical axis through the part's origin.
      t.linear() =
          Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix() * t.linear();
    }
  }
}

std::vector<Eigen::Isometry3d> steeredPartTransforms(const RobotModel& model, double front_left,
                                                     double front_right) {
  std::vector<Eigen::Isometry3d> transforms;
  steeredPartTransforms(model, front_left, front_right, transforms);
  return transforms;
}

std::vector<Eigen::Vector3d> outlinePoints(const RobotModel& model, int directions) {
  directions = std::max(1, directions);
  // The Fibonacci lattice: z evenly spaced, longitude by the golden angle.
  std::vector<Eigen::Vector3f> lattice(static_cast<std::size_t>(directions));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < directions; ++i) {
    const double z = 1.0 - (2.0 * i + 1.0) / directions;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    lattice[static_cast<std::size_t>(i)] =
        Eigen::Vector3d(r * std::cos(golden * i), r * std::sin(golden * i), z).cast<float>();
  }
  // The search runs in float; the points found are placed in double, as the
  // ray caster places the parts.
  std::vector<float> best(lattice.size(), -std::numeric_limits<float>::infinity());
  std::vector<std::pair<const RobotPart*, const Eigen::Vector3f*>> support(lattice.size());
  for (const RobotPart& part : model.parts) {
    const Eigen::Affine3f robot_T_part = part.robot_T_part.cast<float>();
    for (const Eigen::Vector3f& local : model.meshes[part.mesh].positions) {
      const Eigen::Vector3f p = robot_T_part * local;
      for (std::size_t k = 0; k < lattice.size(); ++k) {
        const float along = lattice[k].dot(p);
        if (along > best[k]) {
          best[k] = along;
          support[k] = {&part, &local};
        }
      }
    }
  }
  std::vector<Eigen::Vector3d> points;
  for (const auto& [part, local] : support) {
    if (!part) continue;  // a model without vertices
    const Eigen::Vector3d p = part->robot_T_part * local->cast<double>();
    if (std::find(points.begin(), points.end(), p) == points.end()) points.push_back(p);
  }
  return points;
}

}  // namespace spir
