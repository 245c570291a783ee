#include "live/messages.h"

#include <spir/engine/config.h>
#include <spir/engine/pose.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <iterator>
#include <limits>
#include <stdexcept>

namespace spir::live {
namespace {

char* text(const char* s) {
  return const_cast<char*>(s);
}  // the C structs take char*

bool rosToken(const std::string& token) {
  if (token.empty() || std::isdigit(static_cast<unsigned char>(token[0]))) return false;
  for (const char c : token) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) return false;
  }
  return true;
}

}  // namespace

namespace {

const char* const kStreamKeys[] = {"odom",    "image",     "camera_info",
                                   "cmd_vel", "tf_static", "robot_description"};

// A ROS name: tokens separated by single '/', with a leading '/' when absolute.
void checkRosName(const std::string& name, const std::string& what) {
  std::string body = name;
  if (!body.empty() && body.front() == '/') body.erase(0, 1);
  std::size_t start = 0;
  while (true) {
    const std::size_t slash = body.find('/', start);
    if (!rosToken(body.substr(start, slash - start))) {
      throw std::invalid_argument(what + " '" + name +
                                  "': ROS names are tokens of [A-Za-z0-9_], not starting with "
                                  "a digit, separated by single '/'");
    }
    if (slash == std::string::npos) break;
    start = slash + 1;
  }
}

// The DDS topic of a ROS name under `prefix` ("rt/" or "rt/ns/").
std::string ddsTopic(const std::string& prefix, const std::string& name) {
  return name.front() == '/' ? "rt/" + name.substr(1) : prefix + name;
}

}  // namespace

void addTopicRemap(const std::string& option, TopicRemap& remap) {
  const std::size_t at = option.find(":=");
  if (at == std::string::npos) {
    throw std::invalid_argument("--topic '" + option + "': expected KEY:=NAME");
  }
  std::string key = option.substr(0, at);
  if (!key.empty() && key.front() == '/') key.erase(0, 1);
  if (std::find(std::begin(kStreamKeys), std::end(kStreamKeys), key) == std::end(kStreamKeys)) {
    std::string keys;
    for (const char* k : kStreamKeys) keys += std::string(keys.empty() ? "" : ", ") + k;
    throw std::invalid_argument("--topic '" + option + "': KEY is one of " + keys);
  }
  const std::string name = option.substr(at + 2);
  checkRosName(name, "--topic " + key);
  remap.names[key] = name;
}

Topics topicsFor(const std::string& ros_namespace, const TopicRemap& remap) {
  std::string prefix = "rt/";
  if (!ros_namespace.empty()) {
    checkRosName(ros_namespace, "namespace");
    prefix += (ros_namespace.front() == '/' ? ros_namespace.substr(1) : ros_namespace) + "/";
  }
  const auto name = [&](const std::string& key, const std::string& fallback) {
    const auto it = remap.names.find(key);
    return it == remap.names.end() ? fallback : it->second;
  };
  const std::string image = name("image", "camera/image_raw/compressed");
  // image_transport: the camera_info beside the base topic (the image topic
  // without its transport's last name).
  std::string base = image;
  if (const std::size_t slash = base.rfind('/'); slash != std::string::npos && slash > 0) {
    base.erase(slash);  // a/b/image_raw/compressed -> a/b/image_raw
  }
  const std::size_t slash = base.rfind('/');
  const std::string info =
      slash == std::string::npos ? "camera_info" : base.substr(0, slash + 1) + "camera_info";
  Topics t;
  t.images = ddsTopic(prefix, image);
  t.camera_info = ddsTopic(prefix, name("camera_info", info));
  t.states = ddsTopic(prefix, name("odom", "odom"));
  t.commands = ddsTopic(prefix, name("cmd_vel", "cmd_vel"));
  t.tf_static = ddsTopic(prefix, name("tf_static", "/tf_static"));
  t.robot_description = ddsTopic(prefix, name("robot_description", "robot_description"));
  t.probes = prefix + "spir/clock_probe";
  t.replies = prefix + "spir/clock_reply";
  return t;
}

builtin_interfaces_msg_dds__Time_ toTime(double seconds) {
  builtin_interfaces_msg_dds__Time_ t{};
  if (!std::isfinite(seconds)) return t;
  double whole = std::floor(seconds);
  auto nanos = static_cast<std::int64_t>(std::llround((seconds - whole) * 1e9));
  if (nanos >= 1'000'000'000) {
    whole += 1.0;
    nanos -= 1'000'000'000;
  }
  const double lo = 0.0;
  const double hi = std::numeric_limits<std::int32_t>::max();
  if (whole < lo) return t;
  if (whole > hi) {
    t.sec = std::numeric_limits<std::int32_t>::max();
    return t;
  }
  t.sec = static_cast<std::int32_t>(whole);
  t.nanosec = static_cast<std::uint32_t>(nanos);
  return t;
}

std::optional<double> fromTime(const builtin_interfaces_msg_dds__Time_& t) {
  if (t.nanosec >= 1'000'000'000u) return std::nullopt;
  return static_cast<double>(t.sec) + 1e-9 * static_cast<double>(t.nanosec);
}

nav_msgs_msg_dds__Odometry_ encodeOdometry(const RobotState& state, double stamp,
                                           const Kinematics& kinematics) {
  nav_msgs_msg_dds__Odometry_ m{};
  m.header.stamp = toTime(stamp);
  m.header.frame_id = text("odom");
  m.child_frame_id = text(kBaseFrame);
  const Eigen::Vector3d p = state.world_T_robot.translation();
  const Eigen::Quaterniond q(state.world_T_robot.rotation());
  m.pose.pose.position = {p.x(), p.y(), p.z()};
  m.pose.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
  m.twist.twist.linear.x = state.speed;
  m.twist.twist.angular.z = kinematics.type == DriveType::kAckermann
                                ? turnRate(kinematics, inputsOf(kinematics, state))
                                : state.yaw_rate;
  return m;
}

namespace {
ros2::Vector3 vector3(const geometry_msgs_msg_dds__Vector3_& v) {
  return {v.x, v.y, v.z};
}
ros2::Vector3 vector3(const geometry_msgs_msg_dds__Point_& v) {
  return {v.x, v.y, v.z};
}
ros2::Quaternion quaternion(const geometry_msgs_msg_dds__Quaternion_& q) {
  return {q.x, q.y, q.z, q.w};
}
ros2::Time time(const builtin_interfaces_msg_dds__Time_& t) {
  return {t.sec, t.nanosec};
}
std::string str(const char* s) {
  return s ? s : "";
}
}  // namespace

Decoded<RobotState> decodeOdometry(const nav_msgs_msg_dds__Odometry_& m,
                                   const Kinematics& kinematics) {
  ros2::Odometry o;
  o.header.stamp = time(m.header.stamp);
  o.position = vector3(m.pose.pose.position);
  o.orientation = quaternion(m.pose.pose.orientation);
  o.linear = vector3(m.twist.twist.linear);
  o.angular = vector3(m.twist.twist.angular);
  return ros2::stateFromOdometry(o, kinematics);
}

sensor_msgs_msg_dds__CompressedImage_ encodeImage(double stamp,
                                                  const std::vector<std::uint8_t>& jpeg) {
  sensor_msgs_msg_dds__CompressedImage_ m{};
  m.header.stamp = toTime(stamp);
  m.header.frame_id = text(kCameraFrame);
  m.format = text("jpeg");
  m.data._buffer = const_cast<std::uint8_t*>(jpeg.data());  // the C struct is not const
  m.data._length = static_cast<std::uint32_t>(jpeg.size());
  m.data._maximum = m.data._length;
  m.data._release = false;
  return m;
}

Decoded<ImageMessage> decodeImage(const sensor_msgs_msg_dds__CompressedImage_& m,
                                  const CameraModel& camera, const Pose3& robot_T_camera) {
  const std::optional<double> stamp = fromTime(m.header.stamp);
  if (!stamp) return {std::nullopt, "bad_stamp"};
  const std::string compression = imageCompression(m.format, m.data._buffer, m.data._length);
  if (compression != "jpeg") return {std::nullopt, compression};
  if (m.data._length > kMaxImageBytes) return {std::nullopt, "too_large"};
  ImageMessage image{robotTime(*stamp), {}, camera, robot_T_camera, std::nullopt};
  if (m.data._length > 0 && m.data._buffer != nullptr) {
    image.jpeg.assign(m.data._buffer, m.data._buffer + m.data._length);
  }
  return {std::move(image), {}};
}

std::string imageCompression(const char* format, const std::uint8_t* data, std::size_t size) {
  std::string f = format ? format : "";
  if (f.empty()) {  // image_transport decodes by the content
    if (data && size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) return "jpeg";
    if (data && size >= 8 && std::memcmp(data, "\x89PNG\r\n\x1a\n", 8) == 0) {
      return "unsupported_format_png";
    }
    return "unsupported_format";
  }
  // "<encoding>; <compression> compressed <encoding>", or the compression alone.
  if (const std::size_t semi = f.find(';'); semi != std::string::npos) f.erase(0, semi + 1);
  const std::size_t begin = f.find_first_not_of(' ');
  f = begin == std::string::npos ? "" : f.substr(begin);
  f = f.substr(0, f.find(' '));
  for (char& c : f) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (f == "jpeg" || f == "jpg") return "jpeg";
  if (f == "png") return "unsupported_format_png";
  return "unsupported_format";
}

Decoded<CameraModel> decodeCameraInfo(const sensor_msgs_msg_dds__CameraInfo_& m) {
  if (m.d._length > 64 || (m.d._length > 0 && m.d._buffer == nullptr)) {
    return {std::nullopt, "bad_camera_info"};
  }
  ros2::CameraInfo info;
  info.width = m.width;
  info.height = m.height;
  info.distortion_model = str(m.distortion_model);
  info.d.assign(m.d._buffer, m.d._buffer + m.d._length);
  std::copy(std::begin(m.k), std::end(m.k), info.k.begin());
  info.binning_x = m.binning_x;
  info.binning_y = m.binning_y;
  info.roi_x_offset = m.roi.x_offset;
  info.roi_y_offset = m.roi.y_offset;
  info.roi_width = m.roi.width;
  info.roi_height = m.roi.height;
  return ros2::cameraFromInfo(info);
}

sensor_msgs_msg_dds__CameraInfo_ encodeCameraInfo(double stamp, const CameraModel& camera,
                                                  const char* frame_id, std::vector<double>& d) {
  sensor_msgs_msg_dds__CameraInfo_ m{};
  m.header.stamp = toTime(stamp);
  m.header.frame_id = text(frame_id);
  m.width = static_cast<std::uint32_t>(camera.width());
  m.height = static_cast<std::uint32_t>(camera.height());
  const Distortion& l = camera.distortion();
  m.distortion_model = text(toString(l.model));
  if (l.model == DistortionModel::kEquidistant) {
    d = {l.k1, l.k2, l.k3, l.k4};
  } else if (l.model == DistortionModel::kRationalPolynomial) {
    d = {l.k1, l.k2, l.p1, l.p2, l.k3, l.k4, l.k5, l.k6};
  } else {
    d = {l.k1, l.k2, l.p1, l.p2, l.k3};
  }
  m.d._buffer = d.data();
  m.d._length = m.d._maximum = static_cast<std::uint32_t>(d.size());
  m.d._release = false;
  const double k[9] = {camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1};
  std::copy(std::begin(k), std::end(k), m.k);
  m.r[0] = m.r[4] = m.r[8] = 1.0;
  const double p[12] = {camera.fx(), 0, camera.cx(), 0, 0, camera.fy(), camera.cy(), 0, 0, 0, 1, 0};
  std::copy(std::begin(p), std::end(p), m.p);
  return m;
}

int TransformTree::add(const tf2_msgs_msg_dds__TFMessage_& message) {
  if (message.transforms._length > 0 && message.transforms._buffer == nullptr) return 1;
  ros2::TfMessage m;
  for (std::uint32_t i = 0; i < message.transforms._length; ++i) {
    const geometry_msgs_msg_dds__TransformStamped_& t = message.transforms._buffer[i];
    ros2::TransformStamped r;
    r.header.frame_id = str(t.header.frame_id);
    r.child_frame_id = str(t.child_frame_id);
    r.translation = vector3(t.transform.translation);
    r.rotation = quaternion(t.transform.rotation);
    m.transforms.push_back(std::move(r));
  }
  return ros2::TransformTree::add(m);
}

geometry_msgs_msg_dds__TransformStamped_ encodeTransform(const char* parent, const char* child,
                                                         const Pose3& parent_T_child) {
  geometry_msgs_msg_dds__TransformStamped_ t{};
  t.header.frame_id = text(parent);
  t.child_frame_id = text(child);
  const Eigen::Vector3d p = parent_T_child.translation();
  const Eigen::Quaterniond q(parent_T_child.rotation());
  t.transform.translation = {p.x(), p.y(), p.z()};
  t.transform.rotation = {q.x(), q.y(), q.z(), q.w()};
  return t;
}

geometry_msgs_msg_dds__Twist_ encodeTwist(const DriveInputs& inputs, const Kinematics& kinematics) {
  geometry_msgs_msg_dds__Twist_ m{};
  m.linear.x = inputs.speed;
  m.angular.z = turnRate(kinematics, inputs);
  return m;
}

Decoded<DriveInputs> decodeTwist(const geometry_msgs_msg_dds__Twist_& m,
                                 const Kinematics& kinematics, double previous_steering) {
  if (!std::isfinite(m.linear.x) || !std::isfinite(m.angular.z)) {
    return {std::nullopt, "non_finite"};
  }
  DriveInputs inputs;
  inputs.speed = m.linear.x;
  if (kinematics.type == DriveType::kAckermann) {
    inputs.steering = std::abs(inputs.speed) < 1e-3
                          ? previous_steering
                          : bicycleSteering(kinematics.wheelbase, inputs.speed, m.angular.z);
  } else {
    inputs.steering = m.angular.z;
  }
  return {inputs, {}};
}

geometry_msgs_msg_dds__TwistStamped_ encodeTwistStamped(const DriveInputs& inputs,
                                                        const Kinematics& kinematics,
                                                        double stamp) {
  geometry_msgs_msg_dds__TwistStamped_ m{};
  m.header.stamp = toTime(stamp);
  m.header.frame_id = text(kBaseFrame);
  m.twist = encodeTwist(inputs, kinematics);
  return m;
}

}  // namespace spir::live
