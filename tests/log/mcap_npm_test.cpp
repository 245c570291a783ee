// spir's MCAP against Foxglove's own libraries (tests/npm, installed from
// its package-lock.json by scripts/install-npm): every session spir writes is
// read by @mcap/core's indexed and stream readers with every CRC checked, and
// every message decoded against the file's own schema by
// @foxglove/rosmsg2-serialization, field values compared with what spir
// wrote; and a recording those libraries write as rosbag2 would is read by
// spir and replayed by spir_replay.
#include <spir/engine/jpeg.h>
#include <spir/engine/kinematics.h>
#include <spir/log/mcap_log.h>

#include "test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>

namespace spir {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path scratch(const std::string& name) {
  const fs::path path = test::scratchPath("spir_mcap_npm_" + name);
  fs::remove_all(path);
  return path;
}

// Runs a script of tests/npm with node; the test fails, saying how to
// install them, when the packages are not there.
void node(const std::string& script, const std::vector<std::string>& args) {
  const fs::path dir = SPIR_NPM_DIR;
  ASSERT_TRUE(fs::is_directory(dir / "node_modules" / "@mcap" / "core"))
      << "the npm packages are not installed: run scripts/install-npm";
  std::string command = "node " + (dir / script).string();
  for (const std::string& a : args) command += " '" + a + "'";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
}

struct NpmRead {
  json file;
  std::map<std::string, std::vector<json>> messages;  // by topic, in log-time order
};

NpmRead readWithNpm(const fs::path& mcap) {
  const fs::path out = scratch(mcap.stem().string() + ".jsonl");
  node("read_mcap.mjs", {mcap.string(), out.string()});
  NpmRead r;
  std::ifstream in(out);
  std::string line;
  if (std::getline(in, line)) r.file = json::parse(line);
  while (std::getline(in, line)) {
    const json j = json::parse(line);
    r.messages[j["topic"]].push_back(j["message"]);
  }
  return r;
}

std::uint32_t byteSum(const std::vector<std::uint8_t>& bytes) {
  std::uint32_t sum = 0;
  for (std::uint8_t b : bytes) sum += b;
  return sum;
}

TEST(McapNpm, ASpirSessionIsReadAndDecodedByFoxglovesLibraries) {
  const fs::path file = scratch("session.mcap");
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 0.8);
  const RobotDescription robot = defaultRobotDescription();
  std::vector<RobotState> states;
  std::vector<std::vector<std::uint8_t>> jpegs;
  {
    McapLogOptions options;
    options.compression = mcap::Compression::kLz4;
    McapLogWriter out(file, robot, camera, "npm test", Seconds(0.5), options);
    for (int i = 0; i < 40; ++i) {
      RobotState s;
      s.stamp = robotTime(1000.0 + 0.05 * i);
      s.world_T_robot = poseFromXyzRpy({0.3 * i, 0.1 * i, 0.0}, {0.0, 0.01, 0.05 * i});
      s.speed = 1.5;
      s.steering = 0.01 * i;
      s.yaw_rate = turnRate(robot.kinematics, inputsOf(robot.kinematics, s));
      out.addPose(s);
      states.push_back(s);
      if (i % 8 == 3) {
        jpegs.push_back(encodeJpeg(test::testCard(64, 48, i), 85));
        out.addImage(s.stamp, jpegs.back(), s.world_T_robot);
      }
      if (i % 10 == 0) out.addCommand({stationTime(2000.0 + i), 1.0, 0.1});
    }
    FramesCsvRow row;
    row.set("frame", "0");
    row.set("zoom", "1.25");
    out.addFrame(1000.5, row);
    out.close();
  }
  const NpmRead r = readWithNpm(file);
  EXPECT_EQ(r.file["profile"], "ros2");
  EXPECT_EQ(r.file["indexed_messages"], r.file["message_count"]);
  EXPECT_EQ(r.file["streamed_messages"], r.file["message_count"]);
  EXPECT_TRUE(r.file["data_end"].get<bool>());
  EXPECT_EQ(r.file["compression"], json::array({"lz4"}));
  EXPECT_EQ(r.file["channels"]["/odom"]["schema"], "nav_msgs/msg/Odometry");
  EXPECT_NE(r.file["channels"]["/odom"]["metadata"]["offered_qos_profiles"].get<std::string>().find(
                "reliability: reliable"),
            std::string::npos);

  const std::vector<json>& odom = r.messages.at("/odom");
  ASSERT_EQ(odom.size(), states.size());
  for (std::size_t i = 0; i < odom.size(); ++i) {
    const json& p = odom[i]["pose"]["pose"]["position"];
    EXPECT_DOUBLE_EQ(p["x"].get<double>(), states[i].world_T_robot.translation().x());
    EXPECT_DOUBLE_EQ(p["y"].get<double>(), states[i].world_T_robot.translation().y());
    const json& q = odom[i]["pose"]["pose"]["orientation"];
    const Eigen::Quaterniond expected(states[i].world_T_robot.rotation());
    EXPECT_NEAR(q["z"].get<double>(), expected.z(), 1e-15);
    EXPECT_NEAR(q["w"].get<double>(), expected.w(), 1e-15);
    EXPECT_DOUBLE_EQ(odom[i]["twist"]["twist"]["linear"]["x"].get<double>(), 1.5);
    EXPECT_DOUBLE_EQ(odom[i]["twist"]["twist"]["angular"]["z"].get<double>(), states[i].yaw_rate);
    const json& stamp = odom[i]["header"]["stamp"];
    EXPECT_NEAR(stamp["sec"].get<double>() + 1e-9 * stamp["nanosec"].get<double>(),
                toSeconds(states[i].stamp), 1e-9);
    EXPECT_EQ(odom[i]["child_frame_id"], "base_link");
  }
  const std::vector<json>& images = r.messages.at("/camera/image_raw/compressed");
  ASSERT_EQ(images.size(), jpegs.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    EXPECT_EQ(images[i]["format"], "jpeg");
    EXPECT_EQ(images[i]["data"]["bytes"].get<std::size_t>(), jpegs[i].size());
    EXPECT_EQ(images[i]["data"]["sum"].get<std::uint32_t>(), byteSum(jpegs[i]));
  }
  const json& info = r.messages.at("/camera/camera_info").at(0);
  EXPECT_EQ(info["width"], 64);
  EXPECT_DOUBLE_EQ(info["k"][0].get<double>(), camera.fx());
  EXPECT_DOUBLE_EQ(info["k"][5].get<double>(), camera.cy());
  const json& mount = r.messages.at("/tf_static").at(0)["transforms"][0];
  EXPECT_EQ(mount["child_frame_id"], "camera_optical_frame");
  EXPECT_DOUBLE_EQ(mount["transform"]["translation"]["z"].get<double>(),
                   robot.robot_T_camera.translation().z());
  EXPECT_EQ(r.messages.at("/tf").size(), states.size());
  const std::vector<json>& commands = r.messages.at("/cmd_vel");
  ASSERT_EQ(commands.size(), 4u);
  EXPECT_DOUBLE_EQ(commands[1]["twist"]["angular"]["z"].get<double>(),
                   turnRate(robot.kinematics, {1.0, 0.1}));
  EXPECT_DOUBLE_EQ(r.messages.at("/spir/pose").at(7)["steering"].get<double>(), 0.07);
  EXPECT_EQ(r.messages.at("/spir/image").at(2)["id"], 2);
  EXPECT_DOUBLE_EQ(r.messages.at("/spir/frame").at(0)["zoom"].get<double>(), 1.25);
  EXPECT_EQ(r.file["attachments"].size(), 2u);
  EXPECT_EQ(r.file["metadata"][0]["metadata"]["command_delay"], "0.5");
}

// A recording written by Foxglove's writer and serialiser as rosbag2 writes
// one (tests/npm/write_rosbag.mjs: a quarter circle of an Ackermann robot
// that runs no spir code), read by spir: poses, images and their capture
// poses, camera, mount and robot from its own messages.
class McapNpmRosbag : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(scratch("rosbag"));
    fs::create_directories(*dir_);
    const std::vector<std::uint8_t> jpeg = encodeJpeg(test::testCard(64, 48, 5), 85);
    std::ofstream(*dir_ / "card.jpg", std::ios::binary)
        .write(reinterpret_cast<const char*>(jpeg.data()),
               static_cast<std::streamsize>(jpeg.size()));
    node("write_rosbag.mjs", {(*dir_ / "bag.mcap").string(), (*dir_ / "card.jpg").string(),
                              (*dir_ / "truth.json").string()});
  }
  static void TearDownTestSuite() { delete dir_; }
  static fs::path* dir_;
};
fs::path* McapNpmRosbag::dir_ = nullptr;

TEST_F(McapNpmRosbag, SpirReadsTheRecordingWithTheTruesPosesAndImages) {
  const json truth = json::parse(std::ifstream(*dir_ / "truth.json"));
  const Log log = readLog(*dir_ / "bag.mcap");
  EXPECT_TRUE(log.refused.empty()) << log.refused.begin()->first;
  ASSERT_EQ(log.poses.size(), truth["poses"].size());
  const double t0 = toSeconds(log.poses.front().stamp);
  EXPECT_NEAR(t0, 1760000000.0, 1e-3);
  for (std::size_t i = 0; i < log.poses.size(); ++i) {
    const json& p = truth["poses"][i];
    EXPECT_NEAR(toSeconds(log.poses[i].stamp) - t0, p["t"].get<double>(), 1e-6);
    EXPECT_NEAR(log.poses[i].world_T_robot.translation().x(), p["x"].get<double>(), 1e-9);
    EXPECT_NEAR(log.poses[i].world_T_robot.translation().y(), p["y"].get<double>(), 1e-9);
    EXPECT_NEAR(yawOf(log.poses[i].world_T_robot), p["yaw"].get<double>(), 1e-9);
  }
  // Steering from the twist through the URDF's wheelbase.
  EXPECT_EQ(log.robot.kinematics.type, DriveType::kAckermann);
  EXPECT_NEAR(log.robot.kinematics.wheelbase, 1.0, 1e-9);
  EXPECT_NEAR(log.poses[100].steering, 0.05, 1e-9);
  // Capture poses interpolated between 20 ms odometry samples on a circle of
  // radius 20 m: within a micrometre of the truth.
  ASSERT_EQ(log.images.size(), truth["images"].size());
  for (std::size_t i = 0; i < log.images.size(); ++i) {
    const json& p = truth["images"][i];
    EXPECT_NEAR(toSeconds(log.images[i].stamp) - t0, p["t"].get<double>(), 1e-6);
    EXPECT_NEAR(log.images[i].world_T_robot.translation().x(), p["x"].get<double>(), 1e-6);
    EXPECT_NEAR(log.images[i].world_T_robot.translation().y(), p["y"].get<double>(), 1e-6);
  }
  EXPECT_EQ(readImageBytes(log.images[3]), encodeJpeg(test::testCard(64, 48, 5), 85));
  // The mount from /tf_static's two links: the optical frame 1.2 m ahead and
  // 0.9 m up, looking 0.15 rad down.
  const Pose3& mount = log.robot.robot_T_camera;
  EXPECT_NEAR(mount.translation().x(), 1.2, 1e-12);
  EXPECT_NEAR(mount.translation().z(), 0.9, 1e-12);
  const Eigen::Vector3d forward = mount.rotation() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(std::asin(-forward.z()), 0.15, 1e-9);
  EXPECT_EQ(log.camera.width(), 64);
  EXPECT_DOUBLE_EQ(log.camera.fx(), 30.0);
  ASSERT_TRUE(log.model);
  ASSERT_EQ(log.commands.size(), 81u);
  EXPECT_NEAR(log.commands[3].steering, 0.05, 1e-9);
}

TEST_F(McapNpmRosbag, SpirReplayDrawsTheRecording) {
  const fs::path out = *dir_ / "replay";
  const std::string command = std::string(SPIR_REPLAY) + " --log " + (*dir_ / "bag.mcap").string() +
                              " --out " + out.string() + " --size 320x180 --link ideal > " +
                              (*dir_ / "replay.txt").string() + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const json summary = json::parse(std::ifstream(out / "summary.json"));
  const json& c = summary;  // one condition: its summary
  EXPECT_GT(c["frames"].get<int>(), 200);
  EXPECT_GT(c["frames_with_background"].get<int>(), 200);
  EXPECT_EQ(c["records"]["rejected"].get<int>(), 0) << c["records"].dump();
  // The robot is drawn whole, from images taken 2.3 s and more before.
  EXPECT_GT(c["robot_height"]["frames"].get<int>(), 100);
  // With an ideal link and no prediction the drawn pose is the newest
  // odometry's, at most one 20 ms period old at 1 m/s.
  EXPECT_LT(c["truth_error"]["position_m"]["max"].get<double>(), 0.02 + 1e-6);
  EXPECT_GT(c["truth_error"]["position_m"]["max"].get<double>(), 0.005);
}

}  // namespace
}  // namespace spir
