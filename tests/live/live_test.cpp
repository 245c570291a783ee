// The live link's pieces without a network: ROS 2 wire forms, the clock
// exchange and the robot-side link shaping.
#include "live/clock_sync.h"
#include "live/dds.h"
#include "live/messages.h"
#include "live/robot_urdf.h"
#include "live/self_description.h"
#include "live/shaper.h"

#include <spir/engine/pose.h>
#include <spir/engine/robot_file.h>

#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace spir::live {
namespace {

const Kinematics kAckermann{};

TEST(LiveMessages, TopicsAndTypesFollowRos2sNaming) {
  const Topics plain = topicsFor();
  EXPECT_EQ(plain.states, "rt/odom");
  EXPECT_EQ(plain.images, "rt/camera/image_raw/compressed");
  EXPECT_EQ(plain.commands, "rt/cmd_vel");
  EXPECT_EQ(topicsFor("/robot1").states, "rt/robot1/odom");
  EXPECT_EQ(topicsFor("fleet/robot_2").commands, "rt/fleet/robot_2/cmd_vel");
  for (const char* bad : {"2robot", "a//b", "a/", "a-b", "a b"}) {
    EXPECT_THROW(topicsFor(bad), std::invalid_argument) << bad;
  }
  EXPECT_STREQ(nav_msgs_msg_dds__Odometry__desc.m_typename, "nav_msgs::msg::dds_::Odometry_");
  EXPECT_STREQ(sensor_msgs_msg_dds__CompressedImage__desc.m_typename,
               "sensor_msgs::msg::dds_::CompressedImage_");
  EXPECT_STREQ(geometry_msgs_msg_dds__Twist__desc.m_typename, "geometry_msgs::msg::dds_::Twist_");
}

TEST(LiveMessages, TimeKeepsNanosecondsAndRefusesABadField) {
  const builtin_interfaces_msg_dds__Time_ t = toTime(1797563457.123456789);
  EXPECT_EQ(t.sec, 1797563457);
  EXPECT_NEAR(static_cast<double>(t.nanosec), 123456789.0, 300.0);  // double's resolution
  EXPECT_EQ(toTime(2.9999999999).nanosec, 0u);  // rounds up into the next second
  EXPECT_EQ(toTime(2.9999999999).sec, 3);
  EXPECT_FALSE(fromTime({1, 1'000'000'000u}));
  EXPECT_DOUBLE_EQ(*fromTime({5, 500'000'000u}), 5.5);
}

TEST(LiveMessages, OdometryCarriesTheStateAndTheSteeringAsAYawRate) {
  RobotState s;
  s.world_T_robot = planarPose(3.0, -2.0, 0.7);
  s.world_T_robot.translation().z() = 0.1;
  s.speed = 0.8;
  s.steering = 0.25;
  s.yaw_rate = 0.0;  // an Ackermann robot's yaw rate comes from its steering
  const nav_msgs_msg_dds__Odometry_ m = encodeOdometry(s, 1234.5, kAckermann);
  EXPECT_STREQ(m.header.frame_id, "odom");
  EXPECT_STREQ(m.child_frame_id, "base_link");
  EXPECT_NEAR(m.twist.twist.angular.z, 0.8 * std::tan(0.25) / kAckermann.wheelbase, 1e-12);
  const Decoded<RobotState> d = decodeOdometry(m, kAckermann);
  ASSERT_TRUE(d.value) << d.refused;
  EXPECT_NEAR(toSeconds(d.value->stamp), 1234.5, 1e-6);
  EXPECT_TRUE(d.value->world_T_robot.isApprox(s.world_T_robot, 1e-12));
  EXPECT_NEAR(d.value->speed, 0.8, 1e-12);
  EXPECT_NEAR(d.value->steering, 0.25, 1e-12);
}

// A quaternion that is not a rotation is refused by name, not drawn as the
// identity (Eigen's formula gives yaw 0 for (0, 0, 0, 0) and (2, 0, 0, 0)).
TEST(LiveMessages, AnOrientationOffUnitLengthIsRefusedNotDrawnAtYawZero) {
  RobotState s;
  s.world_T_robot = planarPose(1.0, 2.0, 1.0);
  nav_msgs_msg_dds__Odometry_ m = encodeOdometry(s, 10.0, kAckermann);
  const Decoded<RobotState> at_one = decodeOdometry(m, kAckermann);
  ASSERT_TRUE(at_one.value) << at_one.refused;
  EXPECT_NEAR(yawOf(at_one.value->world_T_robot), 1.0, 1e-12);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const auto& [x, y, z, w] : std::vector<std::array<double, 4>>{
           {0, 0, 0, 0}, {0, 0, 0, 2}, {0, 0, 0.5, 0.5}, {0, 0, nan, 1}, {0, 0, 0, 1.002}}) {
    m.pose.pose.orientation = {x, y, z, w};
    EXPECT_EQ(decodeOdometry(m, kAckermann).refused, "non_unit_quaternion")
        << x << " " << y << " " << z << " " << w;
  }
  // Within the tolerance: normalised, so the pose is an exact rotation.
  const double h = std::sin(0.5);
  const double c = std::cos(0.5);
  m.pose.pose.orientation = {0, 0, 1.0005 * h, 1.0005 * c};
  const Decoded<RobotState> near_one = decodeOdometry(m, kAckermann);
  ASSERT_TRUE(near_one.value) << near_one.refused;
  EXPECT_EQ(checkPose(near_one.value->world_T_robot), PoseDefect::kNone);
  EXPECT_NEAR(yawOf(near_one.value->world_T_robot), 1.0, 1e-12);
}

TEST(LiveMessages, WireErrorsAreRefusedByNameTheRestGoesToTheEngine) {
  nav_msgs_msg_dds__Odometry_ m = encodeOdometry(RobotState{}, 10.0, kAckermann);
  m.header.stamp.nanosec = 2'000'000'000u;
  EXPECT_EQ(decodeOdometry(m, kAckermann).refused, "bad_stamp");
  m = encodeOdometry(RobotState{}, 10.0, kAckermann);
  m.pose.pose.position.x = std::numeric_limits<double>::quiet_NaN();
  m.twist.twist.linear.x = std::numeric_limits<double>::infinity();
  const Decoded<RobotState> nan = decodeOdometry(m, kAckermann);
  ASSERT_TRUE(nan.value);  // the engine refuses and counts it (kNonFinitePose)
  EXPECT_FALSE(std::isfinite(nan.value->steering));

  std::vector<std::uint8_t> bytes{0xff, 0xd8, 1, 2, 3};
  sensor_msgs_msg_dds__CompressedImage_ image = encodeImage(10.0, bytes);
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 0.8);
  const Decoded<ImageMessage> ok = decodeImage(image, camera, Pose3::Identity());
  ASSERT_TRUE(ok.value);
  EXPECT_EQ(ok.value->jpeg, bytes);
  EXPECT_FALSE(ok.value->world_T_robot);  // looked up in the states at its stamp
  char png[] = "png";
  image.format = png;
  EXPECT_EQ(decodeImage(image, camera, Pose3::Identity()).refused, "unsupported_format_png");
  char ros_jpeg[] = "bgr8; jpeg compressed bgr8";
  image.format = ros_jpeg;
  EXPECT_TRUE(decodeImage(image, camera, Pose3::Identity()).value);
  image.format = nullptr;
  EXPECT_EQ(decodeImage(image, camera, Pose3::Identity()).refused, "unsupported_format");
  image.format = ros_jpeg;
  image.data._length = static_cast<std::uint32_t>(kMaxImageBytes + 1);  // not read
  EXPECT_EQ(decodeImage(image, camera, Pose3::Identity()).refused, "too_large");
}

TEST(LiveMessages, TwistIsCmdVelAndAStandstillKeepsTheSteering) {
  const geometry_msgs_msg_dds__Twist_ m = encodeTwist({0.9, -0.3}, kAckermann);
  EXPECT_DOUBLE_EQ(m.linear.x, 0.9);
  EXPECT_NEAR(m.angular.z, 0.9 * std::tan(-0.3) / kAckermann.wheelbase, 1e-12);
  const Decoded<DriveInputs> back = decodeTwist(m, kAckermann, 0.0);
  ASSERT_TRUE(back.value);
  EXPECT_NEAR(back.value->steering, -0.3, 1e-12);
  EXPECT_DOUBLE_EQ(
      decodeTwist(encodeTwist({0.0, 0.4}, kAckermann), kAckermann, 0.2).value->steering, 0.2);
  Kinematics skid;
  skid.type = DriveType::kSkidSteer;
  EXPECT_DOUBLE_EQ(decodeTwist(encodeTwist({0.0, 0.4}, skid), skid, 0.0).value->steering, 0.4);
  geometry_msgs_msg_dds__Twist_ bad = m;
  bad.angular.z = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(decodeTwist(bad, kAckermann, 0.0).refused, "non_finite");
}

TEST(LiveMessages, TopicsRemapLikeRosAndCameraInfoSitsBesideTheImage) {
  const Topics plain = topicsFor();
  EXPECT_EQ(plain.camera_info, "rt/camera/camera_info");
  EXPECT_EQ(plain.tf_static, "rt/tf_static");
  EXPECT_EQ(plain.robot_description, "rt/robot_description");
  // A namespace takes the relative names, not the absolute /tf_static.
  const Topics ns = topicsFor("robot1");
  EXPECT_EQ(ns.camera_info, "rt/robot1/camera/camera_info");
  EXPECT_EQ(ns.tf_static, "rt/tf_static");
  EXPECT_EQ(ns.robot_description, "rt/robot1/robot_description");
  TopicRemap remap;
  addTopicRemap("odom:=/wheel/odom", remap);
  addTopicRemap("image:=front/color/image_raw/compressed", remap);
  addTopicRemap("/cmd_vel:=diff_drive_controller/cmd_vel", remap);
  const Topics t = topicsFor("robot1", remap);
  EXPECT_EQ(t.states, "rt/wheel/odom");  // absolute: no namespace
  EXPECT_EQ(t.images, "rt/robot1/front/color/image_raw/compressed");
  EXPECT_EQ(t.camera_info, "rt/robot1/front/color/camera_info");  // image_transport's sibling
  EXPECT_EQ(t.commands, "rt/robot1/diff_drive_controller/cmd_vel");
  addTopicRemap("camera_info:=/calib/info", remap);
  EXPECT_EQ(topicsFor("", remap).camera_info, "rt/calib/info");
  for (const char* bad : {"odom", "odometry:=/x", "odom:=", "odom:=a//b", "odom:=2x", "odom:=a b",
                          "odom:=\xEF\xBB\xBFodom", "odom:=x\r"}) {
    TopicRemap r;
    EXPECT_THROW(addTopicRemap(bad, r), std::invalid_argument) << bad;
  }
}

TEST(LiveMessages, ImageFormatsAreReadAsImageTransportWritesThem) {
  const std::uint8_t jpeg[] = {0xFF, 0xD8, 0xFF, 0xE0, 0, 0x10};
  const std::uint8_t png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0};
  const std::uint8_t junk[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  for (const char* f : {"jpeg", "JPEG", "bgr8; jpeg compressed bgr8", "rgb8; jpeg compressed bgr8",
                        "mono8; jpeg compressed mono8"}) {
    EXPECT_EQ(imageCompression(f, junk, sizeof junk), "jpeg") << f;  // the format says it
  }
  for (const char* f : {"png", "bgr8; png compressed bgr8", "rgba8; png compressed rgba8"}) {
    EXPECT_EQ(imageCompression(f, jpeg, sizeof jpeg), "unsupported_format_png") << f;
  }
  for (const char* f :
       {"16UC1; compressedDepth png", "theora", "h264", "\xEF\xBB\xBFjpeg", "<script>jpeg"}) {
    EXPECT_EQ(imageCompression(f, jpeg, sizeof jpeg), "unsupported_format") << f;
  }
  // An empty format: by the content, as image_transport's cv::imdecode does.
  EXPECT_EQ(imageCompression("", jpeg, sizeof jpeg), "jpeg");
  EXPECT_EQ(imageCompression(nullptr, jpeg, sizeof jpeg), "jpeg");
  EXPECT_EQ(imageCompression("", png, sizeof png), "unsupported_format_png");
  EXPECT_EQ(imageCompression("", junk, sizeof junk), "unsupported_format");
  EXPECT_EQ(imageCompression("", nullptr, 0), "unsupported_format");
  EXPECT_EQ(imageCompression("", jpeg, 2), "unsupported_format");  // too short to tell
}

TEST(LiveMessages, CameraInfoGivesTheRawImagesIntrinsicsForEachLensModel) {
  const CameraModel cameras[] = {
      CameraModel(640, 480, 500.0, 505.0, 321.0, 239.5,
                  Distortion::plumbBob(-0.1, 0.02, 0.001, -0.002, 0.003)),
      CameraModel(1280, 720, 700.0, 700.0, 640.0, 360.0,
                  Distortion::rationalPolynomial(0.1, -0.2, 0.0, 0.001, 0.02, 0.3, -0.1, 0.05)),
      CameraModel(800, 800, 300.0, 300.0, 400.0, 400.0,
                  Distortion::equidistant(0.05, -0.01, 0.002, 0.0)),
      CameraModel(320, 240, 200.0, 200.0, 160.0, 120.0)};
  for (const CameraModel& c : cameras) {
    std::vector<double> d;
    const sensor_msgs_msg_dds__CameraInfo_ m = encodeCameraInfo(5.0, c, "cam", d);
    const Decoded<CameraModel> back = decodeCameraInfo(m);
    ASSERT_TRUE(back.value) << back.refused;
    EXPECT_EQ(*back.value, c) << toString(c.distortion().model);
  }
  std::vector<double> d;
  const CameraModel c = cameras[0];
  const auto refused = [&](auto edit) {
    sensor_msgs_msg_dds__CameraInfo_ m = encodeCameraInfo(5.0, c, "cam", d);
    edit(m);
    return decodeCameraInfo(m).refused;
  };
  EXPECT_EQ(refused([](auto& m) { m.k[1] = 0.5; }), "bad_camera_info");  // skew
  EXPECT_EQ(refused([](auto& m) { m.k[0] = 0.0; }), "bad_camera_info");
  EXPECT_EQ(refused([](auto& m) { m.k[2] = std::numeric_limits<double>::quiet_NaN(); }),
            "bad_camera_info");
  EXPECT_EQ(refused([](auto& m) { m.k[0] = 1e-30; }), "bad_camera_info");
  EXPECT_EQ(refused([](auto& m) { m.width = 0; }), "bad_camera_info");
  EXPECT_EQ(refused([](auto& m) { m.height = 4'000'000'000u; }), "bad_camera_info");
  char fisheye[] = "fisheye";
  EXPECT_EQ(refused([&](auto& m) { m.distortion_model = fisheye; }),
            "unsupported_distortion_model");
  char equidistant[] = "equidistant";  // takes 4 coefficients, given 5
  EXPECT_EQ(refused([&](auto& m) { m.distortion_model = equidistant; }), "bad_camera_info");
  EXPECT_EQ(refused([](auto& m) { m.d._buffer = nullptr; }), "bad_camera_info");
  EXPECT_EQ(refused([](auto& m) { m.d._length = 1u << 30; }), "bad_camera_info");  // not read
  EXPECT_EQ(refused([](auto& m) { m.binning_x = 2; }), "unsupported_binning_or_roi");
  EXPECT_EQ(refused([](auto& m) {
              m.roi.width = 100;
              m.roi.height = 100;
            }),
            "unsupported_binning_or_roi");
  // A full-image ROI and binning 1 are the whole image.
  EXPECT_EQ(refused([](auto& m) {
              m.binning_x = m.binning_y = 1;
              m.roi.width = m.width;
              m.roi.height = m.height;
            }),
            "");
  // No model and no coefficients: no distortion.
  char none[] = "";
  EXPECT_EQ(refused([&](auto& m) {
              m.distortion_model = none;
              m.d._length = 0;
            }),
            "");
}

TEST(LiveMessages, TheStaticTransformChainGivesTheCameraMountInTheOpticalFrame) {
  // base_link -> camera_link (0.3 m ahead, 1.2 m up, pitched 0.1 rad down)
  // -> camera_optical_frame (REP 103: z forward, x right, y down).
  const Pose3 link =
      Pose3(Eigen::Translation3d(0.3, 0.0, 1.2) * Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()));
  Pose3 optical = Pose3::Identity();
  optical.linear() << 0, 0, 1, -1, 0, 0, 0, -1,
      0;  // columns: x right, y down, z forward in the link
  const char* const base = "base_link";
  const char* const cam = "camera_link";
  const char* const opt = "camera_optical_frame";
  geometry_msgs_msg_dds__TransformStamped_ t[2] = {encodeTransform(base, cam, link),
                                                   encodeTransform(cam, opt, optical)};
  tf2_msgs_msg_dds__TFMessage_ m{};
  m.transforms._buffer = t;
  m.transforms._length = m.transforms._maximum = 2;
  TransformTree tree;
  EXPECT_EQ(tree.add(m), 0);
  const std::optional<Pose3> mount = tree.lookup(base, opt);
  ASSERT_TRUE(mount);
  EXPECT_TRUE(mount->isApprox(link * optical, 1e-12));
  // The camera's z looks forward and a little down; its y points down.
  EXPECT_GT(mount->linear().col(2).x(), 0.99);
  EXPECT_LT(mount->linear().col(2).z(), -0.09);
  EXPECT_LT(mount->linear().col(1).z(), -0.99);
  EXPECT_TRUE(tree.lookup(opt, base)->isApprox(mount->inverse(), 1e-12));
  EXPECT_FALSE(tree.lookup(base, "elsewhere"));
  // A frame its own parent, an unnamed frame, a NaN, a zero rotation: refused.
  const char* const empty = "";
  geometry_msgs_msg_dds__TransformStamped_ bad[4] = {
      encodeTransform(cam, cam, link), encodeTransform(empty, cam, link),
      encodeTransform(base, "x", link), encodeTransform(base, "y", link)};
  bad[2].transform.translation.x = std::numeric_limits<double>::quiet_NaN();
  bad[3].transform.rotation = {0, 0, 0, 0};
  tf2_msgs_msg_dds__TFMessage_ b{};
  b.transforms._buffer = bad;
  b.transforms._length = b.transforms._maximum = 4;
  EXPECT_EQ(tree.add(b), 4);
  EXPECT_TRUE(tree.lookup(base, opt)->isApprox(link * optical, 1e-12));
  // A cycle (the camera made the base's parent) connects nothing.
  geometry_msgs_msg_dds__TransformStamped_ loop = encodeTransform(opt, base, Pose3::Identity());
  tf2_msgs_msg_dds__TFMessage_ l{};
  l.transforms._buffer = &loop;
  l.transforms._length = l.transforms._maximum = 1;
  EXPECT_EQ(tree.add(l), 0);
  EXPECT_FALSE(tree.lookup(base, opt));
  // A flood of new frame names is bounded; known frames still update.
  std::vector<std::string> names;
  for (std::size_t i = 0; i < TransformTree::kMaxFrames + 10; ++i) {
    char name[24];
    std::snprintf(name, sizeof name, "f%zu", i);
    names.emplace_back(name);
  }
  std::vector<geometry_msgs_msg_dds__TransformStamped_> flood;
  for (const std::string& n : names) flood.push_back(encodeTransform(base, n.c_str(), link));
  flood.push_back(encodeTransform(opt, base, Pose3::Identity()));
  tf2_msgs_msg_dds__TFMessage_ f{};
  f.transforms._buffer = flood.data();
  f.transforms._length = f.transforms._maximum = static_cast<std::uint32_t>(flood.size());
  const std::size_t room = TransformTree::kMaxFrames - tree.size();
  EXPECT_EQ(tree.add(f), static_cast<int>(names.size() - room));  // the update is taken
  EXPECT_EQ(tree.size(), TransformTree::kMaxFrames);
}

TEST(LiveMessages, TwistStampedCarriesTheSameCommandWithItsStamp) {
  const geometry_msgs_msg_dds__TwistStamped_ m = encodeTwistStamped({0.9, -0.3}, kAckermann, 42.25);
  const geometry_msgs_msg_dds__Twist_ plain = encodeTwist({0.9, -0.3}, kAckermann);
  EXPECT_EQ(m.twist.linear.x, plain.linear.x);
  EXPECT_EQ(m.twist.angular.z, plain.angular.z);
  EXPECT_DOUBLE_EQ(*fromTime(m.header.stamp), 42.25);
  EXPECT_STREQ(m.header.frame_id, "base_link");
  EXPECT_STREQ(geometry_msgs_msg_dds__TwistStamped__desc.m_typename,
               "geometry_msgs::msg::dds_::TwistStamped_");
  EXPECT_STREQ(tf2_msgs_msg_dds__TFMessage__desc.m_typename, "tf2_msgs::msg::dds_::TFMessage_");
  EXPECT_STREQ(sensor_msgs_msg_dds__CameraInfo__desc.m_typename,
               "sensor_msgs::msg::dds_::CameraInfo_");
  EXPECT_STREQ(std_msgs_msg_dds__String__desc.m_typename, "std_msgs::msg::dds_::String_");
}

TEST(ClockPolicy, SyncedClocksAreCheckedByTheLowerEnvelopeOfTheDelays) {
  EXPECT_EQ(clockPolicyNamed("auto"), ClockPolicy::kAuto);
  EXPECT_EQ(clockPolicyNamed("synced"), ClockPolicy::kSynced);
  EXPECT_EQ(clockPolicyNamed("probe"), ClockPolicy::kProbe);
  EXPECT_THROW(clockPolicyNamed("ntp"), std::invalid_argument);
  // The wall clock minus the steady clock: a stamp taken now lands at now.
  const double wall =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const ClockOffset synced = wallClockOffset();
  EXPECT_NEAR(toSeconds(synced.toStation(robotTime(wall))), toSeconds(StationClock::now()), 0.01);

  DelayEnvelope env(10.0);
  EXPECT_FALSE(env.lowest());
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> queueing(0.0, 0.2);
  for (int i = 0; i < 500; ++i) {  // 0.5 s link plus queueing, stamps 20 ms apart
    const double stamp = 0.02 * i;
    env.add(stamp + 0.5 + queueing(rng), stamp);
  }
  EXPECT_NEAR(*env.lowest(), 0.5, 0.01);  // the least-queued sample
  EXPECT_EQ(clockWarning(env.lowest(), 3.0), "");
  // A robot clock 0.3 s ahead: stamps arrive before they were made.
  DelayEnvelope ahead;
  for (int i = 0; i < 100; ++i) ahead.add(0.02 * i + 0.01, 0.02 * i + 0.3);
  EXPECT_NEAR(*ahead.lowest(), -0.29, 1e-9);
  EXPECT_NE(clockWarning(ahead.lowest(), 3.0).find("ahead"), std::string::npos);
  // A robot clock 5 s behind (or a link that slow): flagged.
  EXPECT_NE(clockWarning(5.0, 3.0).find("behind"), std::string::npos);
  // The window forgets: a low sample 11 s ago no longer counts.
  DelayEnvelope window(10.0);
  window.add(0.0, 0.0);
  window.add(11.0, 10.0);
  EXPECT_DOUBLE_EQ(*window.lowest(), 1.0);
  window.add(12.0, std::numeric_limits<double>::quiet_NaN());  // ignored
  EXPECT_EQ(window.samples(), 2u);
}

// A URDF of spir_robot's own drawn model reads back as the same robot.
TEST(SelfDescription, TheRobotsOwnUrdfReadsBackAsTheSameRobot) {
  const RobotDescription robot = defaultRobotDescription();
  for (DriveType drive : {DriveType::kAckermann, DriveType::kSkidSteer}) {
    const std::string urdf = urdfFor(robotModelFor(robot), drive);
    const RobotFromUrdf back = robotFromUrdfText(urdf, "test", {}, robot);
    EXPECT_EQ(back.description.kinematics.type, drive);
    EXPECT_NEAR(back.description.kinematics.wheelbase, robot.kinematics.wheelbase, 1e-9);
    EXPECT_NEAR(back.description.kinematics.track, robot.kinematics.track, 1e-9);
    EXPECT_NEAR(back.description.wheel_radius, robot.wheel_radius, 1e-9);
    EXPECT_TRUE(back.description.body.isApprox(robotModelFor(robot).bounds(), 1e-6));
    EXPECT_EQ(back.model.parts.size(), robotModelFor(robot).parts.size());
  }
  EXPECT_THROW(robotFromUrdfText("<robot name='x'><link name='a'/>", "t", {}, robot), MeshError);
  EXPECT_THROW(robotFromUrdfText(std::string(20u << 20, ' '), "t", {}, robot), MeshError);
  EXPECT_THROW(robotFromUrdfText("<robot name='\xC3'/>", "t", {}, robot), MeshError);  // not UTF-8
}

sensor_msgs_msg_dds__CameraInfo_ cameraInfo(const CameraModel& c, std::vector<double>& d,
                                            const std::string& frame) {
  return encodeCameraInfo(1.0, c, frame.c_str(), d);
}

TEST(SelfDescription, SaysWhatItWaitsForUntilModelIntrinsicsAndMountHaveArrived) {
  SelfDescriptionFiles files;
  files.base = defaultRobotDescription();
  SelfDescription self(files);
  EXPECT_FALSE(self.complete());
  EXPECT_EQ(self.waitingFor().size(), 3u);

  const std::string frame = "front_camera_optical";
  const CameraModel camera(640, 480, 400, 400, 320, 240);
  std::vector<double> d;
  EXPECT_EQ(self.onCameraInfo(cameraInfo(camera, d, frame)), "");
  EXPECT_EQ(self.waitingFor().size(), 2u);  // the mount and the model
  EXPECT_NE(self.waitingFor()[0].find("base_link -> front_camera_optical"), std::string::npos);

  std_msgs_msg_dds__String_ bad{};
  char broken[] = "<robot name='r'><link name='a'>";
  bad.data = broken;
  EXPECT_EQ(self.onRobotDescription(bad), "bad_urdf");
  EXPECT_NE(self.waitingFor().back().find("/robot_description: "), std::string::npos);
  const std::string urdf = urdfFor(robotModelFor(files.base), DriveType::kSkidSteer);
  std_msgs_msg_dds__String_ good{};
  good.data = const_cast<char*>(urdf.c_str());
  EXPECT_EQ(self.onRobotDescription(good), "");

  const Pose3 mount(Eigen::Translation3d(0.5, 0.0, 1.0));
  geometry_msgs_msg_dds__TransformStamped_ t = encodeTransform("base_link", frame.c_str(), mount);
  tf2_msgs_msg_dds__TFMessage_ tf{};
  tf.transforms._buffer = &t;
  tf.transforms._length = tf.transforms._maximum = 1;
  EXPECT_EQ(self.onTransforms(tf), "");
  ASSERT_TRUE(self.complete()) << self.waitingFor().size();
  EXPECT_TRUE(self.robotTCamera().isApprox(mount));
  EXPECT_EQ(self.description().kinematics.type, DriveType::kSkidSteer);
  EXPECT_TRUE(self.takeModel());
  EXPECT_FALSE(self.takeModel());  // built once

  // A new camera_info takes effect; a new /robot_description is counted, not applied.
  const CameraModel wider(640, 480, 300, 300, 320, 240);
  EXPECT_EQ(self.onCameraInfo(cameraInfo(wider, d, frame)), "");
  EXPECT_EQ(self.camera(), wider);
  EXPECT_EQ(self.onRobotDescription(good), "");
  const nlohmann::json j = self.summary();
  EXPECT_EQ(j["camera_info"]["changes"], 1);
  EXPECT_EQ(j["robot_description"]["ignored"], 1);
  EXPECT_EQ(j["refused"]["bad_urdf"], 1);
  // Over the budget: refused unread.
  std::string huge(kMaxUrdfBytes + 1, 'x');
  std_msgs_msg_dds__String_ big{};
  big.data = huge.data();
  EXPECT_EQ(self.onRobotDescription(big), "urdf_too_large");
}

TEST(SelfDescription, FilesOnTheCommandLineWinOverTopics) {
  SelfDescriptionFiles files;
  files.base = defaultRobotDescription();
  files.robot = defaultRobotDescription();
  files.robot->camera = CameraModel(640, 480, 500, 500, 320, 240);  // the YAML's camera
  files.robot->robot_T_camera = Pose3(Eigen::Translation3d(0.2, 0.0, 1.5));
  files.robot_gives_camera = true;
  files.camera = CameraModel(320, 240, 100, 100, 160, 120);  // --camera-info: wins
  SelfDescription self(files);
  ASSERT_TRUE(self.complete());  // no topic needed
  std::vector<double> d;
  EXPECT_EQ(self.onCameraInfo(cameraInfo(CameraModel(640, 480, 400, 400, 320, 240), d, "c")), "");
  EXPECT_EQ(self.camera(), *files.camera);
  EXPECT_TRUE(self.robotTCamera().isApprox(files.robot->robot_T_camera));
  // Without --camera-info, the YAML's camera wins over the topic's too.
  files.camera.reset();
  SelfDescription yaml(files);
  EXPECT_EQ(yaml.onCameraInfo(cameraInfo(CameraModel(640, 480, 400, 400, 320, 240), d, "c")), "");
  EXPECT_EQ(yaml.camera(), *files.robot->camera);
  // A URDF or mesh file gives no camera: the topic's is taken.
  files.robot_gives_camera = false;
  files.robot->camera.reset();
  SelfDescription urdf(files);
  EXPECT_FALSE(urdf.complete());
  const CameraModel topic(640, 480, 400, 400, 320, 240);
  EXPECT_EQ(urdf.onCameraInfo(cameraInfo(topic, d, "c")), "");
  EXPECT_EQ(urdf.camera(), topic);
}

TEST(ClockSync, TheLeastDelayedExchangeGivesTheOffset) {
  // Robot clock = station + 1000 s; 0.5 s each way plus queueing up to 0.3 s.
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> queue(0.0, 0.3);
  ClockSync sync(16);
  EXPECT_FALSE(sync.offset());
  for (int i = 0; i < 40; ++i) {
    const double t1 = 10.0 + 0.2 * i;
    const double t2 = t1 + 0.5 + queue(rng) + 1000.0;
    const double t3 = t2 + 0.001;
    const double t4 = t3 - 1000.0 + 0.5 + queue(rng);
    EXPECT_TRUE(sync.add(7, t1, t2, t3, t4));
  }
  ASSERT_TRUE(sync.offset());
  // The error is at most half the best sample's queueing.
  EXPECT_NEAR(sync.offset()->robotMinusStation().count(), 1000.0, sync.best()->delay / 2 - 0.5);
  EXPECT_LT(sync.best()->delay, 1.0 + 0.15);
}

TEST(ClockSync, AnAsymmetricLinkBiasesByHalfTheDifferenceANewRobotStartsAfresh) {
  ClockSync sync;
  // Downlink 0.5 s, uplink 0.1 s: the estimate is off by (0.1 - 0.5) / 2.
  ASSERT_TRUE(sync.add(1, 0.0, 0.5 + 50.0, 0.5 + 50.0, 0.6));
  EXPECT_NEAR(sync.offset()->robotMinusStation().count(), 50.0 + 0.2, 1e-9);
  ASSERT_TRUE(sync.add(2, 1.0, 1.5 - 20.0, 1.5 - 20.0, 2.0));  // another robot, another clock
  EXPECT_NEAR(sync.offset()->robotMinusStation().count(), -20.0, 1e-9);
  EXPECT_EQ(sync.sessions(), 2u);
  EXPECT_FALSE(sync.add(2, 5.0, 4.0, 3.0, 6.0));  // replied before it was asked
  EXPECT_FALSE(sync.add(2, 5.0, 1.0, 1.0, 4.0));  // arrived before it was sent
  EXPECT_FALSE(sync.add(2, std::numeric_limits<double>::quiet_NaN(), 1.0, 1.0, 4.0));
  EXPECT_EQ(sync.refused(), 3u);
  EXPECT_NEAR(sync.offset()->robotMinusStation().count(), -20.0, 1e-9);
}

TEST(Shaper, StatesTakeThePapersDelayAndRate) {
  Uplink up(linkPreset("paper-spir"), 1);
  std::vector<double> sent;
  std::vector<double> arrived;
  double now = 0.0;
  for (int i = 1; i <= 500; ++i) {
    now = 0.02 * i;
    up.offerState(now, 700, [&, at = now] {
      sent.push_back(at);
      arrived.push_back(now);
    });
    up.run(now);
  }
  ASSERT_GT(arrived.size(), 400u);
  for (std::size_t i = 0; i < arrived.size(); ++i) {
    EXPECT_NEAR(arrived[i] - sent[i], 0.5, 0.02 + 1e-9) << i;
  }
}

TEST(Shaper, ASaturatedImageLinkDeliversTheNewestImageNotAQueue) {
  LinkSettings link = linkPreset("paper-spir");
  link.images.interval = Seconds(0.1);  // the camera's rate
  link.images.bit_rate = 320e3;         // 40 kB take 1 s
  Uplink up(link, 1);
  std::vector<double> age;
  double now = 0.0;
  for (int k = 0; k <= 2000; ++k) {  // 20 s in 10 ms steps
    now = 0.01 * k;
    if (up.wantsImage(now)) up.offerImage(now, 40'000, [&, at = now] { age.push_back(now - at); });
    up.run(now);
  }
  const ShaperStats& s = up.stats();
  EXPECT_NEAR(static_cast<double>(age.size()), 18.0, 1.0);  // (20 s - 1.9 s) at 1 s each
  EXPECT_GT(s.images_superseded, 150u);
  for (double a : age) {
    // Waiting at most one transmission, then sent (1 s) and delayed (1.9 s).
    EXPECT_LE(a, 1.0 + 1.0 + 1.9 + 0.02);
    EXPECT_GE(a, 1.0 + 1.9 - 1e-9);
  }
}

TEST(Shaper, TheDownlinkHoldsCommandsForTheCommandDelay) {
  Downlink down(0.5);
  std::vector<double> acted;
  down.received(1.0, [&](double at) { acted.push_back(at); });
  down.received(1.2, [&](double at) { acted.push_back(at); });
  down.run(1.49);
  EXPECT_TRUE(acted.empty());
  down.run(2.0);
  ASSERT_EQ(acted.size(), 2u);
  EXPECT_DOUBLE_EQ(acted[0], 1.5);
  EXPECT_DOUBLE_EQ(acted[1], 1.7);
}

// --security DIR: the identity folder is checked before DDS sees it, and
// every refusal names the option, the file and what is wrong with it.
TEST(LiveSecurity, AnIdentityFolderIsCheckedFileByFileAndRefusedByName) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("spir_security_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto refusal = [&] {
    try {
      securityFiles(dir);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(refusal().find("--security " + dir.string() + ": no identity_ca.pem"),
            std::string::npos);
  for (const char* name : {"identity_ca.pem", "identity.pem", "identity_key.pem",
                           "permissions_ca.pem", "governance.p7s"}) {
    std::ofstream(dir / name) << "pem\n";
  }
  EXPECT_NE(refusal().find("no permissions.p7s (make the folder with scripts/live-keys)"),
            std::string::npos);
  fs::create_directory(dir / "permissions.p7s");
  EXPECT_NE(refusal().find("permissions.p7s is not a regular file"), std::string::npos);
  fs::remove(dir / "permissions.p7s");
  {
    std::ofstream big(dir / "permissions.p7s");
    big << std::string((1u << 20) + 1, 'x');
  }
  EXPECT_NE(refusal().find("permissions.p7s is larger than 1 MiB"), std::string::npos);
  std::ofstream(dir / "permissions.p7s", std::ios::trunc) << "p7s\n";
  // Complete: the properties name Cyclone's three plugins and every file as
  // a file: URI; crl.pem only once it is there.
  const SecurityFiles files = securityFiles(dir);
  auto properties = securityProperties(files);
  const auto value = [&](const std::string& key) {
    for (const auto& [k, v] : properties) {
      if (k == key) return v;
    }
    return std::string();
  };
  EXPECT_EQ(value("dds.sec.auth.library.init"), "init_authentication");
  EXPECT_EQ(value("dds.sec.access.library.init"), "init_access_control");
  EXPECT_EQ(value("dds.sec.crypto.library.init"), "init_crypto");
  EXPECT_EQ(value("dds.sec.access.permissions"), "file:" + (dir / "permissions.p7s").string());
  EXPECT_EQ(value("org.eclipse.cyclonedds.sec.auth.crl"), "");
  std::ofstream(dir / "crl.pem") << "crl\n";
  properties = securityProperties(securityFiles(dir));
  EXPECT_EQ(value("org.eclipse.cyclonedds.sec.auth.crl"), "file:" + (dir / "crl.pem").string());
  try {
    securityFiles(dir / "missing");
    ADD_FAILURE() << "a missing folder was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("missing: not a folder"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace spir::live
