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
//             (robot clock), frame_id "camera_optical_frame"; format "jpeg";
//             data the JPEG.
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
#include <spir/log/ros2_robot.h>

#include "builtin_interfaces/msg/dds_/Time_.h"
#include "geometry_msgs/msg/dds_/TwistStamped_.h"
#include "geometry_msgs/msg/dds_/Twist_.h"
#include "nav_msgs/msg/dds_/Odometry_.h"
#include "sensor_msgs/msg/dds_/CameraInfo_.h"
#include "sensor_msgs/msg/dds_/CompressedImage_.h"
#include "spir_msgs/msg/dds_/ClockProbe_.h"
#include "std_msgs/msg/dds_/String_.h"
#include "tf2_msgs/msg/dds_/TFMessage_.h"

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace spir::live {

/// The frames spir_robot names: R, and the camera's optical frame C.
inline constexpr const char* kBaseFrame = "base_link";
inline constexpr const char* kCameraFrame = "camera_optical_frame";

/// The largest CompressedImage payload a station takes (bytes).
inline constexpr std::size_t kMaxImageBytes = std::size_t{16} << 20;

/// ROS 2 topic names on DDS: "rt/" + the ROS name without its leading slash;
/// a relative name goes under the namespace ("robot1" -> "rt/robot1/odom"),
/// an absolute one (/tf_static) does not.
struct Topics {
  std::string images;             ///< rt/camera/image_raw/compressed
  std::string camera_info;        ///< rt/camera/camera_info: beside the image's base topic
  std::string states;             ///< rt/odom
  std::string commands;           ///< rt/cmd_vel
  std::string tf_static;          ///< rt/tf_static (absolute)
  std::string robot_description;  ///< rt/robot_description (relative, as robot_state_publisher's)
  std::string probes;             ///< rt/spir/clock_probe (station -> robot)
  std::string replies;            ///< rt/spir/clock_reply (robot -> station)
};
/// The streams' ROS names, by the key a remap names them with: odom,
/// image, camera_info, cmd_vel, tf_static, robot_description.
struct TopicRemap {
  std::map<std::string, std::string> names;  ///< key -> ROS name (relative or absolute)
};
/// Parses one "--topic KEY:=NAME" value into `remap`. Throws
/// std::invalid_argument for an unknown key or a name that is not a ROS name.
void addTopicRemap(const std::string& option, TopicRemap& remap);
/// Throws std::invalid_argument for a namespace or remapped name that is not
/// ROS tokens ([A-Za-z_][A-Za-z0-9_]* separated by single '/'). An image
/// topic remapped without camera_info takes the camera_info beside it, as
/// image_transport does (a/b/image_raw/compressed -> a/b/camera_info).
Topics topicsFor(const std::string& ros_namespace = "", const TopicRemap& remap = {});

/// Seconds to builtin_interfaces/Time (nanosec rounded; seconds before 1970
/// or after 2038 do not fit sec and are clamped).
builtin_interfaces_msg_dds__Time_ toTime(double seconds);
/// Empty for nanosec >= 1e9 (not a valid Time).
std::optional<double> fromTime(const builtin_interfaces_msg_dds__Time_& t);

// The rules on what ROS 2 messages say about the robot live in spir::log
// (spir/log/ros2_robot.h), once for the live link and for recordings; the
// functions here put the DDS structs into its terms.
using ros2::Decoded;
using ros2::kUnitQuaternionTolerance;
using ros2::steeringFromTwist;

/// `stamp` is the state's stamp on the wire clock (s).
nav_msgs_msg_dds__Odometry_ encodeOdometry(const RobotState& state, double stamp,
                                           const Kinematics& kinematics);
/// The state (stamp on the wire clock); refused: "bad_stamp",
/// "non_unit_quaternion" (a norm not within kUnitQuaternionTolerance of 1,
/// or not finite).
Decoded<RobotState> decodeOdometry(const nav_msgs_msg_dds__Odometry_& message,
                                   const Kinematics& kinematics);

/// How a CompressedImage's `format` names its compression, as
/// image_transport writes it: "jpeg", "png", or "<encoding>; jpeg compressed
/// <encoding>" (e.g. "bgr8; jpeg compressed bgr8", "rgb8; jpeg compressed
/// bgr8": the JPEG holds BGR either way). An empty format is read from the
/// data's first bytes, as image_transport's decoder (cv::imdecode) does.
/// Returns "jpeg", or the refusal: "unsupported_format_png",
/// "unsupported_format" (anything else, compressedDepth among them).
std::string imageCompression(const char* format, const std::uint8_t* data, std::size_t size);

/// Points into `jpeg`, which must outlive the message (DDS only reads it).
sensor_msgs_msg_dds__CompressedImage_ encodeImage(double stamp,
                                                  const std::vector<std::uint8_t>& jpeg);
/// An ImageMessage without a pose (looked up at its stamp); refused:
/// "bad_stamp", imageCompression's refusals, "too_large".
Decoded<ImageMessage> decodeImage(const sensor_msgs_msg_dds__CompressedImage_& message,
                                  const CameraModel& camera, const Pose3& robot_T_camera);

/// The largest URDF a station takes from /robot_description (bytes).
inline constexpr std::size_t kMaxUrdfBytes = std::size_t{4} << 20;

/// The intrinsics a CameraInfo gives for its raw image: K and D (P and R
/// are for the rectified image, which spir does not use), by
/// distortion_model plumb_bob, rational_polynomial or equidistant (an empty
/// model with no coefficients: none). Refused: "bad_camera_info" (a K that
/// is not [fx 0 cx; 0 fy cy; 0 0 1], a size or value CameraModel refuses,
/// more coefficients than the model takes), "unsupported_distortion_model",
/// "unsupported_binning_or_roi" (binning above 1 or a partial ROI).
Decoded<CameraModel> decodeCameraInfo(const sensor_msgs_msg_dds__CameraInfo_& message);
/// A CameraInfo for `camera` (R identity, P = [K | 0]); it points into
/// `frame_id` and the coefficient storage `d`, which must outlive it.
sensor_msgs_msg_dds__CameraInfo_ encodeCameraInfo(double stamp, const CameraModel& camera,
                                                  const char* frame_id, std::vector<double>& d);

/// The static transforms (ros2::TransformTree), fed the DDS form of
/// /tf_static's messages.
class TransformTree : public ros2::TransformTree {
 public:
  using ros2::TransformTree::add;
  /// Adds every transform; returns how many were refused (as the base's add,
  /// and a message whose sequence has a length but no buffer counts as one).
  int add(const tf2_msgs_msg_dds__TFMessage_& message);
};

/// One static transform (header.frame_id = `parent`); the message points
/// into the names, which must outlive it.
geometry_msgs_msg_dds__TransformStamped_ encodeTransform(const char* parent, const char* child,
                                                         const Pose3& parent_T_child);

geometry_msgs_msg_dds__Twist_ encodeTwist(const DriveInputs& inputs, const Kinematics& kinematics);
/// The inputs a Twist asks for. An Ackermann robot at a standstill keeps
/// `previous_steering` (a Twist cannot carry an angle at zero speed).
/// Refused: "non_finite".
Decoded<DriveInputs> decodeTwist(const geometry_msgs_msg_dds__Twist_& message,
                                 const Kinematics& kinematics, double previous_steering);

/// The same command as ROS 2's diff_drive_controller takes it (Jazzy and
/// later): header.stamp `stamp` (s), frame_id "base_link".
geometry_msgs_msg_dds__TwistStamped_ encodeTwistStamped(const DriveInputs& inputs,
                                                        const Kinematics& kinematics, double stamp);

}  // namespace spir::live
