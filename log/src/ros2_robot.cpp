// The robot-facing rules for ROS 2 messages (see ros2_robot.h).
#include <spir/log/ros2_robot.h>

#include <spir/engine/config.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace spir::ros2 {

std::optional<Pose3> poseFrom(const Vector3& t, const Quaternion& r) {
  // Eigen's matrix formula assumes a unit quaternion: (0, 0, 0, 0) or
  // (2, 0, 0, 0) would come out as the identity, a robot drawn at yaw 0. A
  // quaternion off unit length by more than rounding is refused; one within
  // the tolerance is normalised.
  const Eigen::Quaterniond q(r[3], r[0], r[1], r[2]);
  if (!(std::abs(q.norm() - 1.0) <= kUnitQuaternionTolerance)) return std::nullopt;
  if (!(std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2]))) return std::nullopt;
  Pose3 pose = Pose3::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = Eigen::Vector3d(t[0], t[1], t[2]);
  return pose;
}

Vector3 translationOf(const Pose3& pose) {
  const Eigen::Vector3d p = pose.translation();
  return {p.x(), p.y(), p.z()};
}

Quaternion rotationOf(const Pose3& pose) {
  const Eigen::Quaterniond q(pose.rotation());
  return {q.x(), q.y(), q.z(), q.w()};
}

double steeringFromTwist(const Kinematics& kinematics, double speed, double yaw_rate) {
  if (!std::isfinite(speed) || !std::isfinite(yaw_rate)) {
    return std::numeric_limits<double>::quiet_NaN();  // refused by the engine
  }
  return kinematics.type == DriveType::kAckermann
             ? bicycleSteering(kinematics.wheelbase, speed, yaw_rate)
             : yaw_rate;
}

Decoded<RobotState> stateFromOdometry(const Odometry& m, const Kinematics& kinematics) {
  if (m.header.stamp.nanosec >= 1000000000u) return {std::nullopt, "bad_stamp"};
  const Eigen::Quaterniond q(m.orientation[3], m.orientation[0], m.orientation[1],
                             m.orientation[2]);
  if (!(std::abs(q.norm() - 1.0) <= kUnitQuaternionTolerance))
    return {std::nullopt, "non_unit_quaternion"};
  RobotState s;
  s.stamp = robotTime(m.header.stamp.seconds());
  s.world_T_robot = Pose3::Identity();
  s.world_T_robot.linear() = q.normalized().toRotationMatrix();
  // A non-finite position is kept: the engine refuses it with its own reason.
  s.world_T_robot.translation() = Eigen::Vector3d(m.position[0], m.position[1], m.position[2]);
  s.speed = m.linear[0];
  s.yaw_rate = m.angular[2];
  s.steering = steeringFromTwist(kinematics, s.speed, s.yaw_rate);
  return {s, {}};
}

Odometry odometryFromState(const RobotState& state, const Kinematics& kinematics) {
  Odometry m;
  m.header.stamp = Time::fromSeconds(toSeconds(state.stamp));
  m.header.frame_id = "odom";
  m.child_frame_id = "base_link";
  m.position = translationOf(state.world_T_robot);
  m.orientation = rotationOf(state.world_T_robot);
  m.linear[0] = state.speed;
  m.angular[2] = kinematics.type == DriveType::kAckermann
                     ? turnRate(kinematics, inputsOf(kinematics, state))
                     : state.yaw_rate;
  return m;
}

Decoded<CameraModel> cameraFromInfo(const CameraInfo& m) {
  if (m.binning_x > 1 || m.binning_y > 1 ||
      ((m.roi_width != 0 || m.roi_height != 0) &&
       (m.roi_x_offset != 0 || m.roi_y_offset != 0 || m.roi_width != m.width ||
        m.roi_height != m.height))) {
    return {std::nullopt, "unsupported_binning_or_roi"};
  }
  if (m.d.size() > 64) return {std::nullopt, "bad_camera_info"};
  if (m.width == 0 || m.height == 0 || m.width > 1u << 16 || m.height > 1u << 16) {
    return {std::nullopt, "bad_camera_info"};
  }
  Distortion distortion;
  try {
    distortion = cameraInfoDistortion(m.distortion_model, m.d);
  } catch (const std::invalid_argument& e) {
    const bool unknown = std::string(e.what()).rfind("unsupported", 0) == 0;
    return {std::nullopt, unknown ? "unsupported_distortion_model" : "bad_camera_info"};
  }
  try {
    return {cameraFromCameraInfo(static_cast<int>(m.width), static_cast<int>(m.height), m.k,
                                 distortion),
            {}};
  } catch (const std::invalid_argument&) {
    return {std::nullopt, "bad_camera_info"};
  }
}

CameraInfo cameraInfoFor(const CameraModel& camera, const Time& stamp,
                         const std::string& frame_id) {
  CameraInfo m;
  m.header = {stamp, frame_id};
  m.width = static_cast<std::uint32_t>(camera.width());
  m.height = static_cast<std::uint32_t>(camera.height());
  const Distortion& l = camera.distortion();
  m.distortion_model = toString(l.model);
  if (l.model == DistortionModel::kEquidistant) {
    m.d = {l.k1, l.k2, l.k3, l.k4};
  } else if (l.model == DistortionModel::kRationalPolynomial) {
    m.d = {l.k1, l.k2, l.p1, l.p2, l.k3, l.k4, l.k5, l.k6};
  } else {
    m.d = {l.k1, l.k2, l.p1, l.p2, l.k3};
  }
  m.k = {camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1};
  m.r = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.p = {camera.fx(), 0, camera.cx(), 0, 0, camera.fy(), camera.cy(), 0, 0, 0, 1, 0};
  return m;
}

Twist twistFor(const DriveInputs& inputs, const Kinematics& kinematics) {
  Twist m;
  m.linear[0] = inputs.speed;
  m.angular[2] = turnRate(kinematics, inputs);
  return m;
}

TransformStamped transformOf(const std::string& parent, const std::string& child,
                             const Pose3& parent_T_child, const Time& stamp) {
  TransformStamped t;
  t.header = {stamp, parent};
  t.child_frame_id = child;
  t.translation = translationOf(parent_T_child);
  t.rotation = rotationOf(parent_T_child);
  return t;
}

int TransformTree::add(const TfMessage& message) {
  int refused = 0;
  for (const TransformStamped& t : message.transforms) {
    const std::string& parent = t.header.frame_id;
    const std::string& child = t.child_frame_id;
    const std::optional<Pose3> pose = poseFrom(t.translation, t.rotation);
    if (parent.empty() || child.empty() || parent == child || !pose ||
        (parent_.size() >= kMaxFrames && !parent_.count(child))) {
      ++refused;
      continue;
    }
    parent_[child] = {parent, *pose};
  }
  return refused;
}

std::optional<std::pair<std::string, Pose3>> TransformTree::fromRoot(
    const std::string& frame) const {
  Pose3 frame_in_root = Pose3::Identity();
  std::string at = frame;
  for (std::size_t steps = 0; steps <= parent_.size(); ++steps) {
    const auto it = parent_.find(at);
    if (it == parent_.end()) return std::make_pair(at, frame_in_root);
    frame_in_root = it->second.parent_T_child * frame_in_root;
    at = it->second.parent;
  }
  return std::nullopt;  // a cycle
}

std::optional<Pose3> TransformTree::lookup(const std::string& from, const std::string& to) const {
  const auto a = fromRoot(from);
  const auto b = fromRoot(to);
  if (!a || !b || a->first != b->first) return std::nullopt;
  return a->second.inverse() * b->second;
}

}  // namespace spir::ros2
