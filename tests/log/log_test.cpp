#include <spir/log/log.h>

#include <spir/engine/jpeg.h>
#include <spir/engine/robot_file.h>
#include <spir/raster/mesh.h>

#include <opencv2/imgcodecs.hpp>

#include "test_support.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

namespace spir {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path dir = test::scratchPath("spir_log_" + name);
  fs::remove_all(dir);
  return dir;
}

// A three-image log with known values.
fs::path writeSmallLog(const std::string& name) {
  const fs::path dir = freshDir(name);
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 0.8);
  LogWriter log(dir, defaultRobotDescription(), camera, "unit test", true);
  const std::vector<std::uint8_t> jpeg = encodeJpeg(test::testCard(64, 48), 80);
  for (int i = 0; i < 3; ++i) {
    RobotState s;
    s.stamp = robotTime(0.1 * i);
    s.world_T_robot = poseFromXyzRpy({1.0 + i, -2.0, 0.05}, {0.01, -0.02, 0.3 * i});
    s.speed = 1.0;
    s.steering = 0.1 * i;
    s.yaw_rate = -0.2 * i;
    log.addPose(s);
    log.addImage(s.stamp, jpeg, s.world_T_robot);
    log.addCommand({stationTime(0.1 * i - 0.05), 0.5 * i, -0.1 * i});
  }
  log.setCentreLine({{0, 0}, {10, 0}, {10, 10}});
  log.close();
  return dir;
}

void replaceLine(const fs::path& file, int line, const std::string& text) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  in.close();
  lines.at(static_cast<std::size_t>(line - 1)) = text;
  std::ofstream out(file);
  for (const auto& l : lines) out << l << '\n';
}

// The error, with its file and line, when reading `dir` fails.
std::string readError(const fs::path& dir) {
  try {
    readLog(dir);
  } catch (const LogError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Log, RoundTripKeepsEveryValue) {
  const fs::path dir = writeSmallLog("round_trip");
  const Log log = readLog(dir);
  EXPECT_EQ(log.version, kLogFormatVersion);
  EXPECT_EQ(log.source, "unit test");
  ASSERT_EQ(log.images.size(), 3u);
  ASSERT_EQ(log.poses.size(), 3u);
  ASSERT_EQ(log.centre_line.size(), 3u);
  EXPECT_EQ(log.camera.width(), 64);
  EXPECT_EQ(log.robot.name, defaultRobotDescription().name);
  EXPECT_TRUE(log.robot.robot_T_camera.isApprox(defaultRobotDescription().robot_T_camera, 1e-12));
  for (int i = 0; i < 3; ++i) {
    const Pose3 expected = poseFromXyzRpy({1.0 + i, -2.0, 0.05}, {0.01, -0.02, 0.3 * i});
    EXPECT_EQ(log.images[i].id, static_cast<std::uint64_t>(i));
    EXPECT_NEAR(toSeconds(log.images[i].stamp), 0.1 * i, 1e-9);
    EXPECT_TRUE(log.images[i].world_T_robot.isApprox(expected, 1e-10));
    EXPECT_TRUE(log.poses[i].world_T_robot.isApprox(expected, 1e-10));
    EXPECT_NEAR(log.poses[i].steering, 0.1 * i, 1e-9);
    EXPECT_NEAR(log.poses[i].yaw_rate, -0.2 * i, 1e-9);
    EXPECT_TRUE(fs::is_regular_file(log.images[i].file));
    EXPECT_GT(readImageBytes(log.images[i]).size(), 100u);
  }
  EXPECT_EQ(log.centre_line[2], Eigen::Vector2d(10, 10));
}

TEST(Log, Version2KeepsTheCommands) {
  const Log log = readLog(writeSmallLog("commands"));
  ASSERT_EQ(log.commands.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(toSeconds(log.commands[i].stamp), 0.1 * i - 0.05);
    EXPECT_DOUBLE_EQ(log.commands[i].speed, 0.5 * i);
    EXPECT_DOUBLE_EQ(log.commands[i].steering, -0.1 * i);
  }
  EXPECT_FALSE(log.command_delay);
  // The robot description's dynamics travel with it.
  EXPECT_EQ(log.robot.dynamics.control_period, defaultRobotDescription().dynamics.control_period);
}

TEST(Log, Version1LogsStillRead) {
  // A version-1 manifest (no commands key) and no commands.csv.
  const fs::path dir = writeSmallLog("version1");
  replaceLine(dir / "manifest.yaml", 2, "version: 1");
  replaceLine(dir / "manifest.yaml", 8, "");
  fs::remove(dir / "commands.csv");
  const Log log = readLog(dir);
  EXPECT_EQ(log.version, 1);
  EXPECT_TRUE(log.commands.empty());
  EXPECT_EQ(log.poses.size(), 3u);
}

TEST(Log, CommandsMustBeOrderedAndTheDelaySane) {
  fs::path dir = writeSmallLog("commands_order");
  replaceLine(dir / "commands.csv", 3, "-1.0,0.5,0.0");
  EXPECT_EQ(readError(dir), (dir / "commands.csv").string() + ":3: stamp must increase");
  dir = writeSmallLog("commands_nan");
  replaceLine(dir / "commands.csv", 2, "0.0,nan,0.0");
  EXPECT_NE(readError(dir).find("commands.csv:2: column 'speed'"), std::string::npos);
  dir = writeSmallLog("command_delay");
  std::ofstream(dir / "manifest.yaml", std::ios::app) << "command_delay: -3\n";
  EXPECT_NE(readError(dir).find("command_delay: expected seconds in [0, 60]"), std::string::npos);
}

// A finite but absurd pose is refused with its line.
TEST(Log, AbsurdPosesAreRefused) {
  const fs::path dir = writeSmallLog("absurd_pose");
  replaceLine(dir / "poses.csv", 3, "0.100000,1e308,-2,0.05,0.01,-0.02,0.3,1,0.1,-0.2");
  EXPECT_EQ(readError(dir), (dir / "poses.csv").string() + ":3: pose: translation beyond 1e6 m");
}

// A log is data from elsewhere. Its paths stay inside
// it, its files are regular and bounded, and messages quote a bounded prefix.
TEST(Log, PathsStayInsideTheLogAndFilesAreBounded) {
  fs::path dir = writeSmallLog("climb");
  fs::create_directories(dir.parent_path() / "outside");
  std::ofstream(dir.parent_path() / "outside" / "x.jpg") << "not an image";
  replaceLine(dir / "images.csv", 2, "0,0.000000,../outside/x.jpg,1,-2,0.05,0.01,-0.02,0");
  EXPECT_EQ(readError(dir),
            (dir / "images.csv").string() + ":2: path '../outside/x.jpg' leaves the log directory");
  dir = writeSmallLog("absolute_manifest");
  replaceLine(dir / "manifest.yaml", 7, "poses: /etc/passwd");
  EXPECT_NE(readError(dir).find("manifest.yaml:7: expected a path relative to the log, got "
                                "'/etc/passwd'"),
            std::string::npos)
      << readError(dir);
  dir = writeSmallLog("symlink_out");
  fs::remove(dir / "camera.yaml");
  fs::create_symlink("/etc/hostname", dir / "camera.yaml");
  EXPECT_NE(readError(dir).find("path 'camera.yaml' leaves the log directory"), std::string::npos)
      << readError(dir);
  dir = writeSmallLog("device");
  fs::remove(dir / "poses.csv");
  fs::create_symlink("/dev/zero", dir / "poses.csv");
  EXPECT_NE(readError(dir).find("leaves the log directory"), std::string::npos) << readError(dir);
  dir = writeSmallLog("directory_image");
  fs::remove(dir / "images" / "000001.jpg");
  fs::create_directories(dir / "images" / "000001.jpg");
  EXPECT_NE(readError(dir).find(": not a regular file"), std::string::npos) << readError(dir);
  dir = writeSmallLog("long_line");
  replaceLine(dir / "poses.csv", 2, std::string(50000, '7'));
  const std::string long_line = readError(dir);
  EXPECT_NE(long_line.find("poses.csv:2: line longer than 4096 characters"), std::string::npos);
  EXPECT_LT(long_line.size(), 300u);
  dir = writeSmallLog("long_field");
  replaceLine(dir / "poses.csv", 2, std::string(3000, 'x') + ",0,0,0,0,0,0,0,0,0");
  EXPECT_LT(readError(dir).size(), 300u) << "a bounded prefix of the field";
  // robot.yaml's mapping form names its mesh by `file`: kept inside too.
  dir = writeSmallLog("mesh_mapping_out");
  std::ofstream(dir.parent_path() / "outside" / "robot.stl") << "solid x\nendsolid x\n";
  std::ofstream(dir / "robot.yaml", std::ios::app)
      << "mesh: {file: " << (dir.parent_path() / "outside" / "robot.stl").string() << "}\n";
  EXPECT_NE(readError(dir).find("robot.yaml:"), std::string::npos) << readError(dir);
  EXPECT_NE(readError(dir).find("expected a path relative to the log"), std::string::npos)
      << readError(dir);
  dir = writeSmallLog("duplicate_key");
  std::ofstream(dir / "manifest.yaml", std::ios::app) << "poses: poses.csv\n";
  EXPECT_NE(readError(dir).find("manifest.yaml: poses: key given twice"), std::string::npos)
      << readError(dir);
}

// What a log's URDF and meshes name stays inside the log as well: a mesh
// named by a relative path, by file:// or by package:// that resolves out of
// the log, a link in the log that points out of it, and an OBJ's material
// library or texture outside, are each refused by name when the model is
// loaded; the same mesh inside the log loads.
TEST(Log, AUrdfsMeshesAndTheirFilesStayInsideTheLog) {
  const fs::path outside = test::scratchPath("spir_log_urdf_outside");
  fs::create_directories(outside);
  const std::string triangle =
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0.5\n"
      "endloop\nendfacet\nendsolid t\n";
  std::ofstream(outside / "robot.stl") << triangle;
  const auto withUrdf = [&](const std::string& name, const std::string& mesh_uri) {
    const fs::path dir = writeSmallLog(name);
    fs::create_directories(dir / "meshes");
    std::ofstream(dir / "meshes" / "robot.stl") << triangle;
    std::ofstream(dir / "robot.yaml", std::ios::app) << "urdf: robot.urdf\n";
    std::ofstream(dir / "robot.urdf")
        << "<robot name='r'><link name='base_footprint'><visual><geometry><mesh filename='"
        << mesh_uri << "'/></geometry></visual></link></robot>\n";
    return dir;
  };
  const auto modelError = [](const fs::path& dir) {
    const Log log = readLog(dir);
    try {
      robotModelFor(log.robot);
    } catch (const MeshError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  const fs::path inside = withUrdf("urdf_inside", "meshes/robot.stl");
  EXPECT_EQ(robotModelFor(readLog(inside).robot).triangleCount(), 1u);
  const std::string refused = "lies outside the folders its files may come from: ";
  const std::string relative = "../" + outside.filename().string() + "/robot.stl";
  for (const auto& [name, uri] : std::vector<std::pair<std::string, std::string>>{
           {"urdf_relative", relative},
           {"urdf_file_uri", "file://" + fs::absolute(outside / "robot.stl").string()},
           {"urdf_package", "package://r/" + outside.filename().string() + "/robot.stl"}}) {
    const std::string error = modelError(withUrdf(name, uri));
    EXPECT_NE(error.find(refused), std::string::npos) << name << ": " << error;
    EXPECT_NE(error.find("robot.stl"), std::string::npos) << name << ": " << error;
  }
  const fs::path linked = withUrdf("urdf_link_out", "meshes/linked.stl");
  fs::create_symlink(fs::absolute(outside / "robot.stl"), linked / "meshes" / "linked.stl");
  EXPECT_NE(modelError(linked).find(refused), std::string::npos) << modelError(linked);
  // An OBJ in the log whose material library, or whose texture, is outside.
  std::ofstream(outside / "red.mtl") << "newmtl red\nKd 1 0 0\n";
  cv::imwrite((outside / "t.png").string(), cv::Mat(4, 4, CV_8UC3, cv::Scalar(0, 0, 255)));
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0.5\nvt 0 0\nvt 1 0\nvt 0 1\n"
      "usemtl red\nf 1/1 2/2 3/3\n";
  const fs::path mtl_out = withUrdf("obj_mtl_out", "meshes/robot.obj");
  std::ofstream(mtl_out / "meshes" / "robot.obj")
      << "mtllib ../../" << outside.filename().string() << "/red.mtl\n"
      << obj;
  EXPECT_NE(modelError(mtl_out).find("red.mtl' " + refused), std::string::npos)
      << modelError(mtl_out);
  const fs::path texture_out = withUrdf("obj_texture_out", "meshes/robot.obj");
  std::ofstream(texture_out / "meshes" / "robot.mtl")
      << "newmtl red\nKd 1 1 1\nmap_Kd " << fs::absolute(outside / "t.png").string() << "\n";
  std::ofstream(texture_out / "meshes" / "robot.obj") << "mtllib robot.mtl\n" << obj;
  EXPECT_NE(modelError(texture_out).find("t.png' " + refused), std::string::npos)
      << modelError(texture_out);
  // A robot the user names (--robot) is not held to the log.
  Log log = readLog(inside);
  EXPECT_EQ(robotModelFor(loadRobot(outside / "robot.stl", log.robot)).triangleCount(), 1u);
}

TEST(Log, MissingImageNamesTheCsvLine) {
  const fs::path dir = writeSmallLog("missing_image");
  fs::remove(dir / "images" / "000001.jpg");
  EXPECT_EQ(readError(dir),
            (dir / "images.csv").string() + ":3: image 'images/000001.jpg' is missing");
}

TEST(Log, BadRowsNameTheFileLineAndColumn) {
  {
    const fs::path dir = writeSmallLog("bad_number");
    replaceLine(dir / "poses.csv", 3, "0.02,1,2,x,0,0,0,1,0,0");
    EXPECT_EQ(readError(dir),
              (dir / "poses.csv").string() + ":3: column 'z': expected a number, got 'x'");
  }
  {
    const fs::path dir = writeSmallLog("short_row");
    replaceLine(dir / "poses.csv", 2, "0.0,1,2");
    EXPECT_EQ(readError(dir), (dir / "poses.csv").string() + ":2: expected 10 columns, got 3");
  }
  {
    const fs::path dir = writeSmallLog("nan_pose");
    replaceLine(dir / "poses.csv", 4, "0.2,nan,0,0,0,0,0,1,0,0");
    EXPECT_EQ(readError(dir), (dir / "poses.csv").string() + ":4: column 'x': must be finite");
  }
  {
    const fs::path dir = writeSmallLog("out_of_order");
    replaceLine(dir / "images.csv", 4, "2,0.05,images/000002.jpg,0,0,0,0,0,0");
    EXPECT_EQ(readError(dir), (dir / "images.csv").string() + ":4: stamp must increase");
  }
  {
    const fs::path dir = writeSmallLog("bad_header");
    replaceLine(dir / "images.csv", 1, "id,time,file,x,y,z,roll,pitch,yaw");
    EXPECT_NE(readError(dir).find("images.csv:1: header is 'id,time,"), std::string::npos);
  }
}

TEST(Log, UnknownVersionAndMissingPartsAreRefused) {
  {
    const fs::path dir = writeSmallLog("version");
    replaceLine(dir / "manifest.yaml", 2, "version: 7");
    EXPECT_EQ(readError(dir), (dir / "manifest.yaml").string() +
                                  ":2: unknown version '7' (this reader knows versions 1 and 2)");
  }
  {
    const fs::path dir = writeSmallLog("no_poses");
    fs::remove(dir / "poses.csv");
    EXPECT_EQ(readError(dir), (dir / "poses.csv").string() + ": the file is missing");
  }
  {
    const fs::path dir = writeSmallLog("bad_robot");
    std::ofstream(dir / "robot.yaml") << "name: x\n";
    EXPECT_NE(readError(dir).find("robot.yaml"), std::string::npos);
    EXPECT_NE(readError(dir).find("body"), std::string::npos);
  }
  EXPECT_NE(readError(freshDir("nothing")).find("manifest.yaml: not found"), std::string::npos);
}

}  // namespace
}  // namespace spir
