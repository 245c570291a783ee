#include "spir/log/frames_csv.h"

#include "spir/util/csv.h"
#include "spir/util/file.h"
#include "spir/util/format.h"
#include "spir/util/utf8.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <stdexcept>

namespace spir {
namespace {

constexpr const char* kColumns[] = {"frame",
                                    "t",
                                    "record_id",
                                    "record_stamp",
                                    "pose_stamp",
                                    "robot_x",
                                    "robot_y",
                                    "robot_yaw",
                                    "d",
                                    "theta",
                                    "zoom",
                                    "crop_x",
                                    "crop_y",
                                    "crop_w",
                                    "crop_h",
                                    "origin_u",
                                    "origin_v",
                                    "bbox_u0",
                                    "bbox_v0",
                                    "bbox_u1",
                                    "bbox_v1",
                                    "robot_px",
                                    "prediction",
                                    "horizon",
                                    "received_x",
                                    "received_y",
                                    "received_yaw",
                                    "true_x",
                                    "true_y",
                                    "true_yaw",
                                    "err_pos",
                                    "err_yaw",
                                    "err_px",
                                    "stale",
                                    "newest_image_stamp",
                                    "frame_ms"};

constexpr std::size_t kMaxLine = 64 << 10;
constexpr std::uintmax_t kMaxFile = 1ull << 30;

}  // namespace

std::span<const char* const> framesCsvColumns() {
  return kColumns;
}

const std::string& framesCsvHeader() {
  static const std::string header = joinCsvLine({std::begin(kColumns), std::end(kColumns)});
  return header;
}

FramesCsvRow::FramesCsvRow() : fields_(std::size(kColumns)) {}

void FramesCsvRow::set(std::string_view column, std::string value) {
  if (value.find_first_of(",\"\r\n") != std::string::npos) {
    throw std::invalid_argument("frames.csv: column '" + std::string(column) +
                                "': a value may not hold a comma, quote or line break");
  }
  for (std::size_t i = 0; i < fields_.size(); ++i) {
    if (column == kColumns[i]) {
      fields_[i] = std::move(value);
      return;
    }
  }
  throw std::invalid_argument("frames.csv has no column '" + std::string(column) + "'");
}

std::string FramesCsvRow::text() const {
  return joinCsvLine(fields_);
}

void setFrameInfo(FramesCsvRow& row, const FrameInfo& info) {
  const auto number = formatFixed;
  row.set("robot_px", std::to_string(info.robot_pixels));
  row.set("stale", info.stale ? "1" : "0");
  if (!info.has_background) return;
  row.set("record_id", std::to_string(info.record_id));
  row.set("record_stamp", number(toSeconds(info.record_stamp), 4));
  row.set("pose_stamp", number(toSeconds(info.pose_stamp), 4));
  const Eigen::Vector3d p = info.world_T_robot.translation();
  row.set("robot_x", number(p.x(), 4));
  row.set("robot_y", number(p.y(), 4));
  row.set("robot_yaw", number(yawOf(info.world_T_robot), 5));
  if (info.zoom) {
    const Zoom& z = *info.zoom;
    row.set("d", number(z.d, 4));
    row.set("theta", number(z.theta, 6));
    row.set("zoom", number(z.s, 4));
    row.set("crop_x", number(z.crop.x, 3));
    row.set("crop_y", number(z.crop.y, 3));
    row.set("crop_w", number(z.crop.width, 3));
    row.set("crop_h", number(z.crop.height, 3));
  }
  if (info.origin_px) {
    row.set("origin_u", number(info.origin_px->x(), 3));
    row.set("origin_v", number(info.origin_px->y(), 3));
  }
  if (info.robot_pixels > 0) {
    const cv::Rect& b = info.robot_bbox;
    row.set("bbox_u0", std::to_string(b.x));
    row.set("bbox_v0", std::to_string(b.y));
    row.set("bbox_u1", std::to_string(b.x + b.width - 1));
    row.set("bbox_v1", std::to_string(b.y + b.height - 1));
  }
  row.set("prediction", toString(info.prediction));
  row.set("horizon", number(info.horizon.count(), 4));
  const Eigen::Vector3d received = info.received_world_T_robot.translation();
  row.set("received_x", number(received.x(), 4));
  row.set("received_y", number(received.y(), 4));
  row.set("received_yaw", number(yawOf(info.received_world_T_robot), 5));
  row.set("newest_image_stamp", number(toSeconds(info.newest_image_stamp), 4));
}

std::vector<FramesCsvRecord> readFramesCsv(const std::filesystem::path& file) {
  const auto fail = [&](int line, const std::string& problem) {
    return InputError(file.string(), line, "", problem);
  };
  checkBoundedFile(file, kMaxFile);
  std::ifstream in(file, std::ios::binary);
  skipByteOrderMark(in);
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw fail(1, "no header");
  if (line.size() > kMaxLine) throw fail(1, "line longer than 64 KiB");
  const std::vector<std::string> names = splitCsvLine(line);
  if (std::set<std::string>(names.begin(), names.end()).size() != names.size()) {
    throw fail(1, "a column is named twice");
  }
  std::vector<FramesCsvRecord> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.size() > kMaxLine) throw fail(number, "line longer than 64 KiB");
    const std::vector<std::string> fields = splitCsvLine(line);
    if (fields.size() != names.size()) {
      throw fail(number, std::to_string(fields.size()) + " fields, the header has " +
                             std::to_string(names.size()));
    }
    FramesCsvRecord& row = rows.emplace_back();
    for (std::size_t i = 0; i < names.size(); ++i) row.emplace(names[i], fields[i]);
  }
  return rows;
}

}  // namespace spir
