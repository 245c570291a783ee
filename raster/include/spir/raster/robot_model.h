#pragma once
// A robot's visual model: meshes placed as parts in the robot frame R.
//
// Each part is one mesh (shared between parts: the Husky's four wheels are
// one mesh) at a rest pose robot_T_part. Wheel parts carry a role so that a
// renderer can steer them per frame without touching the mesh. Frame R:
// origin on the ground (rear-axle centre, or a skid-steer base's centre), x
// forward, y left, z up; metres. Plain values, read-only after loading.

#include "spir/raster/mesh.h"

#include <Eigen/Geometry>

#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace spir {

enum class PartRole { kBody, kFrontLeftWheel, kFrontRightWheel, kRearLeftWheel, kRearRightWheel };

struct RobotPart {
  std::string name;
  std::size_t mesh = 0;  ///< index into RobotModel::meshes
  Eigen::Isometry3d robot_T_part = Eigen::Isometry3d::Identity();
  PartRole role = PartRole::kBody;
  std::optional<Eigen::Vector3f> colour;  ///< overrides the mesh's materials (linear RGB)
};

struct RobotModel {
  std::string name;
  std::vector<TriangleMesh> meshes;
  std::vector<RobotPart> parts;
  /// True when a URDF hangs a front wheel from a revolute joint about a
  /// vertical axis (a steering knuckle: Ackermann steering); false for a
  /// skid-steer or differential base, a mesh and the built-in UGV.
  bool steered_front_wheels = false;

  /// Triangles as drawn (a mesh used by four parts counts four times).
  std::size_t triangleCount() const;
  /// Bounds of all parts at rest, in R.
  Eigen::AlignedBox3d bounds() const;
};

/// The shape of the built-in UGV: a 1.6 m x 0.7 m x 0.7 m body whose rear
/// axle is 0.3 m ahead of its rear face. The one source of the default robot's
/// size: the engine's default RobotDescription takes its values from here.
struct UgvShape {
  Eigen::AlignedBox3d body{Eigen::Vector3d(-0.3, -0.35, 0.0), Eigen::Vector3d(1.3, 0.35, 0.7)};
  double wheelbase = 1.0;
  double track = 0.6;
  double wheel_radius = 0.2;
  double wheel_width = 0.14;
};

/// A procedural UGV needing no file: a chassis above the wheels, a cabin, a
/// camera mast and four wheels (front wheels steerable).
RobotModel defaultRobotModel(const UgvShape& shape = {});

/// A one-part model from a mesh (frame R = the mesh's frame).
RobotModel meshRobotModel(TriangleMesh mesh, const std::string& name);

struct UrdfOptions {
  /// package://NAME/ resolves to the folder given for NAME.
  std::vector<std::pair<std::string, std::filesystem::path>> packages;
  /// The link whose frame is R; empty: base_footprint if present, else the root.
  std::string frame_link;
  /// R's link when the URDF has one of this name (e.g. the odometry's
  /// child_frame_id); otherwise frame_link's rule.
  std::string preferred_frame_link;
  MeshLoadOptions mesh;
  std::size_t max_links = 1000;         ///< a larger tree is refused
  std::uintmax_t max_bytes = 16 << 20;  ///< a larger URDF file is refused, unread
};

/// Assembles a robot from a URDF's visual elements at zero joint positions:
/// meshes (each file loaded once, scaled as the URDF says) and boxes,
/// cylinders and spheres, with their origins and material colours. Links
/// named like "front_left_wheel" become steerable wheel parts. Throws
/// MeshError naming the file (and link) on any problem, a cycle among the
/// joints, or a file or tree beyond the options' budgets.
RobotModel loadUrdfModel(const std::filesystem::path& path, const UrdfOptions& options = {});
/// The same from URDF text that came without a file (ROS's
/// /robot_description topic): `source` names it in errors; mesh paths that
/// are neither package:// nor file:// are relative to `relative_to`. The
/// text is held to options.max_bytes and must be well-formed UTF-8.
RobotModel parseUrdfModel(const std::string& xml, const std::string& source,
                          const std::filesystem::path& relative_to,
                          const UrdfOptions& options = {});

/// The package names a URDF's package://NAME/ URIs use, each once, in order.
std::vector<std::string> urdfPackageNames(const std::string& xml);

/// A URDF file's text as loadUrdfModel reads it: a regular file of at most
/// `max_bytes` (spir/util/file.h's rules), well-formed UTF-8, else MeshError
/// naming the file. It never blocks on a FIFO or reads a device.
std::string readUrdfText(const std::filesystem::path& path, std::uintmax_t max_bytes);

/// The model's outline at rest, in R (metres): for each of `directions`
/// directions spread evenly over the sphere (a Fibonacci lattice), the
/// vertex of any part farthest along it, each vertex once. Any view that has
/// the whole model in front of it sees the model's extent as nearly that of
/// these points: at 512 directions, over 200 views from 0.8 to 20 m, within
/// 0.06 % of the vertices' extent for the default UGV and 0.33 % for the
/// Husky (RobotModel.*OutlineSpansWhatEveryVertexSpans). Costs one pass over
/// every vertex per direction, once (about a tenth of a second for the
/// 134k-triangle Husky). Pure and thread-safe; directions below 1 count as 1.
std::vector<Eigen::Vector3d> outlinePoints(const RobotModel& model, int directions = 512);

/// Part transforms for one frame: every part at rest, front wheels turned
/// about their vertical axes by the given angles (radians, left positive).
std::vector<Eigen::Isometry3d> steeredPartTransforms(const RobotModel& model, double front_left,
                                                     double front_right);
/// The same into `out`, reusing its storage (no allocation once sized).
void steeredPartTransforms(const RobotModel& model, double front_left, double front_right,
                           std::vector<Eigen::Isometry3d>& out);

}  // namespace spir
