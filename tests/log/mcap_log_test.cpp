// A session as MCAP: the directory format converts to it and back with every
// value kept, what other tools see of it (its ROS 2 messages alone) is the
// same session, and a ROS 2 recording that lacks a part says what is missing.
#include <spir/engine/jpeg.h>
#include <spir/engine/kinematics.h>
#include <spir/engine/robot_description.h>
#include <spir/log/mcap_log.h>
#include <spir/log/ros2.h>
#include <spir/log/ros2_robot.h>

#include "test_support.h"

#include <gtest/gtest.h>

namespace spir {
namespace {

namespace fs = std::filesystem;

fs::path fresh(const std::string& name) {
  const fs::path path = test::scratchPath("spir_mcap_log_" + name);
  fs::remove_all(path);
  return path;
}

// Six poses, three images and three commands with known values.
Log writeDirectory(const std::string& name) {
  const fs::path dir = fresh(name);
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 0.8);
  LogWriter log(dir, defaultRobotDescription(), camera, "unit test", true, Seconds(0.25));
  for (int i = 0; i < 6; ++i) {
    RobotState s;
    s.stamp = robotTime(1.0 + 0.1 * i);
    s.world_T_robot = poseFromXyzRpy({1.0 + i, -2.0, 0.05}, {0.01, -0.02, 0.3 * i});
    s.speed = 1.0 - 0.3 * i;
    s.steering = 0.1 * i;
    s.yaw_rate = -0.2 * i;
    log.addPose(s);
    if (i % 2 == 0)
      log.addImage(s.stamp, encodeJpeg(test::testCard(64, 48, i + 1), 80), s.world_T_robot);
    if (i % 2 == 1) log.addCommand({stationTime(1.0 + 0.1 * i), 0.5 * i, -0.1 * i});
  }
  log.setCentreLine({{0, 0}, {10, 0}, {10, 10}});
  log.close();
  return readLog(dir);
}

void expectSameSession(const Log& a, const Log& b, bool steering_too) {
  ASSERT_EQ(a.poses.size(), b.poses.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    EXPECT_NEAR(toSeconds(a.poses[i].stamp), toSeconds(b.poses[i].stamp), 1e-9);
    EXPECT_TRUE(a.poses[i].world_T_robot.isApprox(b.poses[i].world_T_robot, 1e-9)) << i;
    EXPECT_NEAR(a.poses[i].speed, b.poses[i].speed, 1e-12);
    if (steering_too) {
      EXPECT_NEAR(a.poses[i].yaw_rate, b.poses[i].yaw_rate, 1e-12);
      EXPECT_NEAR(a.poses[i].steering, b.poses[i].steering, 1e-12);
    }
  }
  ASSERT_EQ(a.images.size(), b.images.size());
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    EXPECT_NEAR(toSeconds(a.images[i].stamp), toSeconds(b.images[i].stamp), 1e-9);
    EXPECT_EQ(readImageBytes(a.images[i]), readImageBytes(b.images[i])) << i;
  }
  EXPECT_EQ(a.camera.fx(), b.camera.fx());
  EXPECT_EQ(a.camera.width(), b.camera.width());
  EXPECT_TRUE(a.robot.robot_T_camera.isApprox(b.robot.robot_T_camera, 1e-12));
  EXPECT_EQ(a.robot.kinematics.wheelbase, b.robot.kinematics.wheelbase);
}

TEST(McapLog, ADirectoryLogConvertsToMcapAndBackWithEveryValue) {
  const Log original = writeDirectory("convert");
  for (mcap::Compression c :
       {mcap::Compression::kNone, mcap::Compression::kLz4, mcap::Compression::kZstd}) {
    const fs::path file =
        fresh(std::string("convert_") + std::string(mcap::compressionName(c)) + ".mcap");
    McapLogOptions options;
    options.compression = c;
    writeMcapLog(original, file, options);
    const Log mcap = readLog(file);  // readLog takes either format
    expectSameSession(original, mcap, true);
    EXPECT_EQ(mcap.source, "unit test");
    ASSERT_TRUE(mcap.command_delay);
    EXPECT_EQ(mcap.command_delay->count(), 0.25);
    ASSERT_EQ(mcap.commands.size(), 3u);
    EXPECT_EQ(mcap.commands[2].steering, original.commands[2].steering);
    EXPECT_EQ(mcap.centre_line.size(), 3u);
    for (std::size_t i = 0; i < mcap.images.size(); ++i) {
      EXPECT_TRUE(mcap.images[i].world_T_robot.isApprox(original.images[i].world_T_robot, 1e-9));
      EXPECT_EQ(mcap.images[i].id, original.images[i].id);
    }
    const fs::path back = fresh(std::string("back_") + std::string(mcap::compressionName(c)));
    writeDirectoryLog(mcap, back);
    expectSameSession(original, readLog(back), true);
  }
}

// What Foxglove, Lichtblick or a ROS 2 node sees of a spir session is the
// same session: its poses, images, camera and mount from the ROS 2 messages.
TEST(McapLog, ItsRosMessagesAloneGiveTheSameSession) {
  const Log original = writeDirectory("ros_only");
  const fs::path file = fresh("ros_only.mcap");
  writeMcapLog(original, file);
  McapReadOptions options;
  options.ros_messages_only = true;
  options.robot = original.robot;  // the session has no URDF: the user's --robot
  options.robot->camera.reset();   // so that intrinsics and mount are the messages'
  const Log ros = readMcapLog(file, options);
  EXPECT_TRUE(ros.refused.empty());
  expectSameSession(original, ros, false);
  // Odometry's twist is the turn rate the steering makes, and back.
  const Kinematics& k = original.robot.kinematics;
  for (std::size_t i = 0; i < ros.poses.size(); ++i) {
    EXPECT_NEAR(ros.poses[i].yaw_rate, turnRate(k, inputsOf(k, original.poses[i])), 1e-12);
    if (std::abs(original.poses[i].speed) > 0.05) {
      EXPECT_NEAR(ros.poses[i].steering, original.poses[i].steering, 1e-9) << i;
    }
  }
  // Images at the pose stamps: the interpolated capture pose is the pose.
  for (std::size_t i = 0; i < ros.images.size(); ++i) {
    EXPECT_TRUE(ros.images[i].world_T_robot.isApprox(original.images[i].world_T_robot, 1e-9));
  }
  ASSERT_EQ(ros.commands.size(), 3u);
  EXPECT_NEAR(ros.commands[1].steering, original.commands[1].steering, 1e-9);
}

// A ROS 2 recording put together message by message, as rosbag2 would have
// it, missing one part at a time.
class RosRecording {
 public:
  explicit RosRecording(const std::string& name) : file_(fresh(name + ".mcap")) {}
  bool camera_info = true, tf_static = true, description = true, images = true;
  std::string image_format = "jpeg";
  std::string odometry_schema = ros2::definition(ros2::kOdometry);

  fs::path write() {
    mcap::WriterOptions o;
    o.profile = "ros2";
    mcap::Writer w(file_, o);
    const auto channel = [&](const std::string& topic, std::string_view type) {
      const std::string text = type == ros2::kOdometry ? odometry_schema : ros2::definition(type);
      const auto schema = w.addSchema(std::string(type), "ros2msg", text);
      return w.addChannel(schema, topic, "cdr",
                          {{"offered_qos_profiles", ros2::offeredQosYaml(true, false, 10)}});
    };
    const auto odom = channel("/odom", ros2::kOdometry);
    const auto image = channel("/front/image/compressed", ros2::kCompressedImage);
    const auto info = channel("/front/camera_info", ros2::kCameraInfo);
    const auto tf = channel("/tf_static", ros2::kTfMessage);
    const auto urdf = channel("/robot_description", ros2::kString);
    const Pose3 mount = poseFromXyzRpy({0.5, 0, 0.8}, {0, 0.2, 0}) * bodyToOptical();
    if (description) {
      const std::string text =
          "<robot name='r'><link name='base_link'><visual><geometry><box size='1 0.6 0.5'/>"
          "</geometry></visual></link></robot>";
      w.write(urdf, 1, 1, ros2::encode(ros2::String{text}));
    }
    if (tf_static) {
      ros2::TfMessage m;
      m.transforms.push_back(ros2::transformOf("base_link", "front_optical", mount));
      w.write(tf, 1, 1, ros2::encode(m));
    }
    if (camera_info) {
      w.write(info, 1, 1,
              ros2::encode(ros2::cameraInfoFor(CameraModel::fromVerticalFov(64, 48, 0.8), {},
                                               "front_optical")));
    }
    const std::vector<std::uint8_t> jpeg = encodeJpeg(test::testCard(64, 48), 80);
    for (int i = 0; i < 20; ++i) {
      RobotState s;
      s.stamp = robotTime(100.0 + 0.05 * i);
      s.world_T_robot = planarPose(0.1 * i, 0, 0);
      s.speed = 2.0;
      const std::uint64_t t = 100000000000ull + 50000000ull * i + 1000;
      w.write(odom, t, t,
              ros2::encode(ros2::odometryFromState(s, defaultRobotDescription().kinematics)));
      if (images && i % 4 == 1) {
        ros2::CompressedImage m;
        m.header = {ros2::Time::fromSeconds(toSeconds(s.stamp)), "front_optical"};
        m.format = image_format;
        m.data.assign(jpeg.begin(), jpeg.end());
        w.write(image, t, t, ros2::encode(m));
      }
    }
    w.close();
    return file_;
  }

 private:
  fs::path file_;
};

std::string readError(const fs::path& file, const McapReadOptions& options = {}) {
  try {
    readMcapLog(file, options);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// The definitions as rosbag2 stores them, comments, constants and package
// names and all, match spir's; a different field or a line that does not
// parse does not.
TEST(McapLog, ASchemaMustSayTheFieldsSpirDecodes) {
  EXPECT_EQ(ros2::schemaMismatch(ros2::kCompressedImage,
                                 "# This message contains a compressed image.\n"
                                 "std_msgs/Header header # Header timestamp\n\n"
                                 "string format    # Specifies the format\n"
                                 "uint8[] data     # Compressed image buffer\n"
                                 "uint8 LIMIT=3\n" +
                                     std::string(80, '=') + "\nMSG: std_msgs/Header\nstuff\n"),
            "");
  EXPECT_EQ(ros2::schemaMismatch(ros2::kString, "string data\n"), "");
  EXPECT_EQ(ros2::schemaMismatch(ros2::kString, "int32 data\n"),
            "field 1 is 'int32 data' where the definition has 'string data'");
  EXPECT_EQ(ros2::schemaMismatch(ros2::kString, "string\n"),
            "does not parse: line 1: 'string' has no field name");
  EXPECT_EQ(ros2::schemaMismatch(ros2::kString, "string data\nstring more\n"),
            "field 2 is 'string more' where the definition has nothing");
  for (std::string_view type :
       {ros2::kOdometry, ros2::kCameraInfo, ros2::kTfMessage, ros2::kTwist, ros2::kTwistStamped}) {
    EXPECT_EQ(ros2::schemaMismatch(type, ros2::definition(type)), "") << type;
  }
}

TEST(McapLog, ARosRecordingIsReadFromItsMessages) {
  RosRecording r("ros_recording");
  const Log log = readMcapLog(r.write());
  EXPECT_EQ(log.poses.size(), 20u);
  ASSERT_EQ(log.images.size(), 5u);
  EXPECT_NEAR(toSeconds(log.images[0].stamp), 100.05, 1e-9);
  EXPECT_NEAR(log.images[2].world_T_robot.translation().x(), 0.9, 1e-9);
  ASSERT_TRUE(log.model);
  EXPECT_NEAR(log.robot.robot_T_camera.translation().x(), 0.5, 1e-12);
  EXPECT_EQ(log.camera.width(), 64);
  EXPECT_EQ(readImageBytes(log.images[4]), encodeJpeg(test::testCard(64, 48), 80));
}

TEST(McapLog, ARosRecordingThatLacksAPartSaysWhatIsMissing) {
  RosRecording no_info("no_camera_info");
  no_info.camera_info = false;
  EXPECT_NE(readError(no_info.write()).find("camera_info /front/camera_info has no messages"),
            std::string::npos)
      << readError(no_info.write());
  RosRecording no_tf("no_tf");
  no_tf.tf_static = false;
  EXPECT_NE(readError(no_tf.write()).find("/tf_static has no chain base_link -> front_optical"),
            std::string::npos);
  RosRecording no_urdf("no_urdf");
  no_urdf.description = false;
  const fs::path file = no_urdf.write();
  EXPECT_NE(readError(file).find("no robot description"), std::string::npos);
  McapReadOptions with_robot;
  with_robot.robot = defaultRobotDescription();
  EXPECT_EQ(readMcapLog(file, with_robot).images.size(), 5u);
  RosRecording no_images("no_images");
  no_images.images = false;
  EXPECT_NE(readError(no_images.write()).find("no images on /front/image/compressed"),
            std::string::npos)
      << readError(no_images.write());
  McapReadOptions wrong_topic;
  addMcapTopic("odom=/wheel/odom", wrong_topic.topics);
  EXPECT_NE(readError(RosRecording("wrong").write(), wrong_topic)
                .find("no nav_msgs/msg/Odometry topic '/wheel/odom'"),
            std::string::npos);
  EXPECT_THROW(addMcapTopic("lidar=/scan", wrong_topic.topics), std::invalid_argument);
  RosRecording other_odometry("other_odometry");
  other_odometry.odometry_schema = "std_msgs/Header header\nfloat32 x\n";
  EXPECT_NE(
      readError(other_odometry.write())
          .find("the schema of /odom (nav_msgs/msg/Odometry) differs from ROS 2's: field 2 is "
                "'float32 x' where the definition has 'string child_frame_id'"),
      std::string::npos);
  RosRecording png("png");
  png.image_format = "png";
  EXPECT_NE(readError(png.write()).find("(refused: unsupported_image_format: 5)"),
            std::string::npos);
}

}  // namespace
}  // namespace spir
