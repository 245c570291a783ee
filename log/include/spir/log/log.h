#pragma once
// The spir session log (docs/log-format.md), an interchange format for
// recording a teleoperation session and replaying it: a directory holding
//
//   manifest.yaml     format: spir-log, version, source, and the file names
//   robot.yaml        robot description (config.h layout)
//   camera.yaml       onboard camera, ROS camera_info
//   images.csv        id,stamp,file,x,y,z,roll,pitch,yaw      (pose at capture)
//   images/NNNNNN.jpg the camera frames
//   poses.csv         stamp,x,y,z,roll,pitch,yaw,speed,steering,yaw_rate
//   centre_line.csv   x,y  (optional: the course's target path)
//   commands.csv      stamp,speed,steering  (version 2, optional: the operator's
//                     commands, stamped on the station clock when sent)
//
// Stamps are robot time in seconds; poses are world_T_robot (world W z up,
// robot R at the rear axle on the ground) in metres and URDF roll-pitch-yaw
// radians. readLog() validates everything and throws LogError naming the file
// and line of the first problem. Plain values; no shared state.

#include <spir/engine/command.h>
#include <spir/engine/config.h>
#include <spir/engine/pose_history.h>
#include <spir/raster/robot_model.h>
#include <spir/util/input_error.h>

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace spir {

/// What readLog() accepts of a log: data from elsewhere, so every file is a
/// regular file inside the log directory (no absolute paths, no '..' or
/// symbolic link out of it), of bounded size, and every line bounded.
inline constexpr std::uintmax_t kMaxLogYamlBytes = 1 << 20;    ///< manifest, robot, camera
inline constexpr std::uintmax_t kMaxLogCsvBytes = 1ull << 30;  ///< each CSV file
inline constexpr std::uintmax_t kMaxLogImageBytes = 64 << 20;  ///< each image file
inline constexpr std::size_t kMaxLogLine = 4096;               ///< characters in a CSV line

/// The version LogWriter writes; readLog() reads 1 (no commands) and 2.
inline constexpr int kLogFormatVersion = 2;

/// A log that cannot be read: "DIR/images.csv:12: column 'stamp': ...".
/// line() is 0 when the problem is not on one line (a missing file).
class LogError : public InputError {
 public:
  LogError(std::filesystem::path file, int line, const std::string& problem);
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
};

struct LogImage {
  std::uint64_t id = 0;
  RobotTime stamp;
  std::filesystem::path file;  ///< absolute (the log dir joined with the CSV's relative name)
  Pose3 world_T_robot = Pose3::Identity();
  /// For an image that is not a file of its own (an MCAP session): what
  /// reads its bytes, and their size. Empty for a directory log's images.
  std::function<std::vector<std::uint8_t>()> load;
  std::size_t bytes = 0;
};

struct Log {
  std::filesystem::path dir;
  int version = kLogFormatVersion;
  std::string source;  ///< who wrote it, free text
  RobotDescription robot;
  CameraModel camera = CameraModel::fromVerticalFov(640, 480, 0.8);  ///< replaced on read
  std::vector<LogImage> images;              ///< by strictly increasing stamp and id
  std::vector<RobotState> poses;             ///< by strictly increasing stamp
  std::vector<Eigen::Vector2d> centre_line;  ///< closed polyline in W; empty if none
  std::vector<OperatorCommand> commands;     ///< by strictly increasing stamp; v2, may be empty
  /// How long the commands took to reach the robot when the log was made
  /// (manifest `command_delay`, s), when the writer knew it.
  std::optional<Seconds> command_delay;
  /// The drawn model when the log carries it (a ROS 2 recording's URDF on
  /// /robot_description); else the model is robotModelFor(robot).
  std::shared_ptr<const RobotModel> model;
  /// Messages of a ROS 2 recording that were skipped, by reason.
  std::map<std::string, std::uint64_t> refused;
};

/// Reads and validates a log: known version, exact CSV headers, finite
/// numbers, strictly increasing stamps and ids, every image file present.
/// A path that names an MCAP file (".mcap") is read by readMcapLog
/// (spir/log/mcap_log.h) with its default options.
Log readLog(const std::filesystem::path& dir);

/// The state at `t` among states sorted by stamp, e.g. a log's poses (SE(3)
/// interpolation; clamped to the first and last). Throws
/// std::invalid_argument when empty.
RobotState truthAt(const std::vector<RobotState>& states, RobotTime t);

/// The bytes of one image: its file's, or what its loader reads (throws
/// LogError when unreadable).
std::vector<std::uint8_t> readImageBytes(const LogImage& image);

/// Writes a log as it is produced. The constructor creates the directory and
/// writes the manifest, robot.yaml and camera.yaml; rows go out as they are
/// added; close() (or the destructor) flushes. Not thread-safe.
class LogWriter {
 public:
  /// `command_delay`: recorded in the manifest when given (see Log).
  LogWriter(const std::filesystem::path& dir, const RobotDescription& robot,
            const CameraModel& camera, const std::string& source, bool with_centre_line = false,
            std::optional<Seconds> command_delay = std::nullopt);
  ~LogWriter();
  LogWriter(const LogWriter&) = delete;
  LogWriter& operator=(const LogWriter&) = delete;

  /// Stores images/NNNNNN.jpg and its row; returns its id (0, 1, ...).
  std::uint64_t addImage(RobotTime stamp, const std::vector<std::uint8_t>& jpeg,
                         const Pose3& world_T_robot);
  void addPose(const RobotState& state);
  /// A row of commands.csv (stamps must increase; readLog() checks).
  void addCommand(const OperatorCommand& command);
  /// Only when constructed with_centre_line.
  void setCentreLine(const std::vector<Eigen::Vector2d>& points);
  void close();

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::ofstream images_;
  std::ofstream poses_;
  std::ofstream commands_;
  std::uint64_t next_id_ = 0;
  bool with_centre_line_;
  bool wrote_centre_line_ = false;
};

}  // namespace spir
