#pragma once
// spir's values as ROS 2 messages on the wire (docs/live-link.md):
//
//   states    nav_msgs/Odometry        header.stamp = the state's robot time,
//             frame_id "odom" (W), child_frame_id "base_link" (R); pose = R
//             in W; twist in R: linear.x the speed (m/s), angular.z the yaw
//             rate (rad/s). An Ackermann robot's steering angle travels as
//             that yaw rate and is recovered by the bicycle model
//             (bicycleSteering); covariances are zero (not estimated).
//   images    sensor_msgs/CompressedImage   header.stamp = the capture time
//             (robot clock), frame_id "camera"; format "jpeg"; data the JPEG.
//             No pose travels with it: the station looks the capture pose up
//             in the states at that stamp (ImageMessage without a pose).
//   commands  geometry_msgs/Twist (ROS's cmd_vel): linear.x the speed (m/s),
//             angular.z the yaw rate (rad/s) the inputs make (turnRate);
//             an Ackermann robot turns it back into a steering angle.
//   clock     spir_msgs/ClockProbe, spir's own message: the station's probe
//             and the robot's reply (clock_sync.h).
//
// Stamps: builtin_interfaces/Time (sec, nanosec), seconds since the sender's
// epoch. Decoding checks only what the wire can break (a nanosec field of a
// second or more, a format that is not JPEG, a payload beyond the limit); NaN
// poses, corrupt JPEGs and far-future stamps go on to the engine, which
// refuses and counts them as it does for any source.
//
// Plain functions on the idlc-generated C structs; an encoded message points
// into the value it was made from (strings and bytes are not copied), so it
// is valid while that value lives. Thread-safe (no shared state).
#include <spir/engine/config.h>
#include <spir/engine/kinematics.h>
#include <spir/engine/pose_history.h>
#include <spir/engine/record_store.h>

#include "builtin_interfaces/msg/dds_/Time_.h"
#include "geometry_msgs/msg/dds_/Twist_.h"
#include "nav_msgs/msg/dds_/Odometry_.h"
#include "sensor_msgs/msg/dds_/CompressedImage_.h"
#include "spir_msgs/msg/dds_/ClockProbe_.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace spir::live {

/// The largest CompressedImage payload a station takes (bytes).
inline constexpr std::size_t kMaxImageBytes = std::size_t{16} << 20;

/// ROS 2 topic names on DDS: "rt/" + the ROS name without its leading slash,
/// under an optional namespace ("robot1" -> "rt/robot1/odom").
struct Topics {
  std::string images;    ///< rt/camera/image_raw/compressed
  std::string states;    ///< rt/odom
  std::string commands;  ///< rt/cmd_vel
  std::string probes;    ///< rt/spir/clock_probe (station -> robot)
  std::string replies;   ///< rt/spir/clock_reply (robot -> station)
};
/// Throws std::invalid_argument for a namespace that is not ROS tokens
/// ([A-Za-z_][A-Za-z0-9_]* separated by single '/').
Topics topicsFor(const std::string& ros_namespace = "");

/// Seconds to builtin_interfaces/Time (nanosec rounded; seconds before 1970
/// or after 2038 do not fit sec and are clamped).
builtin_interfaces_msg_dds__Time_ toTime(double seconds);
/// Empty for nanosec >= 1e9 (not a valid Time).
std::optional<double> fromTime(const builtin_interfaces_msg_dds__Time_& t);

/// A decoded message, or why the wire form was refused.
template <class T>
struct Decoded {
  std::optional<T> value;
  std::string refused;  ///< a reason (snake_case) when value is empty
};

/// `stamp` is the state's stamp on the wire clock (s).
nav_msgs_msg_dds__Odometry_ encodeOdometry(const RobotState& state, double stamp,
                                           const Kinematics& kinematics);
/// How far from 1 a received orientation's norm may lie (it is normalised);
/// beyond it the state is refused.
inline constexpr double kUnitQuaternionTolerance = 1e-3;

/// The state (stamp on the wire clock); refused: "bad_stamp",
/// "non_unit_quaternion" (a norm not within kUnitQuaternionTolerance of 1,
/// or not finite).
Decoded<RobotState> decodeOdometry(const nav_msgs_msg_dds__Odometry_& message,
                                   const Kinematics& kinematics);

/// Points into `jpeg`, which must outlive the message (DDS only reads it).
sensor_msgs_msg_dds__CompressedImage_ encodeImage(double stamp,
                                                  const std::vector<std::uint8_t>& jpeg);
/// An ImageMessage without a pose (looked up at its stamp); refused:
/// "bad_stamp", "unsupported_format", "too_large".
Decoded<ImageMessage> decodeImage(const sensor_msgs_msg_dds__CompressedImage_& message,
                                  const CameraModel& camera, const Pose3& robot_T_camera);

geometry_msgs_msg_dds__Twist_ encodeTwist(const DriveInputs& inputs, const Kinematics& kinematics);
/// The inputs a Twist asks for. An Ackermann robot at a standstill keeps
/// `previous_steering` (a Twist cannot carry an angle at zero speed).
/// Refused: "non_finite".
Decoded<DriveInputs> decodeTwist(const geometry_msgs_msg_dds__Twist_& message,
                                 const Kinematics& kinematics, double previous_steering);

}  // namespace spir::live
