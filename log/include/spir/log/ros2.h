#pragma once
// ROS 2 messages as bytes: the CDR encoding (XCDR1, little endian, the
// 4-byte encapsulation header that rmw_cyclonedds and rosbag2 write) of the
// message types a ground robot's session holds, and each type's definition as
// the MCAP ROS 2 profile stores it (schema encoding "ros2msg": the type's
// .msg text, then each type it uses after a line of 80 '=' and "MSG: name").
//
// Field layout and names follow the ROS 2 message definitions (Humble):
// stamps are builtin_interfaces/Time (sec, nanosec), positions metres,
// quaternions (x, y, z, w), angles radians, rates per second.
//
// Decoding reads data from elsewhere: every length is checked against what
// is left, the counts of arrays against their fixed sizes, strings for their
// terminating NUL, and a problem throws InputError naming the type and the
// field ("nav_msgs/msg/Odometry: child_frame_id: ..."). Pure functions and
// plain values; thread-safe.

#include <spir/util/input_error.h>

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace spir::ros2 {

/// builtin_interfaces/Time.
struct Time {
  std::int32_t sec = 0;
  std::uint32_t nanosec = 0;
  double seconds() const { return sec + nanosec * 1e-9; }
  /// Nanoseconds since the epoch (0 for negative times).
  std::uint64_t nanoseconds() const;
  /// The nearest Time; throws std::invalid_argument for a value that is not
  /// finite or does not fit int32 seconds.
  static Time fromSeconds(double seconds);
};

/// std_msgs/Header.
struct Header {
  Time stamp;
  std::string frame_id;
};

using Vector3 = std::array<double, 3>;     ///< x, y, z
using Quaternion = std::array<double, 4>;  ///< x, y, z, w

/// nav_msgs/msg/Odometry: pose of child_frame_id in header.frame_id; twist in
/// child_frame_id.
struct Odometry {
  Header header;
  std::string child_frame_id;
  Vector3 position{};
  Quaternion orientation{0, 0, 0, 1};
  std::array<double, 36> pose_covariance{};
  Vector3 linear{};
  Vector3 angular{};
  std::array<double, 36> twist_covariance{};
};

/// sensor_msgs/msg/CompressedImage; `format` as image_transport writes it
/// ("jpeg", "rgb8; jpeg compressed bgr8").
struct CompressedImage {
  Header header;
  std::string format;
  std::string data;  ///< the compressed image's bytes
};

/// foxglove_msgs/msg/CompressedImage, the ROS 2 form of Foxglove's
/// foxglove.CompressedImage (what Foxglove's and Lichtblick's Image panel
/// shows): the stamp first and no header.
struct FoxgloveCompressedImage {
  Time timestamp;
  std::string frame_id;
  std::string data;    ///< the compressed image's bytes
  std::string format;  ///< "jpeg", "png" or "webp"
};

/// sensor_msgs/msg/CameraInfo (its RegionOfInterest as five fields).
struct CameraInfo {
  Header header;
  std::uint32_t height = 0;
  std::uint32_t width = 0;
  std::string distortion_model;
  std::vector<double> d;
  std::array<double, 9> k{};
  std::array<double, 9> r{};
  std::array<double, 12> p{};
  std::uint32_t binning_x = 0;
  std::uint32_t binning_y = 0;
  std::uint32_t roi_x_offset = 0, roi_y_offset = 0, roi_height = 0, roi_width = 0;
  bool roi_do_rectify = false;
};

/// geometry_msgs/msg/TransformStamped: child_frame_id's pose in
/// header.frame_id.
struct TransformStamped {
  Header header;
  std::string child_frame_id;
  Vector3 translation{};
  Quaternion rotation{0, 0, 0, 1};
};

/// tf2_msgs/msg/TFMessage.
struct TfMessage {
  std::vector<TransformStamped> transforms;
};

/// geometry_msgs/msg/Twist.
struct Twist {
  Vector3 linear{};
  Vector3 angular{};
};

/// geometry_msgs/msg/TwistStamped.
struct TwistStamped {
  Header header;
  Twist twist;
};

/// std_msgs/msg/String.
struct String {
  std::string data;
};

/// Message type names as the ROS 2 profile gives them.
inline constexpr std::string_view kOdometry = "nav_msgs/msg/Odometry";
inline constexpr std::string_view kCompressedImage = "sensor_msgs/msg/CompressedImage";
inline constexpr std::string_view kCameraInfo = "sensor_msgs/msg/CameraInfo";
inline constexpr std::string_view kTfMessage = "tf2_msgs/msg/TFMessage";
inline constexpr std::string_view kTwist = "geometry_msgs/msg/Twist";
inline constexpr std::string_view kTwistStamped = "geometry_msgs/msg/TwistStamped";
inline constexpr std::string_view kString = "std_msgs/msg/String";
inline constexpr std::string_view kFoxgloveCompressedImage = "foxglove_msgs/msg/CompressedImage";

/// The full ros2msg definition of one of the types above (the type's own
/// fields first, then every type it uses). Throws std::invalid_argument for
/// any other name.
const std::string& definition(std::string_view type);

/// Checks a ros2msg schema text (an MCAP channel's) against the type's own
/// definition above: its top-level fields, as (type, name) pairs with
/// comments, constants and defaults left out and a type's package taken
/// off, must be the definition's. Returns an empty string when they match,
/// else what differs or does not parse ("line 3: 'float64' has no field
/// name", "field 4 is 'float64 foo' where the definition has 'string
/// distortion_model'").
std::string schemaMismatch(std::string_view type, std::string_view schema_text);

std::string encode(const Odometry& message);
std::string encode(const CompressedImage& message);
std::string encode(const FoxgloveCompressedImage& message);
std::string encode(const CameraInfo& message);
std::string encode(const TfMessage& message);
std::string encode(const Twist& message);
std::string encode(const TwistStamped& message);
std::string encode(const String& message);

/// Bounds a decoder keeps to, whatever the message claims.
inline constexpr std::size_t kMaxTransforms = 10000;

Odometry decodeOdometry(std::string_view cdr);
CompressedImage decodeCompressedImage(std::string_view cdr);
/// Only the header and format: what an index of images needs, without
/// copying the image's bytes. `data_offset` (optional) receives where the
/// data starts in `cdr`, `data_size` its length.
CompressedImage decodeCompressedImageHeader(std::string_view cdr,
                                            std::size_t* data_offset = nullptr,
                                            std::size_t* data_size = nullptr);
FoxgloveCompressedImage decodeFoxgloveCompressedImage(std::string_view cdr);
CameraInfo decodeCameraInfo(std::string_view cdr);
TfMessage decodeTfMessage(std::string_view cdr);
Twist decodeTwist(std::string_view cdr);
TwistStamped decodeTwistStamped(std::string_view cdr);
String decodeString(std::string_view cdr);

/// The `offered_qos_profiles` value of a channel in the ROS 2 profile: a YAML
/// sequence with one publisher's QoS, as rosbag2 records it (history keep
/// last, the given depth, no deadline, lifespan or lease: rmw's "infinite").
std::string offeredQosYaml(bool reliable, bool transient_local, int depth);

}  // namespace spir::ros2
