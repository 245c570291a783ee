#pragma once
// frames.csv: one row per display frame, what the engine drew and how it
// compared with the truth (docs/log-format.md, "frames.csv"). Written and
// read by column name, so a column added later moves nothing.
//
// Columns (units): frame (index), t (station s), record_id, record_stamp
// (robot s), pose_stamp (robot s), robot_x, robot_y (m, W), robot_yaw (rad),
// d (m), theta (rad), zoom, crop_x, crop_y, crop_w, crop_h (background px),
// origin_u, origin_v, bbox_u0, bbox_v0, bbox_u1, bbox_v1 (output px),
// robot_px (pixels), prediction, horizon (s), received_x, received_y (m),
// received_yaw (rad), true_x, true_y (m), true_yaw (rad), err_pos (m),
// err_yaw (rad), err_px (output px), stale (0/1), newest_image_stamp (robot
// s), frame_ms (ms). A field that does not apply to a frame is empty.
//
// Plain values and free functions; no shared state.

#include <spir/engine/engine.h>
#include <spir/util/format.h>
#include <spir/util/input_error.h>

#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace spir {

/// The columns, in file order.
std::span<const char* const> framesCsvColumns();

/// The header line (no newline).
const std::string& framesCsvHeader();

/// One row, its fields set by column name; unset fields stay empty.
class FramesCsvRow {
 public:
  FramesCsvRow();
  /// Throws std::invalid_argument for a name that is not a column, or a
  /// value holding a comma, quote or line break (the format has no quoting).
  void set(std::string_view column, std::string value);
  /// The CSV line (no newline).
  std::string text() const;

 private:
  std::vector<std::string> fields_;
};

/// frames.csv holds numbers as spir::formatFixed writes them
/// (spir/util/format.h). This name for it goes in the next release.
[[deprecated("use spir::formatFixed (spir/util/format.h)")]] inline std::string framesCsvNumber(
    double value, int decimals) {
  return formatFixed(value, decimals);
}

/// Sets the fields an engine frame's FrameInfo gives: robot_px and stale;
/// with a background also record_id (the engine's record id), record_stamp,
/// pose_stamp, the drawn pose (robot_x, robot_y, robot_yaw), the zoom (d,
/// theta, zoom, crop_*), origin_u and origin_v, the robot's bounding box
/// (bbox_*, when it was drawn), prediction, horizon, the received pose
/// (received_*) and newest_image_stamp. frame, t, frame_ms and the truth
/// are the caller's.
void setFrameInfo(FramesCsvRow& row, const FrameInfo& info);

/// A frames.csv row as column name -> field.
using FramesCsvRecord = std::map<std::string, std::string, std::less<>>;

/// Reads a frames.csv written by any version: the header names the columns
/// (unknown ones are kept), every row must have as many fields; CRLF lines
/// read as LF ones. Throws InputError naming the file and line for a missing file, an empty
/// header, a repeated column, a row of the wrong width, a line beyond 64 KiB
/// or a file beyond 1 GiB.
std::vector<FramesCsvRecord> readFramesCsv(const std::filesystem::path& file);

}  // namespace spir
