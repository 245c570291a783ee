// Robots as users have them: a description YAML, a URDF or a mesh file, and
// a mesh placed in R by the description (loadRobot, MeshPlacement).
#include "spir/engine/robot_file.h"
#include "spir/engine/config.h"
#include "spir/engine/engine.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <future>

namespace spir {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = test::scratchPath("spir_robot_file_test");
  fs::create_directories(dir);
  return dir / name;
}

// A box as a Wavefront OBJ, corners lo..hi in the file's own units and axes.
fs::path writeBoxObj(const std::string& name, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  const fs::path file = scratch(name);
  std::ofstream out(file);
  for (int i = 0; i < 8; ++i) {
    out << "v " << (i & 1 ? hi.x() : lo.x()) << ' ' << (i & 2 ? hi.y() : lo.y()) << ' '
        << (i & 4 ? hi.z() : lo.z()) << '\n';
  }
  // Twelve triangles (1-based), outward or not: the ray caster is two-sided.
  const int faces[12][3] = {{1, 3, 2}, {2, 3, 4}, {5, 6, 7}, {6, 8, 7}, {1, 2, 5}, {2, 6, 5},
                            {3, 7, 4}, {4, 7, 8}, {1, 5, 3}, {3, 5, 7}, {2, 4, 6}, {4, 8, 6}};
  for (const auto& f : faces) out << "f " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  return file;
}

std::string robotYaml(const std::string& mesh_line) {
  return "name: placed\n"
         "body: {min: [-0.3, -0.35, 0.0], max: [1.3, 0.35, 0.7]}\n"
         "kinematics: {type: ackermann, wheelbase: 1.0, track: 0.6, max_steering: 0.6}\n"
         "wheel_radius: 0.2\n"
         "camera_mount: {xyz: [1.0, 0.0, 1.1], rpy: [0.0, 0.2, 0.0]}\n" +
         mesh_line + "\n";
}

void expectBox(const Eigen::AlignedBox3d& box, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
               double tolerance) {
  EXPECT_TRUE(box.min().isApprox(lo, tolerance) || (box.min() - lo).norm() < tolerance)
      << box.min().transpose() << " vs " << lo.transpose();
  EXPECT_TRUE((box.max() - hi).norm() < tolerance)
      << box.max().transpose() << " vs " << hi.transpose();
}

// A glTF-style Y-up file in millimetres (x left, y up, z forward) lands as
// the default UGV's body once placed with up: y and scale: 0.001.
TEST(RobotFile, AMillimetreYUpMeshIsPlacedInR) {
  const fs::path obj = writeBoxObj("rover_mm_yup.obj", {-350, 0, -300}, {350, 700, 1300});
  const fs::path yaml = scratch("placed.yaml");
  std::ofstream(yaml) << robotYaml("mesh: {file: rover_mm_yup.obj, up: y, scale: 0.001}");
  const RobotDescription robot = loadRobot(yaml, defaultRobotDescription());
  EXPECT_EQ(robot.mesh_placement.up, UpAxis::kY);
  const RobotModel model = robotModelFor(robot);
  expectBox(model.bounds(), {-0.3, -0.35, 0.0}, {1.3, 0.35, 0.7}, 1e-6);

  // xyz and rpy move it further: a quarter turn about z, then 0.5 m up.
  std::ofstream(yaml) << robotYaml(
      "mesh: {file: rover_mm_yup.obj, up: y, scale: [0.001, 0.001, 0.001], xyz: [0, 0, 0.5], "
      "rpy: [0, 0, 1.5707963267948966]}");
  const RobotModel turned = robotModelFor(loadRobot(yaml, defaultRobotDescription()));
  expectBox(turned.bounds(), {-0.35, -0.3, 0.5}, {0.35, 1.3, 1.2}, 1e-6);
}

TEST(RobotFile, PlacementRoundTripsThroughYaml) {
  RobotDescription robot = defaultRobotDescription();
  robot.mesh = "/abs/rover.glb";
  robot.mesh_placement.up = UpAxis::kY;
  robot.mesh_placement.scale = {0.001, 0.002, 0.003};
  robot.mesh_placement.robot_T_mesh = poseFromXyzRpy({0.1, -0.2, 0.3}, {0.01, 0.02, 0.5});
  const RobotDescription back =
      parseRobotDescription(toRobotDescriptionYaml(robot), "round-trip", "/tmp");
  EXPECT_EQ(back.mesh, robot.mesh);
  EXPECT_EQ(back.mesh_placement.up, UpAxis::kY);
  EXPECT_TRUE(back.mesh_placement.scale.isApprox(robot.mesh_placement.scale, 1e-12));
  EXPECT_TRUE(back.mesh_placement.robot_T_mesh.matrix().isApprox(
      robot.mesh_placement.robot_T_mesh.matrix(), 1e-12));
  // No placement: the plain form, as before.
  RobotDescription plain = defaultRobotDescription();
  plain.mesh = "/abs/rover.stl";
  EXPECT_NE(toRobotDescriptionYaml(plain).find("mesh: /abs/rover.stl"), std::string::npos);
}

TEST(RobotFile, PlacementErrorsNameTheKey) {
  const auto error = [](const std::string& mesh_line) {
    try {
      parseRobotDescription(robotYaml(mesh_line), "robot.yaml", "/tmp");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error("mesh: {file: a.stl, up: x}").find("mesh.up: expected 'z' or 'y'"),
            std::string::npos);
  EXPECT_NE(error("mesh: {file: a.stl, scale: -1}").find("mesh.scale: must lie in"),
            std::string::npos);
  EXPECT_NE(error("mesh: {file: a.stl, scale: [1, 0, 1]}").find("mesh.scale"), std::string::npos);
  EXPECT_NE(error("mesh: {file: a.stl, offset: [1, 0, 1]}").find("mesh.offset: unknown key"),
            std::string::npos);
  EXPECT_NE(error("mesh: {up: y}").find("mesh.file: missing"), std::string::npos);
  EXPECT_NE(error("mesh: {file: a.stl, xyz: [1e9, 0, 0]}").find("mesh.xyz"), std::string::npos);
}

// A mesh alone: the body box is the model's bounds, the rest is the base's.
TEST(RobotFile, AMeshAloneGivesTheModelAndItsBodyBox) {
  const fs::path obj = writeBoxObj("crate.obj", {-0.2, -0.25, 0.0}, {0.6, 0.25, 0.45});
  RobotDescription base = defaultRobotDescription();
  base.kinematics = {DriveType::kSkidSteer, 0.4, 0.45, 0.0};
  const RobotDescription robot = loadRobot(obj, base);
  EXPECT_EQ(robot.name, "crate");
  EXPECT_EQ(robot.mesh, fs::absolute(obj).lexically_normal());
  expectBox(robot.body, {-0.2, -0.25, 0.0}, {0.6, 0.25, 0.45}, 1e-6);
  EXPECT_EQ(robot.kinematics.type, DriveType::kSkidSteer);
  EXPECT_DOUBLE_EQ(robot.kinematics.track, 0.45);
  EXPECT_TRUE(robot.robot_T_camera.isApprox(base.robot_T_camera));

  const fs::path sunk = writeBoxObj("sunk.obj", {0, 0, -2}, {1, 1, -1});
  try {
    loadRobot(sunk, base);
    ADD_FAILURE() << "a model below the ground was accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("below the ground"), std::string::npos) << e.what();
  }
}

TEST(RobotFile, AYamlIsADescriptionAndBrokenFilesNameThemselves) {
  const fs::path yaml = scratch("plain.yml");
  std::ofstream(yaml) << robotYaml("");
  EXPECT_EQ(loadRobot(yaml, defaultRobotDescription()).name, "placed");
  // The failure the issue reports: a URDF read as YAML. Now it is read as a
  // URDF, and a broken one says so with its name.
  const fs::path broken = scratch("broken.urdf");
  std::ofstream(broken) << "<robot name='x'><link name='a'>";
  try {
    loadRobot(broken, defaultRobotDescription());
    ADD_FAILURE() << "a broken URDF was accepted";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.urdf"), std::string::npos) << e.what();
  }
  EXPECT_THROW(loadRobot(scratch("absent.stl"), defaultRobotDescription()), MeshError);
}

// The Husky's URDF (real data): its wheel joints give a 0.512 m wheelbase, a
// 0.5708 m track and wheel centres 0.1651 m above base_footprint, the radius
// its collision cylinders give too.
TEST(RobotFile, HuskyUrdfGivesItsWheelGeometry) {
  SPIR_REQUIRE_SHARED_DATA("husky/urdf/husky.urdf");
  RobotDescription base = defaultRobotDescription();
  base.kinematics.type = DriveType::kSkidSteer;
  const RobotDescription husky = loadRobot(test::sharedData() / "husky/urdf/husky.urdf", base);
  EXPECT_EQ(husky.name, "husky");
  EXPECT_NEAR(husky.kinematics.wheelbase, 0.512, 1e-6);
  EXPECT_NEAR(husky.kinematics.track, 0.5708, 1e-6);
  EXPECT_NEAR(husky.wheel_radius, 0.1651, 1e-6);
  EXPECT_EQ(husky.kinematics.type, DriveType::kSkidSteer);
  // The body box: on the ground (base_footprint; the visual tyre mesh, 0.178 m
  // in radius, reaches 13 mm below it), about 1 m long.
  EXPECT_NEAR(husky.body.min().z(), 0.0, 0.015);
  EXPECT_GT(husky.body.sizes().x(), 0.9);
  EXPECT_LT(husky.body.sizes().x(), 1.1);
  EXPECT_FALSE(husky.urdf.empty());
  EXPECT_GT(robotModelFor(husky).triangleCount(), 1000u);
}

// The same URDF as /robot_description sends it: text without a file, its
// package://husky_description/ found through the package path, the Husky
// again: skid steer (no steering joints), the same wheels, the same model.
TEST(RobotFile, AUrdfTextFindsItsPackagesOnThePackagePath) {
  SPIR_REQUIRE_SHARED_DATA("husky/urdf/husky.urdf");
  const fs::path urdf = test::sharedData() / "husky/urdf/husky.urdf";
  const std::string text = readUrdfText(urdf, 16 << 20);
  const fs::path packages = scratch("packages");
  fs::remove_all(packages);
  fs::create_directories(packages / "elsewhere");
  fs::create_directory_symlink(fs::absolute(test::sharedData() / "husky"),
                               packages / "husky_description");
  const RobotDescription base = defaultRobotDescription();  // Ackermann
  const RobotFromUrdf husky =
      robotFromUrdfText(text, "/robot_description", {packages / "elsewhere", packages}, base);
  EXPECT_EQ(husky.description.kinematics.type, DriveType::kSkidSteer);
  EXPECT_NEAR(husky.description.kinematics.wheelbase, 0.512, 1e-6);
  EXPECT_NEAR(husky.description.kinematics.track, 0.5708, 1e-6);
  EXPECT_EQ(husky.model.triangleCount(), robotModelFor(loadRobot(urdf, base)).triangleCount());
  EXPECT_TRUE(husky.description.urdf.empty());  // nothing to read again
  // Without the folder, the error names the package and the source.
  try {
    robotFromUrdfText(text, "/robot_description", {packages / "elsewhere"}, base);
    ADD_FAILURE() << "no package path, yet loaded";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("husky_description"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("/robot_description"), std::string::npos) << e.what();
  }
  fs::remove_all(packages);
}

// URDF text from a recording or the network reads meshes only from the
// package path, however it names them: file:// or a bare path elsewhere is
// refused by name, package:// and file:// inside the path load.
TEST(RobotFile, AUrdfTextReadsMeshesOnlyFromThePackagePath) {
  const fs::path packages = scratch("confined_packages");
  const fs::path elsewhere = scratch("confined_elsewhere");
  fs::remove_all(packages);
  fs::create_directories(packages / "rover" / "meshes");
  fs::create_directories(elsewhere);
  const std::string triangle =
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0.5\n"
      "endloop\nendfacet\nendsolid t\n";
  std::ofstream(packages / "rover" / "meshes" / "body.stl") << triangle;
  std::ofstream(elsewhere / "body.stl") << triangle;
  const auto urdf = [](const std::string& uri) {
    return "<robot name='rover'><link name='base_footprint'><visual><geometry><mesh filename='" +
           uri + "'/></geometry></visual></link></robot>";
  };
  const RobotDescription base = defaultRobotDescription();
  const std::vector<fs::path> path{packages};
  EXPECT_EQ(
      robotFromUrdfText(urdf("package://rover/meshes/body.stl"), "/robot_description", path, base)
          .model.triangleCount(),
      1u);
  EXPECT_EQ(robotFromUrdfText(
                urdf("file://" + fs::absolute(packages).string() + "/rover/meshes/body.stl"),
                "/robot_description", path, base)
                .model.triangleCount(),
            1u);
  for (const std::string& uri :
       {"file://" + fs::absolute(elsewhere / "body.stl").string(),
        fs::absolute(elsewhere / "body.stl").string(), std::string("file:///dev/zero")}) {
    try {
      robotFromUrdfText(urdf(uri), "/robot_description", path, base);
      ADD_FAILURE() << uri << " loaded";
    } catch (const MeshError& e) {
      EXPECT_NE(std::string(e.what()).find("lies outside the folders its files may come from"),
                std::string::npos)
          << e.what();
    }
  }
  fs::remove_all(packages);
}

// The URDF's package layout is looked up from its text before the model is
// loaded; that read is bounded too, so a FIFO named like a URDF is refused
// at once instead of being read for ever.
TEST(RobotFile, AFifoNamedUrdfIsRefusedWithinASecond) {
  const fs::path fifo = scratch("robot.urdf");
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  auto refused = std::async(std::launch::async, [&]() -> std::string {
    try {
      loadRobot(fifo, defaultRobotDescription());
      return "";
    } catch (const MeshError& e) {
      return e.what();
    }
  });
  ASSERT_EQ(refused.wait_for(std::chrono::seconds(1)), std::future_status::ready)
      << "loadRobot blocked on a FIFO";
  EXPECT_EQ(refused.get(), fifo.string() + ": the URDF: not a regular file");
  fs::remove(fifo);
}

}  // namespace
}  // namespace spir
