#pragma once
// What ROS 2 messages say about the robot, once for every reader of them
// (the live station, a recorded session, a rosbag2 file): a state from
// nav_msgs/Odometry and back, the camera from sensor_msgs/CameraInfo and
// back, the static transform tree from tf2_msgs/TFMessage, and a command as
// geometry_msgs/Twist.
//
// Frames: Odometry's pose is base_link (R) in the odometry frame (W);
// transforms are parent_T_child. Metres, radians, seconds. A message that
// cannot be taken is refused with a snake_case reason, never thrown: these
// come from robots at run time, and the caller counts refusals. Pure
// functions; TransformTree is a plain value, not thread-safe.

#include <spir/engine/kinematics.h>
#include <spir/engine/pose.h>
#include <spir/engine/pose_history.h>
#include <spir/log/ros2.h>
#include <spir/raster/camera.h>

#include <map>
#include <optional>
#include <string>

namespace spir::ros2 {

/// A decoded value, or why the message was refused.
template <class T>
struct Decoded {
  std::optional<T> value;
  std::string refused;  ///< a reason (snake_case) when value is empty
};

/// How far from 1 a received orientation's norm may lie (it is normalised);
/// beyond it the message is refused.
inline constexpr double kUnitQuaternionTolerance = 1e-3;

/// The pose a translation and quaternion give; empty when the translation is
/// not finite or the quaternion's norm is off 1 by more than the tolerance.
std::optional<Pose3> poseFrom(const Vector3& translation, const Quaternion& rotation);
Vector3 translationOf(const Pose3& pose);
Quaternion rotationOf(const Pose3& pose);

/// A state's steering from its twist: the bicycle model's angle for an
/// Ackermann robot (bicycleSteering), the yaw rate itself for skid steer; NaN
/// when either is not finite (the engine refuses it).
double steeringFromTwist(const Kinematics& kinematics, double speed, double yaw_rate);

/// The state an Odometry reports (stamp: header.stamp, in seconds); refused:
/// "bad_stamp" (nanosec out of range), "non_unit_quaternion".
Decoded<RobotState> stateFromOdometry(const Odometry& message, const Kinematics& kinematics);
/// The Odometry of a state: frame "odom", child "base_link", the twist as
/// linear.x = speed and angular.z = the yaw rate the kinematics give.
Odometry odometryFromState(const RobotState& state, const Kinematics& kinematics);

/// The camera a CameraInfo describes; refused: "unsupported_binning_or_roi",
/// "unsupported_distortion_model", "bad_camera_info".
Decoded<CameraModel> cameraFromInfo(const CameraInfo& message);
/// A CameraInfo for `camera` (R identity, P = [K | 0]).
CameraInfo cameraInfoFor(const CameraModel& camera, const Time& stamp, const std::string& frame_id);

/// A command as geometry_msgs/Twist: linear.x the speed, angular.z the yaw
/// rate the inputs make (turnRate).
Twist twistFor(const DriveInputs& inputs, const Kinematics& kinematics);

/// One transform, parent_T_child, stamped `stamp`.
TransformStamped transformOf(const std::string& parent, const std::string& child,
                             const Pose3& parent_T_child, const Time& stamp = {});

/// The static transforms as /tf_static delivers them (several publishers
/// each send their own TFMessage; a frame's newest parent link wins), and
/// the chain between two frames.
class TransformTree {
 public:
  /// At most this many frames are kept: a new frame beyond it is refused.
  static constexpr std::size_t kMaxFrames = 1000;
  /// Adds every transform; returns how many were refused (empty names, a
  /// frame its own parent, a non-finite translation, a rotation off unit
  /// length by more than kUnitQuaternionTolerance, a new frame beyond
  /// kMaxFrames).
  int add(const TfMessage& message);
  /// `from`_T_`to`: the pose of frame `to` in frame `from`, through their
  /// common ancestor; empty while they are not connected (or a cycle).
  std::optional<Pose3> lookup(const std::string& from, const std::string& to) const;
  std::size_t size() const { return parent_.size(); }

 private:
  struct Link {
    std::string parent;
    Pose3 parent_T_child;
  };
  // root_T_frame and the root's name; empty for a cycle.
  std::optional<std::pair<std::string, Pose3>> fromRoot(const std::string& frame) const;
  std::map<std::string, Link> parent_;  // child frame -> its link to the parent
};

}  // namespace spir::ros2
