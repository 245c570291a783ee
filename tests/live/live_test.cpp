// The live link's pieces without a network: ROS 2 wire forms, the clock
// exchange and the robot-side link shaping.
#include "live/clock_sync.h"
#include "live/messages.h"
#include "live/shaper.h"

#include <spir/engine/pose.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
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
  EXPECT_EQ(decodeImage(image, camera, Pose3::Identity()).refused, "unsupported_format");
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

}  // namespace
}  // namespace spir::live
