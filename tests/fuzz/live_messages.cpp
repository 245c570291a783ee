// The live station's receive path (samples/live, docs/live-link.md) on any
// field values a DDS sample can carry: Odometry, CompressedImage, Twist and
// clock replies read off the bytes, decoded as spir_station decodes them and
// pushed into a fresh Engine. Properties: nothing escapes as an exception; a
// refusal has one of the documented reasons; a decoded image keeps its bytes;
// a decoded command is finite; an accepted clock exchange gives a finite
// offset; every frame drawn is finite.
#include "fuzz_support.h"

#include "live/clock_sync.h"
#include "live/messages.h"

#include <spir/engine/engine.h>
#include <spir/engine/robot_file.h>

#include <cmath>
#include <set>
#include <string>

namespace {

using namespace spir;
using namespace spir::live;

const CameraModel kCamera = CameraModel::fromVerticalFov(32, 24, 1.0);

builtin_interfaces_msg_dds__Time_ timeFrom(fuzz::Bytes& in) {
  builtin_interfaces_msg_dds__Time_ t{};
  if (in.byte() & 1) return toTime(in.number());
  for (int i = 0; i < 4; ++i) t.sec = static_cast<std::int32_t>((t.sec << 8) | in.byte());
  for (int i = 0; i < 4; ++i) t.nanosec = (t.nanosec << 8) | in.byte();
  return t;
}

void checkReason(const std::string& reason, const std::set<std::string>& known) {
  if (!known.count(reason)) fuzz::fail("an undocumented refusal: '" + reason + "'");
}

void odometry(fuzz::Bytes& in, Engine& engine) {
  nav_msgs_msg_dds__Odometry_ m = encodeOdometry(RobotState{}, 0.0, Kinematics{});
  m.header.stamp = timeFrom(in);
  m.pose.pose.position = {in.number(), in.number(), in.number()};
  m.pose.pose.orientation = {in.number(), in.number(), in.number(), in.number()};
  m.twist.twist.linear.x = in.number();
  m.twist.twist.angular.z = in.number();
  const Decoded<RobotState> d = decodeOdometry(m, engine.settings().robot.kinematics);
  if (!d.value) return checkReason(d.refused, {"bad_stamp", "non_unit_quaternion"});
  engine.pushState(*d.value);
}

void image(fuzz::Bytes& in, Engine& engine, const std::vector<std::uint8_t>& valid) {
  std::vector<std::uint8_t> bytes;
  const std::uint8_t pick = in.byte();
  if (pick & 1) {
    bytes = valid;
    if (pick & 2) bytes.resize(bytes.size() * in.byte() / 256);  // truncated
  } else {
    const std::size_t n = in.byte() * 16u;
    for (std::size_t i = 0; i < n; ++i) bytes.push_back(in.byte());
  }
  sensor_msgs_msg_dds__CompressedImage_ m = encodeImage(0.0, bytes);
  m.header.stamp = timeFrom(in);
  char jpeg[] = "jpeg";
  char ros[] = "bgr8; jpeg compressed bgr8";
  char png[] = "png";
  char* formats[] = {jpeg, ros, png, nullptr};
  m.format = formats[(pick >> 2) % 4];
  const Decoded<ImageMessage> d = decodeImage(m, kCamera, Pose3::Identity());
  if (!d.value) {
    return checkReason(d.refused,
                       {"bad_stamp", "unsupported_format", "unsupported_format_png", "too_large"});
  }
  if (d.value->jpeg != bytes) fuzz::fail("a decoded image does not keep its bytes");
  engine.pushImage(*d.value);
}

void twist(fuzz::Bytes& in, const Kinematics& kinematics) {
  geometry_msgs_msg_dds__Twist_ m{};
  m.linear.x = in.number();
  m.angular.z = in.number();
  const Decoded<DriveInputs> d = decodeTwist(m, kinematics, 0.1);
  if (!d.value) return checkReason(d.refused, {"non_finite"});
  if (!std::isfinite(d.value->speed) || !std::isfinite(d.value->steering)) {
    fuzz::fail("a decoded command is not finite");
  }
}

void reply(fuzz::Bytes& in, ClockSync& sync, Engine& engine) {
  const double t1 = in.number(), t2 = in.number(), t3 = in.number(), t4 = in.number();
  if (!sync.add(in.byte() % 3, t1, t2, t3, t4)) return;
  const double offset = sync.offset()->robotMinusStation().count();
  if (!std::isfinite(offset)) fuzz::fail("an accepted clock exchange gave a non-finite offset");
  engine.setClockOffset(*sync.offset());
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::uint8_t> valid =
      encodeJpeg(cv::Mat(24, 32, CV_8UC3, {90, 140, 60}), 80);
  fuzz::Bytes in(data, size);
  EngineSettings settings;
  settings.robot.camera = kCamera;
  Engine engine(settings, robotModelFor(settings.robot));
  ClockSync sync;
  cv::Mat out(24, 32, CV_8UC3);
  while (!in.empty()) {
    switch (in.byte() % 5) {
      case 0:
        odometry(in, engine);
        break;
      case 1:
        image(in, engine, valid);
        break;
      case 2:
        twist(in, settings.robot.kinematics);
        break;
      case 3:
        reply(in, sync, engine);
        break;
      case 4: {
        const FrameInfo info = engine.renderFrame(stationTime(in.number()), out);
        if (info.has_background && !info.world_T_robot.matrix().allFinite()) {
          fuzz::fail("a frame drew the robot at a non-finite pose");
        }
        break;
      }
    }
  }
  return 0;
}
