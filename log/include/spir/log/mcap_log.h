#pragma once
// A session as one MCAP file in the ROS 2 profile (docs/log-format.md,
// "MCAP sessions"): what spir records and what a ROS 2 user records with
// `ros2 bag record`, read into the same Log that the directory format gives.
//
// spir's sessions carry each session row twice: as the ROS 2 messages every
// other tool reads (Odometry on /odom, CompressedImage on
// /camera/image_raw/compressed, CameraInfo, /tf and /tf_static, the URDF on
// /robot_description, commands as TwistStamped on /cmd_vel), and as the
// directory format's own row in JSON on spir's channels (/spir/pose,
// /spir/image, /spir/command; the metadata record "spir" and the robot.yaml
// and centre_line.csv attachments), which carry what ROS 2 messages cannot
// (the steering angle, the capture pose) and so convert both ways exactly.
// Frames the replay drew go on /spir/frame, one JSON object per frames.csv
// row.
//
// A ROS 2 recording (no "spir" metadata) is read from its ROS 2 messages
// alone, each topic chosen by its type (McapTopics overrides), the robot from
// /robot_description or McapReadOptions::robot, the intrinsics from
// camera_info, the camera mount from /tf_static (odometry child frame to the
// image's frame). Messages that cannot be taken (a bad stamp, a quaternion
// off unit length, a format other than JPEG) are skipped and counted in
// Log::refused; a file or a topic that cannot be used throws LogError saying
// what is missing and how to supply it.
//
// Stamps: a message's header stamp, in seconds, is its RobotTime. Log time
// (MCAP's) is the recorder's clock: the station's receive time, or, for a
// simulated or converted session, the stamp itself. Not thread-safe: one
// thread per writer; a read Log's image loaders share one reader.

#include <spir/log/frames_csv.h>
#include <spir/log/log.h>
#include <spir/log/mcap.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace spir {

/// The ROS 2 topics a session's roles are on. Empty: chosen by type (and
/// among several of one type, the one with the default name).
struct McapTopics {
  std::string odometry;           ///< nav_msgs/msg/Odometry; default /odom
  std::string image;              ///< sensor_msgs/msg/CompressedImage
  std::string camera_info;        ///< sensor_msgs/msg/CameraInfo
  std::string tf_static;          ///< tf2_msgs/msg/TFMessage; default /tf_static
  std::string robot_description;  ///< std_msgs/msg/String; default /robot_description
  std::string commands;           ///< geometry_msgs/msg/Twist(Stamped); default /cmd_vel
};

/// Takes "ROLE=TOPIC" (roles odom, image, camera_info, tf_static,
/// robot_description, cmd_vel) into `topics`; throws std::invalid_argument
/// naming the roles for anything else.
void addMcapTopic(const std::string& option, McapTopics& topics);

/// The default topic names spir writes and prefers.
McapTopics defaultMcapTopics();

struct McapReadOptions {
  McapTopics topics;
  /// For a ROS 2 recording: the robot when the file has no URDF (or to use
  /// instead of it), with its camera mount and intrinsics when the file has
  /// neither; and the dynamics and limits of a robot known by its URDF alone.
  std::optional<RobotDescription> robot;
  std::vector<std::filesystem::path> package_path;  ///< package:// lookup for the URDF
  /// Read the ROS 2 messages even when spir's own rows are there (what any
  /// other tool sees of a spir session).
  bool ros_messages_only = false;
};

/// True when `path` names an MCAP file (by its extension, ".mcap").
bool isMcapPath(const std::filesystem::path& path);

/// True when `path` holds a spir log of either form: a folder with its
/// manifest.yaml, or an MCAP file (its extension and its magic bytes). What
/// a program writing logs may replace with --force (claimOutput).
bool isSpirLog(const std::filesystem::path& path);

/// Reads a session from an MCAP file. Throws LogError (naming the file) for
/// a file or topic that cannot be used, and McapError for a malformed file.
Log readMcapLog(const std::filesystem::path& file, const McapReadOptions& options = {});

struct McapLogOptions {
  mcap::Compression compression = mcap::Compression::kZstd;
  std::string urdf;  ///< /robot_description's text; empty: the topic is not written
};

/// Writes a session as it is produced, as LogWriter does for a directory:
/// the robot and camera when constructed, rows as they are added, the file
/// complete and renamed into place at close(). Log times are the stamps.
class McapLogWriter {
 public:
  McapLogWriter(const std::filesystem::path& file, const RobotDescription& robot,
                const CameraModel& camera, const std::string& source,
                std::optional<Seconds> command_delay = std::nullopt, McapLogOptions options = {});
  ~McapLogWriter();
  McapLogWriter(const McapLogWriter&) = delete;
  McapLogWriter& operator=(const McapLogWriter&) = delete;

  /// Stores the JPEG and its row; returns its id (0, 1, ...).
  std::uint64_t addImage(RobotTime stamp, const std::vector<std::uint8_t>& jpeg,
                         const Pose3& world_T_robot);
  void addPose(const RobotState& state);
  void addCommand(const OperatorCommand& command);
  void setCentreLine(const std::vector<Eigen::Vector2d>& points);
  /// One drawn frame: its frames.csv row as JSON on /spir/frame, logged at
  /// `t` (the row's display time, s).
  void addFrame(double t, const FramesCsvRow& row);
  void close();

  const std::filesystem::path& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A frames.csv row as the JSON object /spir/frame carries (its columns as
/// keys, numbers as numbers, empty fields left out), and that channel's JSON
/// schema: what spir_station's web server sends for each frame too.
nlohmann::json frameRowJson(const FramesCsvRow& row);
const char* frameRowSchema();

/// The frames a replay drew, alone: /spir/frame as McapLogWriter::addFrame
/// writes it, in a file of its own beside frames.csv, to open together with
/// the session it replayed (Foxglove and Lichtblick merge the two).
class McapFramesWriter {
 public:
  /// A file of its own (closed and renamed into place by close()).
  explicit McapFramesWriter(const std::filesystem::path& file);
  /// /spir/frame in another writer (a recording), which must outlive this.
  explicit McapFramesWriter(mcap::Writer& into);
  /// One frame's row, logged at `t` (s since the log time's epoch).
  void add(double t, const FramesCsvRow& row);
  /// Closes the file of its own; nothing for a borrowed writer.
  void close();

 private:
  void addChannel();
  std::optional<mcap::Writer> own_;
  mcap::Writer* out_ = nullptr;
  std::uint16_t channel_ = 0;
};

/// Writes `log` as an MCAP session (a directory log converted: its robot,
/// camera, images, poses, commands and centre line).
void writeMcapLog(const Log& log, const std::filesystem::path& file, McapLogOptions options = {});
/// Writes `log` as a directory log (an MCAP session converted).
void writeDirectoryLog(const Log& log, const std::filesystem::path& dir);

}  // namespace spir
