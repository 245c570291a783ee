#pragma once
// The layout of a spir session in MCAP, shared by its writer and reader
// (docs/log-format.md, "MCAP sessions").

#include <spir/engine/pose.h>
#include <spir/engine/time.h>
#include <spir/log/mcap_log.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>

namespace spir::mcap_log {

using Json = nlohmann::json;

inline constexpr const char* kMetadataName = "spir";
inline constexpr const char* kBaseFrame = "base_link";
inline constexpr const char* kCameraFrame = "camera_optical_frame";

inline const std::string kPoseRows = "/spir/pose";
inline const std::string kImageRows = "/spir/image";
inline const std::string kCommandRows = "/spir/command";
inline const std::string kFrameRows = "/spir/frame";

/// A JSON row is a few hundred bytes; anything far larger is refused unread.
inline constexpr std::size_t kMaxRowBytes = 64 << 10;

inline constexpr const char* kPoseRowSchema = R"json({"type":"object","title":"spir pose row",
"description":"poses.csv: world_T_robot (m, URDF roll-pitch-yaw rad) at stamp (robot s)",
"properties":{"stamp":{"type":"number"},"x":{"type":"number"},"y":{"type":"number"},
"z":{"type":"number"},"roll":{"type":"number"},"pitch":{"type":"number"},"yaw":{"type":"number"},
"speed":{"type":"number"},"steering":{"type":"number"},"yaw_rate":{"type":"number"}},
"required":["stamp","x","y","z","roll","pitch","yaw","speed","steering","yaw_rate"]})json";
inline constexpr const char* kImageRowSchema = R"json({"type":"object","title":"spir image row",
"description":"images.csv: the image's id and stamp (robot s) and world_T_robot at capture",
"properties":{"id":{"type":"integer"},"stamp":{"type":"number"},"x":{"type":"number"},
"y":{"type":"number"},"z":{"type":"number"},"roll":{"type":"number"},"pitch":{"type":"number"},
"yaw":{"type":"number"}},"required":["id","stamp","x","y","z","roll","pitch","yaw"]})json";
inline constexpr const char* kCommandRowSchema = R"json({"type":"object","title":"spir command row",
"description":"commands.csv: stamp (station s), speed (m/s), steering (rad or rad/s)",
"properties":{"stamp":{"type":"number"},"speed":{"type":"number"},"steering":{"type":"number"}},
"required":["stamp","speed","steering"]})json";
inline constexpr const char* kFrameRowSchema = R"json({"type":"object","title":"spir frame row",
"description":"frames.csv: one display frame, what the engine drew (columns as frames.csv)"})json";

inline std::string number(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

inline Json poseJson(const Pose3& pose) {
  const Eigen::Vector3d t = pose.translation();
  const Eigen::Vector3d rpy = rpyOf(pose.linear());
  return Json{{"x", t.x()},      {"y", t.y()},       {"z", t.z()},
              {"roll", rpy.x()}, {"pitch", rpy.y()}, {"yaw", rpy.z()}};
}

/// A frames.csv field as JSON: a number when it reads as one, else text.
inline Json fieldValue(const std::string& field) {
  char* end = nullptr;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() && *end == '\0' && std::isfinite(v)) return v;
  return field;
}

/// A frames.csv row as a JSON object: its set fields by column name.
Json frameJson(const FramesCsvRow& row);

/// Log time of a time in seconds (a stamp, a display time): ns, 0 before
/// the epoch.
inline std::uint64_t logTimeOf(double seconds) {
  return seconds > 0 ? static_cast<std::uint64_t>(std::llround(seconds * 1e9)) : 0;
}
inline std::uint64_t logTime(RobotTime stamp) {
  return logTimeOf(toSeconds(stamp));
}

}  // namespace spir::mcap_log
