#include "spir/engine/config.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace spir {
namespace {

// A camera_info file as ROS's camera_calibration writes it.
constexpr const char* kCameraInfo = R"(image_width: 640
image_height: 480
camera_name: front
camera_matrix:
  rows: 3
  cols: 3
  data: [520.5, 0, 318.25, 0, 515.75, 242.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.28, 0.09, 0.0012, -0.0008, 0.0]
rectification_matrix:
  rows: 3
  cols: 3
  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]
projection_matrix:
  rows: 3
  cols: 4
  data: [520.5, 0, 318.25, 0, 0, 515.75, 242.5, 0, 0, 0, 1, 0]
)";

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no error)";
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

TEST(CameraInfo, ParsesTheRosLayout) {
  const CameraModel camera = parseCameraInfo(kCameraInfo, "front.yaml");
  EXPECT_EQ(camera.width(), 640);
  EXPECT_EQ(camera.height(), 480);
  EXPECT_DOUBLE_EQ(camera.fx(), 520.5);
  EXPECT_DOUBLE_EQ(camera.fy(), 515.75);
  EXPECT_DOUBLE_EQ(camera.cx(), 318.25);
  EXPECT_DOUBLE_EQ(camera.cy(), 242.5);
  EXPECT_DOUBLE_EQ(camera.distortion().k1, -0.28);
  EXPECT_DOUBLE_EQ(camera.distortion().p2, -0.0008);
}

TEST(CameraInfo, SaveLoadRoundTripIsExact) {
  const CameraModel camera(1226, 370, 707.0912, 707.0912, 601.8873, 183.1104,
                           {0.1, -0.2, 1e-3, -2e-3, 0.05});
  const auto path = test::scratchPath("spir_camera_info_test.yaml");
  saveCameraInfo(path, camera, "kitti_cam0");
  EXPECT_EQ(loadCameraInfo(path), camera);
  EXPECT_EQ(parseCameraInfo(toCameraInfoYaml(camera, "x"), "mem"), camera);
  std::filesystem::remove(path);
}

TEST(CameraInfo, ErrorsNameTheFileAndTheKey) {
  EXPECT_EQ(errorOf([] { loadCameraInfo("/nonexistent/cam.yaml"); }),
            "/nonexistent/cam.yaml: no such file");
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(replaced(kCameraInfo, "image_width: 640", "image_width: -3"),
                              "cam.yaml");
            }),
            "cam.yaml: image_width: must be a positive integer (got -3)");
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(replaced(kCameraInfo, "image_height: 480\n", ""), "cam.yaml");
            }),
            "cam.yaml: image_height: missing");
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(replaced(kCameraInfo, "[520.5, 0, 318.25, 0, 515.75, 242.5, 0, 0, 1]",
                                       "[520.5, 0, 318.25, 0, 515.75, 242.5, 0, 0]"),
                              "cam.yaml");
            }),
            "cam.yaml: camera_matrix.data: expected 9 numbers, got 8");
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(replaced(kCameraInfo, "318.25, 0, 515.75", "318.25, 0, abc"),
                              "cam.yaml");
            }),
            "cam.yaml: camera_matrix.data[4]: expected a number, got 'abc'");
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(replaced(kCameraInfo, "plumb_bob", "kannala_brandt"), "cam.yaml");
            }),
            "cam.yaml: distortion_model: unsupported distortion model 'kannala_brandt' "
            "(supported: plumb_bob, rational_polynomial, equidistant, none)");
  // The fisheye has four coefficients: the plumb-bob five are refused.
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(replaced(kCameraInfo, "plumb_bob", "equidistant"), "cam.yaml");
            }),
            "cam.yaml: distortion_coefficients.data: equidistant takes at most 4 coefficients, "
            "got 5");
  EXPECT_NE(errorOf([] {
              parseCameraInfo("image_width: [1, 2\n", "cam.yaml");
            }).find("cam.yaml: YAML syntax error at line"),
            std::string::npos);
}

constexpr const char* kRobot = R"(name: test-ugv
body: {min: [-0.3, -0.35, 0.0], max: [1.3, 0.35, 0.9]}
kinematics: {type: ackermann, wheelbase: 1.1, track: 0.62, max_steering: 0.55}
wheel_radius: 0.21
camera_mount: {xyz: [1.0, 0.0, 1.2], rpy: [0.0, 0.25, 0.0]}
mesh: meshes/ugv.stl
)";

TEST(RobotDescription, ParsesAndResolvesPaths) {
  const RobotDescription robot = parseRobotDescription(kRobot, "robot.yaml", "/opt/robots");
  EXPECT_EQ(robot.name, "test-ugv");
  EXPECT_DOUBLE_EQ(robot.height(), 0.9);
  EXPECT_EQ(robot.kinematics.type, DriveType::kAckermann);
  EXPECT_DOUBLE_EQ(robot.kinematics.wheelbase, 1.1);
  EXPECT_DOUBLE_EQ(robot.kinematics.track, 0.62);
  EXPECT_DOUBLE_EQ(robot.kinematics.max_steering, 0.55);
  EXPECT_DOUBLE_EQ(robot.wheel_radius, 0.21);
  EXPECT_EQ(robot.mesh, std::filesystem::path("/opt/robots/meshes/ugv.stl"));
  // The optical axis looks forward and 0.25 rad down from 1.2 m up.
  const Eigen::Vector3d forward = robot.robot_T_camera.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(forward.x(), std::cos(0.25), 1e-12);
  EXPECT_NEAR(forward.z(), -std::sin(0.25), 1e-12);
  EXPECT_NEAR(robot.robot_T_camera.translation().z(), 1.2, 1e-12);
  // Image right is the robot's right (-y).
  EXPECT_NEAR((robot.robot_T_camera.linear() * Eigen::Vector3d::UnitX()).y(), -1.0, 1e-12);
}

TEST(RobotDescription, SkidSteerAndCameraInfoFromFile) {
  const auto dir = test::scratchPath("spir_robot_test");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cam.yaml") << kCameraInfo;
  std::ofstream(dir / "robot.yaml")
      << "name: husky\nbody: {min: [-0.5, -0.34, 0], max: [0.5, 0.34, 0.4]}\n"
         "kinematics: {type: skid_steer, track: 0.5708, wheelbase: 0.512}\n"
         "wheel_radius: 0.1651\ncamera_mount: {xyz: [0.4, 0, 0.5], rpy: [0, 0, 0]}\n"
         "camera_info: cam.yaml\n";
  const RobotDescription robot = loadRobotDescription(dir / "robot.yaml");
  EXPECT_EQ(robot.kinematics.type, DriveType::kSkidSteer);
  ASSERT_TRUE(robot.camera.has_value());
  EXPECT_EQ(robot.camera->width(), 640);
  std::filesystem::remove_all(dir);
}

// A camera_info of /dev/zero was read until memory ran out; a device, a
// folder and an oversized file are refused unread, naming the file.
// Each distortion model camera_info names reads and writes back exactly.
TEST(CameraInfo, EveryDistortionModelRoundTrips) {
  for (const Distortion& d :
       {Distortion::plumbBob(-0.28, 0.09, 0.0012, -0.0008, -0.01),
        Distortion::rationalPolynomial(0.9, -0.1, 0.001, -0.002, 0.02, 1.2, 0.05, 0.004),
        Distortion::equidistant(-0.01, 0.002, -0.0003, 0.00004)}) {
    const CameraModel camera(640, 480, 300.0, 301.0, 319.5, 239.5, d);
    const std::string yaml = toCameraInfoYaml(camera, "lens");
    EXPECT_NE(yaml.find(std::string("distortion_model: ") + toString(d.model)), std::string::npos);
    EXPECT_EQ(parseCameraInfo(yaml, "round-trip"), camera) << yaml;
  }
  // ROS's rational_polynomial with its 8 coefficients, by position.
  const CameraModel rational = parseCameraInfo(
      replaced(replaced(kCameraInfo, "plumb_bob", "rational_polynomial"), "cols: 5", "cols: 8"),
      "cam.yaml");
  EXPECT_EQ(rational.distortion().model, DistortionModel::kRationalPolynomial);
  EXPECT_DOUBLE_EQ(rational.distortion().k1, -0.28);
  EXPECT_EQ(rational.distortion().k4, 0.0);  // absent: zero
}

TEST(CameraInfo, LoadsOnlyBoundedRegularFiles) {
  EXPECT_NE(errorOf([] { loadCameraInfo("/dev/zero"); }).find("/dev/zero: not a regular file"),
            std::string::npos);
  const auto dir = test::scratchPath("spir_config_bounds_test");
  std::filesystem::create_directories(dir);
  EXPECT_NE(errorOf([&] { loadCameraInfo(dir); }).find("not a regular file"), std::string::npos);
  std::ofstream(dir / "big.yaml") << std::string(kMaxConfigBytes + 1, '#');
  EXPECT_NE(
      errorOf([&] { loadCameraInfo(dir / "big.yaml"); }).find("larger than the 1048576-byte limit"),
      std::string::npos);
  std::ofstream(dir / "robot.yaml")
      << "name: r\nbody: {min: [-0.5, -0.3, 0], max: [0.5, 0.3, 0.4]}\n"
         "kinematics: {type: skid_steer, track: 0.5, wheelbase: 0.5}\n"
         "wheel_radius: 0.1\ncamera_mount: {xyz: [0.4, 0, 0.5], rpy: [0, 0, 0]}\n"
         "camera_info: /dev/zero\n";
  EXPECT_NE(errorOf([&] { loadRobotDescription(dir / "robot.yaml"); }).find("not a regular file"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { loadCameraInfo(dir / "absent.yaml"); }).find("no such file"),
            std::string::npos);
  std::filesystem::remove_all(dir);
}

// Found by the robot-description fuzz target: a mesh path with control bytes
// or broken UTF-8 came back from the YAML writer as another path.
TEST(RobotDescription, NamesAndPathsArePlainUtf8) {
  const auto parse = [](const std::string& from, const std::string& to) {
    return errorOf([&] { parseRobotDescription(replaced(kRobot, from, to), "robot.yaml", "."); });
  };
  const std::string refused = "expected UTF-8 text without control characters";
  EXPECT_EQ(parse("meshes/ugv.stl", "\"meshes/u\\x07gv.stl\""), "robot.yaml: mesh: " + refused);
  EXPECT_EQ(parse("test-ugv", "\"te\\x9Bst\""), "robot.yaml: name: " + refused);
  EXPECT_EQ(parse("ugv.stl", "ugv\xff.stl"), "robot.yaml: mesh: " + refused);
  EXPECT_EQ(parse("ugv.stl", "ugv\xc0\xaf.stl"), "robot.yaml: mesh: " + refused);  // overlong '/'
  EXPECT_EQ(parse("ugv.stl", "ugv\xed\xa0\x80.stl"), "robot.yaml: mesh: " + refused);  // surrogate
  const RobotDescription robot = parseRobotDescription(
      replaced(kRobot, "test-ugv", "Fahrzeug-\xc3\xa4\xe2\x82\xac\xf0\x9f\x9a\x97"), "robot.yaml",
      ".");
  EXPECT_EQ(robot.name, "Fahrzeug-\xc3\xa4\xe2\x82\xac\xf0\x9f\x9a\x97");
}

TEST(RobotDescription, ErrorsNameTheFileAndTheKey) {
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(replaced(kRobot, "wheelbase: 1.1", "wheelbase: -1"),
                                    "robot.yaml", ".");
            }),
            "robot.yaml: kinematics.wheelbase: must be a positive number (got -1)");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(replaced(kRobot, "type: ackermann", "type: hovercraft"),
                                    "robot.yaml", ".");
            }),
            "robot.yaml: kinematics.type: expected 'ackermann' or 'skid_steer', got 'hovercraft'");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(replaced(kRobot, "xyz: [1.0, 0.0, 1.2]", "xyz: [1.0, 0.0]"),
                                    "robot.yaml", ".");
            }),
            "robot.yaml: camera_mount.xyz: expected 3 numbers, got 2");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(
                  replaced(kRobot, "max: [1.3, 0.35, 0.9]", "max: [1.3, 0.35, -1]"), "robot.yaml",
                  ".");
            }),
            "robot.yaml: body: max must exceed min on every axis");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(replaced(kRobot, "wheel_radius: 0.21\n", ""), "robot.yaml",
                                    ".");
            }),
            "robot.yaml: wheel_radius: missing");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(std::string(kRobot) + "camera_info: missing.yaml\n",
                                    "robot.yaml", "/nowhere");
            }),
            "robot.yaml: camera_info: /nowhere/missing.yaml: no such file");
  EXPECT_EQ(errorOf([] { parseRobotDescription("- a\n- b\n", "robot.yaml", "."); }),
            "robot.yaml: expected a YAML mapping at the top level");
}

// Strict YAML: a misspelt key is refused by its name (it used to be
// ignored, or reported as the right key "missing"), a key given twice is
// refused (the reader silently took the first), and nesting beyond the
// reader's limit is refused as such (it was "bad file").
TEST(RobotDescription, UnknownAndDuplicatedKeysAndDeepNestingAreRefusedByName) {
  const auto refusal = [](const std::string& yaml) {
    return errorOf([&] { parseRobotDescription(yaml, "robot.yaml", "."); });
  };
  EXPECT_EQ(refusal(replaced(kRobot, "wheel_radius:", "wheel_radiuss:")),
            "robot.yaml: wheel_radiuss: unknown key");
  EXPECT_EQ(refusal(replaced(kRobot, "wheelbase: 1.1", "wheelbase: 1.1, wheel_base: 2")),
            "robot.yaml: kinematics.wheel_base: unknown key");
  EXPECT_EQ(refusal(std::string(kRobot) + "dynamics: {speed_time_constnt: 0.3}\n"),
            "robot.yaml: dynamics.speed_time_constnt: unknown key");
  EXPECT_EQ(
      refusal(replaced(kRobot, "rpy: [0.0, 0.25, 0.0]", "rpy: [0.0, 0.25, 0.0], ypr: [1, 2, 3]")),
      "robot.yaml: camera_mount.ypr: unknown key");
  EXPECT_EQ(refusal(std::string(kRobot) + "wheel_radius: 0.5\n"),
            "robot.yaml: wheel_radius: key given twice");
  EXPECT_EQ(refusal(replaced(kRobot, "wheelbase: 1.1", "wheelbase: 1.1, wheelbase: 9")),
            "robot.yaml: kinematics.wheelbase: key given twice");
  const std::string deep = "name: " + std::string(5000, '[') + "\n";
  EXPECT_NE(refusal(deep).find("robot.yaml: nested deeper than the YAML reader's limit"),
            std::string::npos)
      << refusal(deep);
  // camera_info keeps to camera_calibration_parsers' keys.
  EXPECT_EQ(errorOf([] {
              parseCameraInfo(toCameraInfoYaml(CameraModel::fromVerticalFov(64, 48, 0.8), "c") +
                                  "image_heigth: 48\n",
                              "cam.yaml");
            }),
            "cam.yaml: image_heigth: unknown key");
  EXPECT_EQ(errorOf([] { checkYamlStructure("a: {b: 1, c: [ {d: 1, d: 2} ]}\n", "x.yaml"); }),
            "x.yaml: a.c[0].d: key given twice");
}

TEST(RobotDescription, DynamicsBlockIsOptionalAndChecked) {
  // Without the block: the documented defaults.
  const RobotDescription plain = parseRobotDescription(kRobot, "robot.yaml", ".");
  EXPECT_DOUBLE_EQ(plain.dynamics.speed_time_constant, Dynamics{}.speed_time_constant);
  EXPECT_DOUBLE_EQ(plain.dynamics.control_period, 0.02);
  // A partial block keeps the defaults of the keys it leaves out.
  const RobotDescription given = parseRobotDescription(
      std::string(kRobot) + "dynamics: {speed_time_constant: 0.5, max_steering_rate: 0.7}\n",
      "robot.yaml", ".");
  EXPECT_DOUBLE_EQ(given.dynamics.speed_time_constant, 0.5);
  EXPECT_DOUBLE_EQ(given.dynamics.max_steering_rate, 0.7);
  EXPECT_DOUBLE_EQ(given.dynamics.max_acceleration, Dynamics{}.max_acceleration);
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(std::string(kRobot) + "dynamics: {max_acceleration: 0}\n",
                                    "robot.yaml", ".");
            }),
            "robot.yaml: dynamics.max_acceleration: must be a positive number (got 0)");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(std::string(kRobot) + "dynamics: {control_period: 5}\n",
                                    "robot.yaml", ".");
            }),
            "robot.yaml: dynamics.control_period: must lie in [0.0001, 1] s");
  EXPECT_EQ(errorOf([] {
              parseRobotDescription(std::string(kRobot) + "dynamics: {speed_time_constant: -1}\n",
                                    "robot.yaml", ".");
            }),
            "robot.yaml: dynamics.speed_time_constant: must lie in [0, 60] s");
}

TEST(RobotDescription, DefaultRobotIsUsable) {
  const RobotDescription robot = defaultRobotDescription();
  EXPECT_GT(robot.height(), 0.0);
  EXPECT_EQ(checkPose(robot.robot_T_camera), PoseDefect::kNone);
  EXPECT_GT(robot.kinematics.wheelbase, 0.0);
  EXPECT_TRUE(robot.mesh.empty());
}

TEST(RobotDescription, YamlRoundTripKeepsEveryValue) {
  RobotDescription robot = defaultRobotDescription();
  robot.name = "car";
  robot.robot_T_camera =
      poseFromXyzRpy(Eigen::Vector3d(1.6, -0.1, 1.65), Eigen::Vector3d(0.01, 0.05, -0.02)) *
      bodyToOptical();
  robot.mesh = "/abs/car.stl";
  robot.dynamics = {0.45, 2.5, 0.8, 0.01};
  const RobotDescription back =
      parseRobotDescription(toRobotDescriptionYaml(robot), "round-trip", "/tmp");
  EXPECT_EQ(back.name, "car");
  EXPECT_TRUE(back.body.min().isApprox(robot.body.min(), 1e-12));
  EXPECT_TRUE(back.body.max().isApprox(robot.body.max(), 1e-12));
  EXPECT_EQ(back.kinematics.type, robot.kinematics.type);
  EXPECT_DOUBLE_EQ(back.kinematics.wheelbase, robot.kinematics.wheelbase);
  EXPECT_DOUBLE_EQ(back.kinematics.track, robot.kinematics.track);
  EXPECT_DOUBLE_EQ(back.kinematics.max_steering, robot.kinematics.max_steering);
  EXPECT_DOUBLE_EQ(back.wheel_radius, robot.wheel_radius);
  EXPECT_TRUE(back.robot_T_camera.matrix().isApprox(robot.robot_T_camera.matrix(), 1e-12));
  EXPECT_EQ(back.mesh, robot.mesh);
  EXPECT_DOUBLE_EQ(back.dynamics.speed_time_constant, 0.45);
  EXPECT_DOUBLE_EQ(back.dynamics.max_acceleration, 2.5);
  EXPECT_DOUBLE_EQ(back.dynamics.max_steering_rate, 0.8);
  EXPECT_DOUBLE_EQ(back.dynamics.control_period, 0.01);

  RobotDescription skid = robot;
  skid.kinematics = {DriveType::kSkidSteer, 0.512, 0.5708, 0.0};
  skid.mesh.clear();
  const RobotDescription skid_back =
      parseRobotDescription(toRobotDescriptionYaml(skid), "round-trip", "/tmp");
  EXPECT_EQ(skid_back.kinematics.type, DriveType::kSkidSteer);
  EXPECT_DOUBLE_EQ(skid_back.kinematics.track, 0.5708);
  EXPECT_TRUE(skid_back.mesh.empty());
}

}  // namespace
}  // namespace spir
