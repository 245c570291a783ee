#include "spir/log/frames_csv.h"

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

std::string join(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    line += fields[i];
  }
  return line;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields(1);
  for (char c : line) {
    if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

}  // namespace

std::span<const char* const> framesCsvColumns() {
  return kColumns;
}

const std::string& framesCsvHeader() {
  static const std::string header = join({std::begin(kColumns), std::end(kColumns)});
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
  return join(fields_);
}

std::vector<FramesCsvRecord> readFramesCsv(const std::filesystem::path& file) {
  const auto fail = [&](int line, const std::string& problem) {
    std::string message = file.string();
    if (line > 0) message += ":" + std::to_string(line);
    message += ": ";
    message += problem;
    return std::runtime_error(message);
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) throw fail(0, "not a regular file");
  if (std::filesystem::file_size(file, ec) > kMaxFile) throw fail(0, "larger than 1 GiB");
  std::ifstream in(file, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line.empty()) throw fail(1, "no header");
  if (line.size() > kMaxLine) throw fail(1, "line longer than 64 KiB");
  const std::vector<std::string> names = split(line);
  if (std::set<std::string>(names.begin(), names.end()).size() != names.size()) {
    throw fail(1, "a column is named twice");
  }
  std::vector<FramesCsvRecord> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.size() > kMaxLine) throw fail(number, "line longer than 64 KiB");
    const std::vector<std::string> fields = split(line);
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
