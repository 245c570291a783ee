#include <spir/log/frames_csv.h>
#include <spir/util/format.h>

#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

namespace spir {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  return test::scratchPath("spir_frames_csv_" + name + ".csv");
}

std::string readError(const fs::path& file) {
  try {
    readFramesCsv(file);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FramesCsv, RowsAreWrittenAndReadByColumnName) {
  const fs::path file = scratch("round_trip");
  {
    std::ofstream out(file);
    out << framesCsvHeader() << '\n';
    FramesCsvRow row;
    row.set("frame", "3");
    row.set("stale", "1");
    row.set("frame_ms", "4.25");
    out << row.text() << '\n';
    out << FramesCsvRow().text() << '\n';  // every field empty
  }
  const std::vector<FramesCsvRecord> rows = readFramesCsv(file);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].size(), framesCsvColumns().size());
  EXPECT_EQ(rows[0].at("frame"), "3");
  EXPECT_EQ(rows[0].at("stale"), "1");
  EXPECT_EQ(rows[0].at("frame_ms"), "4.25");
  EXPECT_EQ(rows[0].at("record_id"), "");
  EXPECT_EQ(rows[1].at("frame_ms"), "");
  // The header is the columns joined, first and last as documented.
  EXPECT_EQ(framesCsvHeader().rfind("frame,t,record_id,", 0), 0u);
  EXPECT_EQ(std::string(framesCsvColumns().back()), "frame_ms");
}

// A row written and read back, as column name -> field.
FramesCsvRecord roundTrip(const FramesCsvRow& row, const std::string& name) {
  const fs::path file = scratch(name);
  std::ofstream(file) << framesCsvHeader() << '\n' << row.text() << '\n';
  return readFramesCsv(file).at(0);
}

TEST(FramesCsv, AFramesInfoFillsItsColumns) {
  FrameInfo waiting;
  waiting.stale = true;
  FramesCsvRow row;
  setFrameInfo(row, waiting);
  const FramesCsvRecord w = roundTrip(row, "waiting");
  EXPECT_EQ(w.at("robot_px"), "0");
  EXPECT_EQ(w.at("stale"), "1");
  EXPECT_EQ(w.at("record_id"), "");
  EXPECT_EQ(w.at("robot_x"), "");

  FrameInfo info;
  info.has_background = true;
  info.record_id = 42;
  info.record_stamp = robotTime(10.0);
  info.pose_stamp = robotTime(11.5);
  info.world_T_robot = planarPose(2.0, -3.0, 0.5);
  info.received_world_T_robot = planarPose(1.5, -3.0, 0.25);
  info.prediction = PredictionMode::kCommands;
  info.horizon = Seconds(0.5);
  info.origin_px = Eigen::Vector2d(320.25, 240.5);
  info.robot_bbox = cv::Rect(100, 50, 20, 10);
  info.robot_pixels = 150;
  info.newest_image_stamp = robotTime(11.0);
  FramesCsvRow full;
  setFrameInfo(full, info);
  const FramesCsvRecord f = roundTrip(full, "background");
  EXPECT_EQ(f.at("record_id"), "42");
  EXPECT_EQ(f.at("record_stamp"), "10.0000");
  EXPECT_EQ(f.at("pose_stamp"), "11.5000");
  EXPECT_EQ(f.at("robot_x"), "2.0000");
  EXPECT_EQ(f.at("robot_y"), "-3.0000");
  EXPECT_EQ(f.at("robot_yaw"), "0.50000");
  EXPECT_EQ(f.at("received_x"), "1.5000");
  EXPECT_EQ(f.at("received_yaw"), "0.25000");
  EXPECT_EQ(f.at("prediction"), "commands");
  EXPECT_EQ(f.at("horizon"), "0.5000");
  EXPECT_EQ(f.at("origin_u"), "320.250");
  EXPECT_EQ(f.at("bbox_u0"), "100");
  EXPECT_EQ(f.at("bbox_v1"), "59");
  EXPECT_EQ(f.at("robot_px"), "150");
  EXPECT_EQ(f.at("stale"), "0");
  EXPECT_EQ(f.at("newest_image_stamp"), "11.0000");
  EXPECT_EQ(f.at("zoom"), "");   // no zoom in this FrameInfo
  EXPECT_EQ(f.at("frame"), "");  // the caller's
  EXPECT_EQ(formatFixed(std::nan(""), 3), "");
  EXPECT_EQ(formatFixed(-HUGE_VAL, 3), "-inf");
}

TEST(FramesCsv, AWriterCannotNameAMissingColumnOrBreakTheFormat) {
  FramesCsvRow row;
  EXPECT_THROW(row.set("no_such_column", "1"), std::invalid_argument);
  EXPECT_THROW(row.set("frame", "1,2"), std::invalid_argument);
  EXPECT_THROW(row.set("frame", "1\n2"), std::invalid_argument);
  EXPECT_THROW(row.set("frame", "\"1\""), std::invalid_argument);
}

// A reader of another version's file keeps what it does not know, and a row
// that does not fit the header is an error naming the file and line.
TEST(FramesCsv, ReaderFollowsTheHeaderAndNamesBadLines) {
  const fs::path other = scratch("other_version");
  std::ofstream(other) << "frame,t,extra\n1,0.5,x\n2,0.6,y\n";
  const auto rows = readFramesCsv(other);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].at("extra"), "y");
  EXPECT_EQ(rows[1].count("stale"), 0u);

  const fs::path short_row = scratch("short_row");
  std::ofstream(short_row) << "frame,t\n1,0.5\n2\n";
  EXPECT_NE(
      readError(short_row).find(short_row.filename().string() + ":3: 1 fields, the header has 2"),
      std::string::npos)
      << readError(short_row);
  const fs::path twice = scratch("twice");
  std::ofstream(twice) << "frame,frame\n1,2\n";
  EXPECT_NE(readError(twice).find(":1: a column is named twice"), std::string::npos);
  const fs::path empty = scratch("empty");
  std::ofstream(empty) << "";
  EXPECT_NE(readError(empty).find(":1: no header"), std::string::npos);
  EXPECT_NE(readError(scratch("absent")).find("no such file"), std::string::npos);
  EXPECT_NE(readError(fs::path(testing::TempDir())).find("not a regular file"), std::string::npos);
  const fs::path long_line = scratch("long_line");
  std::ofstream(long_line) << "frame\n" << std::string(70000, '1') << '\n';
  EXPECT_NE(readError(long_line).find(":2: line longer than 64 KiB"), std::string::npos);
}

}  // namespace
}  // namespace spir
