#include "live/messages.h"

#include <spir/engine/pose.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstring>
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

Topics topicsFor(const std::string& ros_namespace) {
  std::string prefix = "rt/";
  if (!ros_namespace.empty()) {
    std::string ns = ros_namespace;
    if (ns.front() == '/') ns.erase(0, 1);
    std::size_t start = 0;
    while (true) {
      const std::size_t slash = ns.find('/', start);
      if (!rosToken(ns.substr(start, slash - start))) {
        throw std::invalid_argument("namespace '" + ros_namespace +
                                    "': ROS names are tokens of [A-Za-z0-9_], not starting with "
                                    "a digit, separated by single '/'");
      }
      if (slash == std::string::npos) break;
      start = slash + 1;
    }
    prefix += ns + "/";
  }
  return {prefix + "camera/image_raw/compressed", prefix + "odom", prefix + "cmd_vel",
          prefix + "spir/clock_probe", prefix + "spir/clock_reply"};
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
  m.child_frame_id = text("base_link");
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

Decoded<RobotState> decodeOdometry(const nav_msgs_msg_dds__Odometry_& m,
                                   const Kinematics& kinematics) {
  const std::optional<double> stamp = fromTime(m.header.stamp);
  if (!stamp) return {std::nullopt, "bad_stamp"};
  RobotState s;
  s.stamp = robotTime(*stamp);
  const auto& o = m.pose.pose.orientation;
  // Eigen's matrix formula assumes a unit quaternion: (0, 0, 0, 0) or
  // (2, 0, 0, 0) would come out as the identity, a robot drawn at yaw 0. A
  // quaternion off unit length by more than rounding is refused; one within
  // kUnitQuaternionTolerance is normalised.
  const Eigen::Quaterniond q(o.w, o.x, o.y, o.z);
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kUnitQuaternionTolerance)) {
    return {std::nullopt, "non_unit_quaternion"};
  }
  s.world_T_robot = Pose3::Identity();
  s.world_T_robot.linear() = q.normalized().toRotationMatrix();
  s.world_T_robot.translation() =
      Eigen::Vector3d(m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z);
  s.speed = m.twist.twist.linear.x;
  s.yaw_rate = m.twist.twist.angular.z;
  s.steering = kinematics.type == DriveType::kAckermann
                   ? bicycleSteering(kinematics.wheelbase, s.speed, s.yaw_rate)
                   : s.yaw_rate;
  if (!std::isfinite(s.speed) || !std::isfinite(s.yaw_rate)) {
    s.steering = std::numeric_limits<double>::quiet_NaN();  // refused by the engine
  }
  return {s, {}};
}

sensor_msgs_msg_dds__CompressedImage_ encodeImage(double stamp,
                                                  const std::vector<std::uint8_t>& jpeg) {
  sensor_msgs_msg_dds__CompressedImage_ m{};
  m.header.stamp = toTime(stamp);
  m.header.frame_id = text("camera");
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
  // ROS's image_transport writes "jpeg" or "<encoding>; jpeg compressed <encoding>".
  if (m.format == nullptr || std::strstr(m.format, "jpeg") == nullptr) {
    return {std::nullopt, "unsupported_format"};
  }
  if (m.data._length > kMaxImageBytes) return {std::nullopt, "too_large"};
  ImageMessage image{robotTime(*stamp), {}, camera, robot_T_camera, std::nullopt};
  if (m.data._length > 0 && m.data._buffer != nullptr) {
    image.jpeg.assign(m.data._buffer, m.data._buffer + m.data._length);
  }
  return {std::move(image), {}};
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

}  // namespace spir::live
