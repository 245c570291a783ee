#include "spir/engine/config.h"

#include "spir/engine/yaml_field.h"

#include "spir/util/file.h"
#include "spir/util/format.h"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

namespace spir {

namespace detail {

void checkNoDuplicateKeys(const YAML::Node& node, const std::string& source,
                          const std::string& key) {
  const auto path = [&](const std::string& name) { return key.empty() ? name : key + "." + name; };
  if (node.IsMap()) {
    std::vector<std::string> seen;
    for (const auto& entry : node) {
      const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : "?";
      if (std::find(seen.begin(), seen.end(), name) != seen.end()) {
        throw ConfigError(source, isPlainText(name) && name.size() <= 80 ? path(name) : key,
                          "key given twice");
      }
      seen.push_back(name);
      checkNoDuplicateKeys(entry.second, source, path(name));
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      checkNoDuplicateKeys(node[i], source, key + "[" + std::to_string(i) + "]");
    }
  }
}

YAML::Node loadYaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::DeepRecursion& e) {
    throw ConfigError(source, "",
                      "nested deeper than the YAML reader's limit (" + std::to_string(e.depth()) +
                          " levels, at line " + std::to_string(e.mark.line + 1) + ")");
  } catch (const YAML::Exception& e) {
    throw ConfigError(
        source, "", "YAML syntax error at line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

}  // namespace detail

void checkYamlStructure(const std::string& yaml_text, const std::string& source) {
  detail::checkNoDuplicateKeys(detail::loadYaml(yaml_text, source), source, "");
}

namespace {

using detail::Field;
using detail::parseYaml;

std::string joinNumbers(const std::vector<double>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) out += (i ? ", " : "") + formatExact(values[i]);
  return out + "]";
}

// distortion_model and distortion_coefficients, by cameraInfoDistortion's rule.
Distortion parseDistortion(const Field& root) {
  const std::string model =
      root.has("distortion_model") ? root.child("distortion_model").text() : "";
  std::vector<double> d;
  if (root.has("distortion_coefficients")) {
    d = root.child("distortion_coefficients").child("data").numbers(0, 8);
  }
  try {
    return cameraInfoDistortion(model, d);
  } catch (const std::invalid_argument& e) {
    const bool names_model =
        root.has("distortion_model") && std::string(e.what()).rfind("unsupported", 0) == 0;
    if (names_model || !root.has("distortion_coefficients")) {
      root.child(root.has("distortion_model") ? "distortion_model" : "distortion_coefficients")
          .fail(e.what());
    }
    root.child("distortion_coefficients").child("data").fail(e.what());
  }
}

}  // namespace

Distortion cameraInfoDistortion(const std::string& model, const std::vector<double>& d) {
  const auto padded = [&d](std::size_t n) {
    std::vector<double> p = d;
    p.resize(std::max(n, p.size()), 0.0);
    return p;
  };
  const auto most = [&](std::size_t n) {
    if (d.size() > n) {
      throw std::invalid_argument(model + " takes at most " + std::to_string(n) +
                                  " coefficients, got " + std::to_string(d.size()));
    }
  };
  if (model == "plumb_bob") {
    most(5);
    const std::vector<double> p = padded(5);
    return Distortion::plumbBob(p[0], p[1], p[2], p[3], p[4]);
  }
  if (model == "rational_polynomial") {
    most(8);
    const std::vector<double> p = padded(8);
    return Distortion::rationalPolynomial(p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]);
  }
  if (model == "equidistant") {
    most(4);
    const std::vector<double> p = padded(4);
    return Distortion::equidistant(p[0], p[1], p[2], p[3]);
  }
  if ((model.empty() || model == "none") &&
      std::all_of(d.begin(), d.end(), [](double v) { return v == 0.0; })) {
    return {};
  }
  throw std::invalid_argument("unsupported distortion model '" + model +
                              "' (supported: plumb_bob, rational_polynomial, equidistant, none)");
}

CameraModel cameraFromCameraInfo(int width, int height, const std::array<double, 9>& k,
                                 const Distortion& distortion) {
  if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
    throw std::invalid_argument("expected K = [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
  }
  if (!(k[0] > 0.0 && k[4] > 0.0)) throw std::invalid_argument("focal lengths must be positive");
  return CameraModel(width, height, k[0], k[4], k[2], k[5], distortion);
}

std::string readConfigFile(const std::filesystem::path& path) {
  try {
    return readBoundedFile(path, kMaxConfigBytes);
  } catch (const InputError& e) {
    throw ConfigError(e.source(), "", e.problem());
  }
}

CameraModel parseCameraInfo(const std::string& yaml_text, const std::string& source) {
  const Field root{source, parseYaml(yaml_text, source), ""};
  // camera_calibration_parsers' keys (ROS writes exactly these).
  root.onlyKeys({"image_width", "image_height", "camera_name", "camera_matrix", "distortion_model",
                 "distortion_coefficients", "rectification_matrix", "projection_matrix"});
  const int width = root.child("image_width").positiveInt();
  const int height = root.child("image_height").positiveInt();
  const Field k_field = root.child("camera_matrix");
  const std::vector<double> k = k_field.matrix(3, 3);
  const Distortion distortion = parseDistortion(root);
  std::array<double, 9> k9{};
  std::copy(k.begin(), k.end(), k9.begin());
  try {
    return cameraFromCameraInfo(width, height, k9, distortion);
  } catch (const std::invalid_argument& e) {
    k_field.fail(e.what());
  }
}

CameraModel loadCameraInfo(const std::filesystem::path& path) {
  return parseCameraInfo(readConfigFile(path), path.string());
}

std::string toCameraInfoYaml(const CameraModel& camera, const std::string& camera_name) {
  const Distortion& d = camera.distortion();
  // In OpenCV's (and camera_info's) order for the model.
  std::vector<double> coefficients;
  switch (d.model) {
    case DistortionModel::kPlumbBob:
      coefficients = {d.k1, d.k2, d.p1, d.p2, d.k3};
      break;
    case DistortionModel::kRationalPolynomial:
      coefficients = {d.k1, d.k2, d.p1, d.p2, d.k3, d.k4, d.k5, d.k6};
      break;
    case DistortionModel::kEquidistant:
      coefficients = {d.k1, d.k2, d.k3, d.k4};
      break;
  }
  std::ostringstream out;
  out << "image_width: " << camera.width() << "\n"
      << "image_height: " << camera.height() << "\n"
      << "camera_name: " << camera_name << "\n"
      << "camera_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << joinNumbers({camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1}) << "\n"
      << "distortion_model: " << toString(d.model) << "\n"
      << "distortion_coefficients:\n  rows: 1\n  cols: " << coefficients.size()
      << "\n  data: " << joinNumbers(coefficients) << "\n"
      << "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: "
      << joinNumbers({1, 0, 0, 0, 1, 0, 0, 0, 1}) << "\n"
      << "projection_matrix:\n  rows: 3\n  cols: 4\n  data: "
      << joinNumbers({camera.fx(), 0, camera.cx(), 0, 0, camera.fy(), camera.cy(), 0, 0, 0, 1, 0})
      << "\n";
  return out.str();
}

void saveCameraInfo(const std::filesystem::path& path, const CameraModel& camera,
                    const std::string& camera_name) {
  writeFileAtomically(path, toCameraInfoYaml(camera, camera_name));
}

namespace {

Dynamics parseDynamics(const Field& field) {
  field.onlyKeys(
      {"speed_time_constant", "max_acceleration", "max_steering_rate", "control_period"});
  Dynamics d;
  if (field.has("speed_time_constant")) {
    d.speed_time_constant = field.child("speed_time_constant").number();
    if (!(d.speed_time_constant >= 0.0 && d.speed_time_constant <= 60.0)) {
      field.child("speed_time_constant").fail("must lie in [0, 60] s");
    }
  }
  if (field.has("max_acceleration"))
    d.max_acceleration = field.child("max_acceleration").positive();
  if (field.has("max_steering_rate")) {
    d.max_steering_rate = field.child("max_steering_rate").positive();
  }
  if (field.has("control_period")) {
    d.control_period = field.child("control_period").positive();
    if (d.control_period < 1e-4 || d.control_period > 1.0) {
      field.child("control_period").fail("must lie in [0.0001, 1] s");
    }
  }
  return d;
}

MeshPlacement parsePlacement(const Field& mesh) {
  MeshPlacement placement;
  const Eigen::Vector3d xyz =
      mesh.has("xyz") ? mesh.child("xyz").vector3() : Eigen::Vector3d::Zero();
  const Eigen::Vector3d rpy =
      mesh.has("rpy") ? mesh.child("rpy").vector3() : Eigen::Vector3d::Zero();
  if (xyz.cwiseAbs().maxCoeff() > 1e3) mesh.child("xyz").fail("must lie within 1000 m");
  placement.robot_T_mesh = poseFromXyzRpy(xyz, rpy);
  if (mesh.has("scale")) {
    const Field scale = mesh.child("scale");
    placement.scale =
        scale.node.IsSequence() ? scale.vector3() : Eigen::Vector3d::Constant(scale.number());
    if (!(placement.scale.minCoeff() >= 1e-6 && placement.scale.maxCoeff() <= 1e6)) {
      scale.fail("must lie in [1e-6, 1e6] on every axis");
    }
  }
  if (mesh.has("up")) {
    const std::string up = mesh.child("up").text();
    if (up == "z") {
      placement.up = UpAxis::kZ;
    } else if (up == "y") {
      placement.up = UpAxis::kY;
    } else {
      mesh.child("up").fail("expected 'z' or 'y', got '" + up + "'");
    }
  }
  return placement;
}

}  // namespace

namespace {

Kinematics parseKinematics(const Field& kinematics) {
  kinematics.onlyKeys({"type", "wheelbase", "track", "max_steering"});
  Kinematics k;
  const std::string type = kinematics.child("type").text();
  if (type == "ackermann") {
    k.type = DriveType::kAckermann;
    k.wheelbase = kinematics.child("wheelbase").positive();
    k.max_steering = kinematics.child("max_steering").positive();
    if (k.max_steering >= M_PI / 2) kinematics.child("max_steering").fail("must be below pi/2 rad");
  } else if (type == "skid_steer") {
    k.type = DriveType::kSkidSteer;
    k.wheelbase = kinematics.has("wheelbase") ? kinematics.child("wheelbase").positive() : 0.0;
    k.max_steering = 0.0;
  } else {
    kinematics.child("type").fail("expected 'ackermann' or 'skid_steer', got '" + type + "'");
  }
  k.track = kinematics.child("track").positive();
  return k;
}

Eigen::AlignedBox3d parseBody(const Field& body) {
  body.onlyKeys({"min", "max"});
  const Eigen::Vector3d min = body.child("min").vector3();
  const Eigen::Vector3d max = body.child("max").vector3();
  if (!(max.array() > min.array()).all()) body.fail("max must exceed min on every axis");
  if (!(max.z() > 0.0)) body.child("max").fail("the body top (z) must be above the ground");
  return Eigen::AlignedBox3d(min, max);
}

// camera_info, mesh and urdf: files named relative to the description.
void parseFiles(const Field& root, const std::filesystem::path& base_dir, RobotDescription& robot) {
  const auto resolvePath = [&](std::filesystem::path path) {
    if (path.is_relative()) path = base_dir / path;
    return path.lexically_normal();
  };
  const auto resolve = [&](const std::string& key) { return resolvePath(root.child(key).text()); };
  if (root.has("camera_info")) {
    try {
      robot.camera = loadCameraInfo(resolve("camera_info"));
    } catch (const ConfigError& e) {
      root.child("camera_info").fail(e.what());
    }
  }
  if (root.has("mesh") && root.has("urdf")) root.fail("give either 'mesh' or 'urdf', not both");
  if (root.has("mesh")) {
    const Field mesh = root.child("mesh");
    if (mesh.node.IsMap()) {
      mesh.onlyKeys({"file", "xyz", "rpy", "scale", "up"});
      robot.mesh = resolvePath(mesh.child("file").text());
      robot.mesh_placement = parsePlacement(mesh);
    } else {
      robot.mesh = resolve("mesh");
    }
  }
  if (root.has("urdf")) robot.urdf = resolve("urdf");
}

}  // namespace

RobotDescription parseRobotDescription(const std::string& yaml_text, const std::string& source,
                                       const std::filesystem::path& base_dir) {
  const Field root{source, parseYaml(yaml_text, source), ""};
  root.onlyKeys({"name", "body", "kinematics", "wheel_radius", "dynamics", "camera_mount",
                 "camera_info", "mesh", "urdf"});
  RobotDescription robot;
  robot.name = root.child("name").text();
  robot.body = parseBody(root.child("body"));
  robot.kinematics = parseKinematics(root.child("kinematics"));
  robot.wheel_radius = root.child("wheel_radius").positive();
  if (root.has("dynamics")) robot.dynamics = parseDynamics(root.child("dynamics"));
  const Field mount = root.child("camera_mount");
  mount.onlyKeys({"xyz", "rpy"});
  robot.robot_T_camera =
      poseFromXyzRpy(mount.child("xyz").vector3(), mount.child("rpy").vector3()) * bodyToOptical();
  parseFiles(root, base_dir, robot);
  return robot;
}

RobotDescription loadRobotDescription(const std::filesystem::path& path) {
  return parseRobotDescription(readConfigFile(path), path.string(), path.parent_path());
}

namespace {

// Writes robot.yaml's keys, each block a flow map, in parseRobotDescription's
// terms.
class DescriptionWriter {
 public:
  DescriptionWriter() { out_.SetDoublePrecision(15); }

  void vector(const char* key, const Eigen::Vector3d& v) {
    out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginSeq << v.x() << v.y()
         << v.z() << YAML::EndSeq;
  }
  template <typename T>
  void value(const char* key, const T& v) {
    out_ << YAML::Key << key << YAML::Value << v;
  }
  void beginBlock(const char* key) {
    out_ << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  }
  void endBlock() { out_ << YAML::EndMap; }

  void kinematics(const Kinematics& k) {
    beginBlock("kinematics");
    value("type", k.type == DriveType::kAckermann ? "ackermann" : "skid_steer");
    if (k.wheelbase > 0.0) value("wheelbase", k.wheelbase);
    value("track", k.track);
    if (k.type == DriveType::kAckermann) value("max_steering", k.max_steering);
    endBlock();
  }
  void dynamics(const Dynamics& d) {
    beginBlock("dynamics");
    value("speed_time_constant", d.speed_time_constant);
    value("max_acceleration", d.max_acceleration);
    value("max_steering_rate", d.max_steering_rate);
    value("control_period", d.control_period);
    endBlock();
  }
  void mesh(const std::filesystem::path& file, const MeshPlacement& m) {
    if (m.isIdentity()) {
      value("mesh", file.string());
      return;
    }
    beginBlock("mesh");
    value("file", file.string());
    value("up", m.up == UpAxis::kY ? "y" : "z");
    vector("scale", m.scale);
    vector("xyz", m.robot_T_mesh.translation());
    vector("rpy", rpyOf(m.robot_T_mesh.linear()));
    endBlock();
  }

  YAML::Emitter& out() { return out_; }

 private:
  YAML::Emitter out_;
};

}  // namespace

std::string toRobotDescriptionYaml(const RobotDescription& robot,
                                   const std::filesystem::path& camera_info) {
  DescriptionWriter w;
  w.out() << YAML::BeginMap;
  w.value("name", robot.name);
  w.beginBlock("body");
  w.vector("min", robot.body.min());
  w.vector("max", robot.body.max());
  w.endBlock();
  w.kinematics(robot.kinematics);
  w.value("wheel_radius", robot.wheel_radius);
  w.dynamics(robot.dynamics);
  // The mount as the camera body frame in R (the optical frame is implied).
  const Pose3 robot_T_body = robot.robot_T_camera * bodyToOptical().inverse();
  w.beginBlock("camera_mount");
  w.vector("xyz", robot_T_body.translation());
  w.vector("rpy", rpyOf(robot_T_body.linear()));
  w.endBlock();
  if (!camera_info.empty()) w.value("camera_info", camera_info.string());
  if (!robot.mesh.empty()) w.mesh(robot.mesh, robot.mesh_placement);
  if (!robot.urdf.empty()) w.value("urdf", robot.urdf.string());
  w.out() << YAML::EndMap;
  return std::string(w.out().c_str()) + "\n";
}

}  // namespace spir
