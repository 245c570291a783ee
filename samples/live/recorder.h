#pragma once
// The station's recording (spir_station --record FILE.mcap; docs/live-link.md,
// "Recording"): every message the station takes from the robot, with its
// bytes exactly as they arrived on the wire (no re-encoding), logged at the
// station's receive time on its wall clock (ns since the Unix epoch), on the
// ROS 2 topic and type it came on; and the frames the station drew, on
// /spir/frame. The file is an MCAP in the ROS 2 profile, so it opens in
// Foxglove and Lichtblick and replays in spir_replay as a ROS 2 recording.
//
// Thread-safe: the receiver thread's taps and the display thread's frames
// share one writer under a lock.
#include <spir/log/frames_csv.h>
#include <spir/log/mcap.h>
#include <spir/log/mcap_log.h>

#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>

namespace spir::live {

class SessionRecorder {
 public:
  /// Throws std::runtime_error when the file cannot be created.
  explicit SessionRecorder(const std::filesystem::path& file);
  /// What a reader's tap calls (dds.h, Reader::setTap) for a ROS topic
  /// ("/odom") of a ROS 2 type ("nav_msgs/msg/Odometry"), offered with the
  /// given QoS.
  std::function<void(std::string_view)> tap(const std::string& ros_topic, std::string_view type,
                                            bool reliable, bool latched);
  /// One drawn frame's row, logged at `wall_seconds`.
  void frame(double wall_seconds, const FramesCsvRow& row);
  /// Writes the summary and renames the file into place.
  void close();
  /// Messages recorded, by topic.
  std::map<std::string, std::uint64_t> counts() const;

 private:
  void write(std::uint16_t channel, const std::string& topic, std::string_view bytes);

  mutable std::mutex mutex_;
  mcap::Writer out_;
  McapFramesWriter frames_;
  std::map<std::string, std::uint64_t> counts_;
  bool closed_ = false;
};

/// "rt/robot1/odom" -> "/robot1/odom": the ROS name of a DDS topic.
std::string rosTopicName(const std::string& dds_topic);

}  // namespace spir::live
