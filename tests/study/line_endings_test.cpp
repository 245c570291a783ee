// Every CSV and YAML file spir reads is read the same whether it was saved
// with LF or CRLF line endings, with or without a UTF-8 byte-order mark (as
// editors on Windows save them): one test per reader, each comparing what
// the CRLF and BOM forms read to what the plain form reads.
#include "sim/kitti.h"
#include "study/protocol.h"
#include "study/study.h"
#include "test_support.h"

#include <spir/engine/config.h>
#include <spir/engine/jpeg.h>
#include <spir/log/frames_csv.h>
#include <spir/log/link_scenario.h>
#include <spir/log/log.h>
#include <spir/util/file.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

namespace spir {
namespace {

namespace fs = std::filesystem;

std::string crlf(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '\n') out += '\r';
    out += c;
  }
  return out;
}

const std::string kBom = "\xEF\xBB\xBF";

// `text` written as `name` in a fresh folder in its three forms; `read`
// turns each into a comparable string, which must agree.
void expectSameInEveryForm(const std::string& name, const std::string& text,
                           const std::function<std::string(const fs::path&)>& read) {
  const fs::path dir = test::scratchPath("line_endings_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  writeFileAtomically(dir / name, text);
  const std::string plain = read(dir / name);
  ASSERT_FALSE(plain.empty()) << name;
  writeFileAtomically(dir / name, crlf(text));
  EXPECT_EQ(read(dir / name), plain) << name << " with CRLF line endings";
  writeFileAtomically(dir / name, kBom + crlf(text));
  EXPECT_EQ(read(dir / name), plain) << name << " with a BOM and CRLF";
  writeFileAtomically(dir / name, kBom + text);
  EXPECT_EQ(read(dir / name), plain) << name << " with a BOM";
  fs::remove_all(dir);
}

TEST(LineEndings, TrialsCsv) {
  const std::string text =
      "subject,condition,practice,completed,average_speed,position_error_sum,"
      "position_error_mean,log\n"
      "S1,A,0,1,0.7,3000,0.2,logs/S1_01_A\nS1,C,0,1,0.8,2800,0.18,logs/S1_02_C\n";
  expectSameInEveryForm("trials.csv", text, [](const fs::path& f) {
    std::string out;
    for (const study::TrialRow& r : study::readTrials(f)) {
      out += r.subject + "|" + r.condition + "|" + r.log + "|" +
             std::to_string(r.outcome.lap.average_speed) + ";";
    }
    return out;
  });
}

TEST(LineEndings, FramesCsv) {
  FramesCsvRow row;
  row.set("frame", "7");
  row.set("t", "1.25");
  row.set("frame_ms", "3.5");
  const std::string text = framesCsvHeader() + "\n" + row.text() + "\n";
  expectSameInEveryForm("frames.csv", text, [](const fs::path& f) {
    std::string out;
    for (const FramesCsvRecord& r : readFramesCsv(f)) {
      out += r.at("frame") + "|" + r.at("t") + "|" + r.at("frame_ms") + ";";
    }
    return out;
  });
}

TEST(LineEndings, CameraInfoYaml) {
  const std::string text = toCameraInfoYaml(CameraModel::fromVerticalFov(640, 480, 0.8), "cam");
  expectSameInEveryForm("camera.yaml", text, [](const fs::path& f) {
    const CameraModel c = loadCameraInfo(f);
    return std::to_string(c.width()) + " " + std::to_string(c.fx()) + " " + std::to_string(c.cy());
  });
}

TEST(LineEndings, RobotDescriptionYaml) {
  RobotDescription robot;
  robot.kinematics.wheelbase = 0.61;
  const std::string text = toRobotDescriptionYaml(robot);
  expectSameInEveryForm("robot.yaml", text, [](const fs::path& f) {
    const RobotDescription r = loadRobotDescription(f);
    return std::to_string(r.kinematics.wheelbase) + " " + std::to_string(r.kinematics.track);
  });
}

TEST(LineEndings, LinkScenarioYaml) {
  const std::string text =
      "name: crlf\nbase: paper-spir\nimages: {outages: [[15, 25]], loss: 0.1}\n"
      "clock_jump: {at: 20, by: 3600}\n";
  expectSameInEveryForm("link.yaml", text, [](const fs::path& f) {
    const LinkScenario s = loadLinkScenario(f);
    return s.link.name + " " + std::to_string(s.link.images.loss) + " " +
           std::to_string(s.link.images.outages.size()) + " " +
           std::to_string(s.clock_jump ? s.clock_jump->by.count() : 0.0);
  });
}

TEST(LineEndings, StudyProtocolYaml) {
  study::Protocol p;
  p.name = "crlf study";
  p.subjects = 3;
  const std::string text = study::toYaml(p);
  expectSameInEveryForm("protocol.yaml", text, [](const fs::path& f) {
    const study::Protocol q = study::loadProtocol(f);
    return q.name + " " + std::to_string(q.subjects) + " " + std::to_string(q.time_limit);
  });
}

TEST(LineEndings, KittiPoses) {
  const std::string text = "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.5 0 1 0 0 0 0 1 1.5\n";
  expectSameInEveryForm("poses.txt", text, [](const fs::path& f) {
    std::string out;
    for (const Pose3& p : samples::readKittiPoses(f)) {
      out += std::to_string(p.translation().x()) + "," + std::to_string(p.translation().z()) + ";";
    }
    return out;
  });
}

// A directory log whose text files (manifest, robot.yaml, camera.yaml, the
// CSVs) were all saved with CRLF, a BOM first: the same poses, images and
// commands as the log as written.
TEST(LineEndings, DirectoryLogEveryTextFile) {
  const fs::path dir = test::scratchPath("line_endings_log");
  fs::remove_all(dir);
  RobotDescription robot;
  const CameraModel camera = CameraModel::fromVerticalFov(32, 24, 0.8);
  {
    LogWriter log(dir, robot, camera, "line endings test");
    for (int i = 0; i < 5; ++i) {
      RobotState s;
      s.stamp = robotTime(0.02 * i);
      s.world_T_robot.translation().x() = 0.1 * i;
      log.addPose(s);
      log.addCommand({stationTime(0.02 * i), 0.5, 0.1});
    }
    cv::Mat image(24, 32, CV_8UC3, cv::Scalar(40, 80, 120));
    log.addImage(robotTime(0.04), encodeJpeg(image, 80), Pose3::Identity());
    log.close();
  }
  const auto summary = [](const Log& l) {
    return std::to_string(l.poses.size()) + " " + std::to_string(l.images.size()) + " " +
           std::to_string(l.commands.size()) + " " +
           std::to_string(l.poses.back().world_T_robot.translation().x()) + " " +
           std::to_string(l.camera.fx());
  };
  const std::string plain = summary(readLog(dir));
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (ext != ".csv" && ext != ".yaml") continue;
    const std::string text = readBoundedFile(entry.path(), 1 << 20);
    writeFileAtomically(entry.path(), kBom + crlf(text));
  }
  EXPECT_EQ(summary(readLog(dir)), plain);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace spir
