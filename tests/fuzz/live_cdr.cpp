// The live link's messages as bytes off the wire (samples/live): the first
// byte picks one of the types spir_robot and spir_station read (Odometry,
// CompressedImage, CameraInfo, TFMessage, String, Twist, ClockProbe) or the
// one a ROS 2 robot may be sent (TwistStamped); the rest is a serialized
// sample, its 4-byte encapsulation header first (CDR, big or little
// endian). Cyclone's own checks of a received sample run on it as a reader
// runs them (dds_stream_normalize_data over the type's ops, then
// dds_stream_read into the C struct), and what they accept goes to spir's
// decoder of that type. Properties: nothing escapes; a refusal has one of
// the documented reasons; what is decoded is finite (a command, a
// camera with a focal length; a pose's orientation, with its position and
// velocity finite or refused by the engine, never stored); a decoded
// image keeps the sample's bytes.
#include "fuzz_support.h"

#include "live/messages.h"
#include "live/self_description.h"

#include <spir/engine/engine.h>
#include <spir/engine/robot_file.h>

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/q_protocol.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

namespace {

using namespace spir;
using namespace spir::live;

void known(const std::string& reason, const std::set<std::string>& reasons) {
  if (!reasons.count(reason)) fuzz::fail("an undocumented refusal: '" + reason + "'");
}

void odometry(const nav_msgs_msg_dds__Odometry_& m) {
  const Decoded<RobotState> d = decodeOdometry(m, Kinematics{});
  if (!d.value) return known(d.refused, {"bad_stamp", "non_unit_quaternion"});
  // The orientation was checked; a position or velocity that is not finite
  // is the engine's to refuse (as the station's receive path does).
  const Pose3& pose = d.value->world_T_robot;
  if (!pose.linear().allFinite()) fuzz::fail("a decoded orientation is not finite");
  const bool position = pose.translation().allFinite();
  const bool motion = std::isfinite(d.value->speed) && std::isfinite(d.value->steering);
  EngineSettings settings;
  settings.robot.camera = CameraModel::fromVerticalFov(32, 24, 1.0);
  Engine engine(settings, robotModelFor(settings.robot));
  const StateInsert taken = engine.pushState(*d.value);
  if ((!position || !motion) && taken == StateInsert::kStored) {
    fuzz::fail("the engine stored a decoded state that is not finite");
  }
}

void image(const sensor_msgs_msg_dds__CompressedImage_& m) {
  const CameraModel camera = CameraModel::fromVerticalFov(32, 24, 1.0);
  const Decoded<ImageMessage> d = decodeImage(m, camera, Pose3::Identity());
  if (!d.value) {
    return known(d.refused,
                 {"bad_stamp", "unsupported_format_png", "unsupported_format", "too_large"});
  }
  if (d.value->jpeg.size() != m.data._length ||
      (m.data._length > 0 && std::memcmp(d.value->jpeg.data(), m.data._buffer, m.data._length))) {
    fuzz::fail("a decoded image does not keep its bytes");
  }
}

void cameraInfo(const sensor_msgs_msg_dds__CameraInfo_& m) {
  const Decoded<CameraModel> d = decodeCameraInfo(m);
  if (!d.value) {
    return known(d.refused,
                 {"bad_camera_info", "unsupported_distortion_model", "unsupported_binning_or_roi"});
  }
  if (!(d.value->fx() > 0.0) || !std::isfinite(d.value->fx())) {
    fuzz::fail("a decoded camera has no finite focal length");
  }
}

void twist(const geometry_msgs_msg_dds__Twist_& m) {
  for (const Kinematics& k : {Kinematics{}, Kinematics{DriveType::kSkidSteer}}) {
    const Decoded<DriveInputs> d = decodeTwist(m, k, 0.1);
    if (!d.value) {
      known(d.refused, {"non_finite"});
    } else if (!std::isfinite(d.value->speed) || !std::isfinite(d.value->steering)) {
      fuzz::fail("a decoded command is not finite");
    }
  }
}

void description(const tf2_msgs_msg_dds__TFMessage_* tf, const std_msgs_msg_dds__String_* text) {
  SelfDescription self{SelfDescriptionFiles{}};
  if (tf) {
    TransformTree tree;
    tree.add(*tf);
    (void)self.onTransforms(*tf);
  }
  if (text) (void)self.onRobotDescription(*text);
}

// Cyclone's checks, then the struct; false when Cyclone refuses the bytes.
bool deserialize(const dds_topic_descriptor_t& type, fuzz::Bytes& in, void* sample) {
  if (in.size() < 4) return false;
  const std::uint8_t header[4] = {in.byte(), in.byte(), in.byte(), in.byte()};
  // The encapsulation's identifier: 0x0000 CDR_BE, 0x0001 CDR_LE (XCDR1).
  if (header[0] != 0 || header[1] > 1) return false;
  const bool little = header[1] == 1;
  const bool bswap = little != (DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN);
  std::vector<std::uint64_t> aligned((in.size() + 7) / 8 + 1);  // as a receive buffer is
  const std::span<const std::uint8_t> body = in.rest();
  if (!body.empty()) std::memcpy(aligned.data(), body.data(), body.size());
  char* data = reinterpret_cast<char*>(aligned.data());
  std::uint32_t offset = 0;
  const auto size = static_cast<std::uint32_t>(body.size());
  if (!dds_stream_normalize_data(data, &offset, size, bswap, CDR_ENC_VERSION_1, type.m_ops)) {
    return false;
  }
  dds_istream_t stream;
  dds_istream_init(&stream, size, data, CDR_ENC_VERSION_1);
  dds_stream_read(&stream, static_cast<char*>(sample), type.m_ops);
  dds_istream_fini(&stream);
  return true;
}

template <class T, class F>
void run(const dds_topic_descriptor_t& type, fuzz::Bytes& in, F&& decode) {
  void* sample = dds_alloc(type.m_size);
  const bool taken = deserialize(type, in, sample);
  if (std::getenv("SPIR_FUZZ_VERBOSE")) {  // for keeping the corpus: what Cyclone took
    std::fprintf(stderr, "live_cdr: %s %s\n", type.m_typename, taken ? "deserialized" : "refused");
  }
  if (taken) decode(*static_cast<const T*>(sample));
  dds_sample_free(sample, &type, DDS_FREE_ALL);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  switch (in.byte() % 8) {
    case 0:
      run<nav_msgs_msg_dds__Odometry_>(nav_msgs_msg_dds__Odometry__desc, in, odometry);
      break;
    case 1:
      run<sensor_msgs_msg_dds__CompressedImage_>(sensor_msgs_msg_dds__CompressedImage__desc, in,
                                                 image);
      break;
    case 2:
      run<sensor_msgs_msg_dds__CameraInfo_>(sensor_msgs_msg_dds__CameraInfo__desc, in, cameraInfo);
      break;
    case 3:
      run<tf2_msgs_msg_dds__TFMessage_>(tf2_msgs_msg_dds__TFMessage__desc, in,
                                        [](const auto& m) { description(&m, nullptr); });
      break;
    case 4:
      run<std_msgs_msg_dds__String_>(std_msgs_msg_dds__String__desc, in,
                                     [](const auto& m) { description(nullptr, &m); });
      break;
    case 5:
      run<geometry_msgs_msg_dds__Twist_>(geometry_msgs_msg_dds__Twist__desc, in, twist);
      break;
    case 6:
      run<geometry_msgs_msg_dds__TwistStamped_>(geometry_msgs_msg_dds__TwistStamped__desc, in,
                                                [](const auto& m) { twist(m.twist); });
      break;
    default:
      run<spir_msgs_msg_dds__ClockProbe_>(
          spir_msgs_msg_dds__ClockProbe__desc, in, [](const auto& m) {
            for (const auto& t : {m.station_sent, m.robot_received, m.robot_sent}) {
              const std::optional<double> s = fromTime(t);
              if (s && !std::isfinite(*s)) {
                fuzz::fail("a probe's stamp read as not finite");
              }
            }
          });
  }
  return 0;
}
