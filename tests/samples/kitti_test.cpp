// Real data: KITTI odometry sequence 06 (frames 0-50) through the importer.

#include "sim/kitti.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <functional>

#include <fstream>
#include <sstream>

namespace spir::samples {
namespace {

namespace fs = std::filesystem;

fs::path importSequence() {
  const fs::path out = test::scratchPath("spir_kitti06_log");
  fs::remove_all(out);
  importKitti(test::sharedData() / "kitti06", out, kittiCar());
  return out;
}

TEST(Kitti, ImportedPosesReproducePosesTxt) {
  SPIR_REQUIRE_SHARED_DATA("kitti06/poses.txt");
  const Log log = readLog(importSequence());
  // poses.txt read here independently, as plain numbers.
  std::ifstream in(test::sharedData() / "kitti06" / "poses.txt");
  std::vector<Eigen::Matrix<double, 3, 4>> expected;
  for (std::string line; std::getline(in, line);) {
    std::istringstream row(line);
    Eigen::Matrix<double, 3, 4> m;
    for (int i = 0; i < 12; ++i) row >> m(i / 4, i % 4);
    expected.push_back(m);
  }
  ASSERT_EQ(log.poses.size(), 51u);
  ASSERT_EQ(expected.size(), 51u);
  ASSERT_EQ(log.images.size(), 51u);
  const Pose3 robot_T_camera = log.robot.robot_T_camera;
  double worst_t = 0.0, worst_r = 0.0;
  for (std::size_t i = 0; i < expected.size(); ++i) {
    // Back to KITTI's frame: camera 0 at frame 0, y down.
    const Pose3 kitti_T_camera =
        robot_T_camera.inverse() * log.poses[i].world_T_robot * robot_T_camera;
    worst_t = std::max(worst_t, (kitti_T_camera.translation() - expected[i].col(3)).norm());
    worst_r = std::max(worst_r,
                       (kitti_T_camera.linear() - expected[i].leftCols<3>()).cwiseAbs().maxCoeff());
    EXPECT_TRUE(log.images[i].world_T_robot.isApprox(log.poses[i].world_T_robot, 1e-12));
  }
  EXPECT_LT(worst_t, 1e-5) << "m";
  EXPECT_LT(worst_r, 1e-5);
  // The z-up world: the car drives ~60 m along +x. It ends 1.2 m higher: a
  // 2 % grade, or a camera pitched ~1.1 deg down that the default level
  // mount does not model; either way it stays near the ground plane.
  const Eigen::Vector3d end = log.poses.back().world_T_robot.translation();
  EXPECT_NEAR(end.x(), 59.8, 1.0);
  EXPECT_LT(std::abs(end.y()), 3.0);
  EXPECT_LT(std::abs(end.z()), 2.0);
  EXPECT_NEAR(log.poses[25].speed, 11.5, 1.0);
  EXPECT_NEAR(toSeconds(log.poses.back().stamp), 5.196, 0.01);
  EXPECT_NEAR(log.camera.fx(), 707.0912, 1e-9);
  EXPECT_EQ(log.camera.width(), 1226);
}

TEST(Kitti, LaterRobotOriginsFallOnTheRoadAhead) {
  SPIR_REQUIRE_SHARED_DATA("kitti06/poses.txt");
  const Log log = readLog(importSequence());
  const CameraModel& camera = log.camera;
  int checked = 0;
  for (std::size_t i = 0; i + 20 < log.images.size(); i += 10) {
    const Pose3 camera_T_world = (log.images[i].world_T_robot * log.robot.robot_T_camera).inverse();
    double last_v = 1e9;
    // At 11.5 m/s the ground enters this camera's view ~6 m ahead: 8 frames on.
    for (std::size_t j = i + 8; j <= i + 20; ++j) {
      const Eigen::Vector3d p = camera_T_world * log.poses[j].world_T_robot.translation();
      const auto px = camera.project(p);
      ASSERT_TRUE(px && camera.contains(*px)) << "frame " << j << " in image " << i;
      EXPECT_GT(px->y(), camera.cy() + 5.0) << "below the horizon: on the ground";
      EXPECT_LT(std::abs(px->x() - camera.cx()), 0.15 * camera.width()) << "ahead, on the road";
      EXPECT_LT(px->y(), last_v) << "farther frames lie higher, towards the horizon";
      last_v = px->y();
      ++checked;
    }
  }
  EXPECT_EQ(checked, 4 * 13);
}

// The importer wrote logs its own reader refused,
// accepted shears and degenerate P0s, and left partial logs behind.
TEST(Kitti, ImporterValidatesBeforeWritingAndLeavesNoPartialLog) {
  SPIR_REQUIRE_SHARED_DATA("kitti06/poses.txt");
  const fs::path kitti = test::sharedData() / "kitti06";
  const fs::path seq = test::scratchPath("spir_kitti_hostile");
  const fs::path out = test::scratchPath("spir_kitti_hostile_out");
  const auto fresh = [&] {
    fs::remove_all(seq);
    fs::remove_all(out);
    fs::copy(kitti, seq, fs::copy_options::recursive);
  };
  const auto refusal = [&](const RobotDescription& car) -> std::string {
    try {
      importKitti(seq, out, car);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "(imported)";
  };
  fresh();
  EXPECT_NE(refusal(kittiCar({std::nan(""), 0.0, 1.0})).find("the camera mount"),
            std::string::npos);
  // A shear in the first pose (det 1, but not a rotation).
  fresh();
  std::ofstream(seq / "poses.txt") << "1 0.5 0 0 0 1 0 0 0 0 1 0\n";
  EXPECT_NE(refusal(kittiCar()).find("poses.txt:1: the rotation is not a rotation"),
            std::string::npos);
  // A degenerate P0 (a last row of zeros; a focal length of 1e-20).
  fresh();
  std::ofstream(seq / "calib.txt") << "707 0 601 0 0 707 183 0 0 0 0 0\n";
  EXPECT_NE(refusal(kittiCar()).find("P0 is not a rectified pinhole"), std::string::npos);
  std::ofstream(seq / "calib.txt") << "1e-20 0 601 0 0 1e-20 183 0 0 0 1 0\n";
  EXPECT_NE(refusal(kittiCar()).find("P0: CameraModel: focal lengths"), std::string::npos);
  // A frame whose PNG header claims 30000 x 30000 pixels (5.1 GB decoded)
  // is refused by its header, before it is decoded.
  fresh();
  {
    std::string huge = "\x89PNG\r\n\x1a\n";
    huge += std::string("\0\0\0\x0dIHDR\0\0\x75\x30\0\0\x75\x30\x08\x02\0\0\0", 21);
    std::ofstream(seq / "image_l" / "000000.png", std::ios::binary)
        << huge << std::string(64, '\0');
  }
  EXPECT_NE(
      refusal(kittiCar()).find("000000.png: 30000x30000 pixels (png header), beyond the budget"),
      std::string::npos)
      << refusal(kittiCar());
  // A frame that fails half way: no log, whole or partial.
  fresh();
  fs::remove(seq / "image_l" / "000030.png");
  EXPECT_NE(refusal(kittiCar()).find("000030.png"), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  const auto temporaries = [&] {  // writeFileAtomically's ".NAME.tmp.PID.N"
    std::string prefix = out.filename().string();
    prefix.insert(0, 1, '.');
    prefix.append(".tmp");
    int n = 0;
    for (const auto& e : fs::directory_iterator(out.parent_path())) {
      n += e.path().filename().string().rfind(prefix, 0) == 0;
    }
    return n;
  };
  EXPECT_EQ(temporaries(), 0);
  // Nor does it replace a folder that is not a log.
  fresh();
  fs::create_directories(out);
  std::ofstream(out / "keep.txt") << "someone's file\n";
  EXPECT_NE(refusal(kittiCar()).find("is not a spir log: refusing to replace it"),
            std::string::npos);
  EXPECT_TRUE(fs::exists(out / "keep.txt"));
  // And a whole import reads back. A folder named like the old importer's
  // own scratch (OUT.partial) is someone else's now, and is left alone.
  fresh();
  const fs::path partial = out.string() + ".partial";
  fs::create_directories(partial);
  std::ofstream(partial / "keep.txt") << "someone's file\n";
  EXPECT_EQ(refusal(kittiCar()), "(imported)");
  EXPECT_EQ(readLog(out).images.size(), 51u);
  EXPECT_TRUE(fs::exists(partial / "keep.txt"));
  fs::remove_all(partial);
  // An earlier log is replaced only with force.
  EXPECT_NE(refusal(kittiCar()).find("exists (--force replaces an earlier spir log)"),
            std::string::npos);
  importKitti(seq, out, kittiCar(), 90, true);
  EXPECT_EQ(readLog(out).images.size(), 51u);
  EXPECT_EQ(temporaries(), 0);
}

// A sequence is data from elsewhere: its text files are refused unread when
// they are not regular files (a link to /dev/zero was read for ever).
TEST(Kitti, ReadsOnlyRegularBoundedFiles) {
  const fs::path seq = test::scratchPath("spir_kitti_devices");
  fs::remove_all(seq);
  fs::create_directories(seq / "calib.txt");
  fs::create_symlink("/dev/zero", seq / "poses.txt");
  const auto error = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const LogError& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error([&] { readKittiPoses(seq / "poses.txt"); }),
            (seq / "poses.txt").string() + ": not a regular file");
  EXPECT_EQ(error([&] { readKittiCalib(seq / "calib.txt", 32, 24); }),
            (seq / "calib.txt").string() + ": not a regular file");
  EXPECT_EQ(error([&] { readKittiPoses(seq / "absent.txt"); }),
            (seq / "absent.txt").string() + ": no such file");
  fs::remove_all(seq);
}

TEST(Kitti, BrokenSequenceNamesTheFileAndLine) {
  SPIR_REQUIRE_SHARED_DATA("kitti06/poses.txt");
  const fs::path seq = test::scratchPath("spir_kitti_broken");
  fs::remove_all(seq);
  fs::create_directories(seq / "image_l");
  fs::copy(test::sharedData() / "kitti06" / "calib.txt", seq / "calib.txt");
  std::ofstream(seq / "poses.txt") << "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0 0 0 0 1\n";
  try {
    readKittiPoses(seq / "poses.txt");
    ADD_FAILURE() << "a short pose line was accepted";
  } catch (const LogError& e) {
    EXPECT_EQ(std::string(e.what()),
              (seq / "poses.txt").string() + ":2: expected 12 numbers (a 3x4 pose), got 11");
  }
  try {
    importKitti(seq, test::scratchPath("spir_kitti_broken_out"), kittiCar());
    ADD_FAILURE() << "a sequence without images was imported";
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("poses.txt:2"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace spir::samples
