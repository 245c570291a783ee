// What a stock ROS 2 robot says about itself, and how its streams are named
// (samples/live, docs/live-link.md): CameraInfo fields, /tf_static transforms
// between a handful of frames, image format strings, --topic remaps and a
// /robot_description text, all read off the bytes and fed to the station's
// decoders and its SelfDescription. Properties: nothing escapes but the
// documented std::invalid_argument of a remap; a refusal has one of the
// documented reasons; an accepted camera is one CameraModel accepts; a
// looked-up mount is finite and a rotation; the self-description is
// complete exactly when it waits for nothing.
#include "fuzz_support.h"

#include "live/messages.h"
#include "live/self_description.h"

#include <cmath>
#include <set>
#include <string>

namespace {

using namespace spir;
using namespace spir::live;

const char* const kFrames[] = {"base_link", "camera_link", "camera_optical_frame", "odom",
                               "",          "base_link"};

void checkReason(const std::string& reason, const std::set<std::string>& known) {
  if (!known.count(reason)) fuzz::fail("an undocumented refusal: '" + reason + "'");
}

std::string textFrom(fuzz::Bytes& in, std::size_t most) {
  std::string s;
  const std::size_t n = in.byte() % (most + 1);
  for (std::size_t i = 0; i < n && !in.empty(); ++i) s.push_back(static_cast<char>(in.byte()));
  return s;
}

std::uint32_t wordFrom(fuzz::Bytes& in) {
  std::uint32_t w = 0;
  for (int i = 0; i < 4; ++i) w = (w << 8) | in.byte();
  return w;
}

void cameraInfo(fuzz::Bytes& in, SelfDescription& self) {
  sensor_msgs_msg_dds__CameraInfo_ m{};
  std::string model =
      (in.byte() & 1) ? textFrom(in, 24) : std::string(in.byte() & 2 ? "plumb_bob" : "equidistant");
  m.distortion_model = model.data();
  m.width = wordFrom(in);  // any uint32, 0 and 4e9 among them
  m.height = wordFrom(in);
  for (double& k : m.k) k = (in.byte() & 3) ? in.number() : 0.0;
  m.k[8] = (in.byte() & 1) ? 1.0 : in.number();
  std::vector<double> d(in.byte() % 12);
  for (double& v : d) v = in.number();
  m.d._buffer = d.data();
  m.d._length = m.d._maximum = static_cast<std::uint32_t>(d.size());
  m.binning_x = in.byte() % 3;
  m.roi.width = in.byte() & 1 ? m.width : in.byte();
  m.roi.height = m.height;
  const Decoded<CameraModel> c = decodeCameraInfo(m);
  if (!c.value) {
    checkReason(c.refused,
                {"bad_camera_info", "unsupported_distortion_model", "unsupported_binning_or_roi"});
  } else if (!(c.value->fx() > 0.0 && std::isfinite(c.value->cx()) && c.value->width() > 0)) {
    fuzz::fail("an accepted camera_info gave a camera with no focal length");
  }
  const std::string r = self.onCameraInfo(m);
  if (!r.empty()) {
    checkReason(r,
                {"bad_camera_info", "unsupported_distortion_model", "unsupported_binning_or_roi"});
  }
}

void transforms(fuzz::Bytes& in, TransformTree& tree, SelfDescription& self) {
  geometry_msgs_msg_dds__TransformStamped_ t[4];
  const std::uint32_t n = in.byte() % 5;
  for (std::uint32_t i = 0; i < n; ++i) {
    t[i] = encodeTransform(kFrames[in.byte() % 6], kFrames[in.byte() % 6], Pose3::Identity());
    t[i].transform.translation = {in.number(), in.number(), in.number()};
    t[i].transform.rotation = {in.number(), in.number(), in.number(), in.number()};
  }
  tf2_msgs_msg_dds__TFMessage_ m{};
  m.transforms._buffer = t;
  m.transforms._length = m.transforms._maximum = n;
  const int refused = tree.add(m);
  if (refused < 0 || refused > static_cast<int>(n)) fuzz::fail("refused more than it was given");
  self.onTransforms(m);
  const std::optional<Pose3> p = tree.lookup(kFrames[in.byte() % 6], kFrames[in.byte() % 6]);
  if (p) {
    if (!p->matrix().allFinite()) fuzz::fail("a looked-up mount is not finite");
    const Eigen::Matrix3d r = p->linear();
    if (!(r * r.transpose()).isApprox(Eigen::Matrix3d::Identity(), 1e-6)) {
      fuzz::fail("a looked-up mount is not a rotation");
    }
  }
}

void format(fuzz::Bytes& in) {
  const std::string f = textFrom(in, 40);
  const std::string data = textFrom(in, 12);
  const std::string c =
      imageCompression(in.byte() & 1 ? f.c_str() : nullptr,
                       reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
  checkReason(c, {"jpeg", "unsupported_format_png", "unsupported_format"});
}

void remap(fuzz::Bytes& in) {
  TopicRemap r;
  try {
    addTopicRemap(textFrom(in, 48), r);
    const Topics t = topicsFor(in.byte() & 1 ? textFrom(in, 16) : std::string(), r);
    for (const std::string* name :
         {&t.states, &t.images, &t.camera_info, &t.commands, &t.tf_static, &t.robot_description}) {
      if (name->rfind("rt/", 0) != 0 || name->find("//") != std::string::npos) {
        fuzz::fail("a remapped topic is not rt/ + a ROS name: " + *name);
      }
    }
  } catch (const std::invalid_argument&) {
  }
}

void description(fuzz::Bytes& in, SelfDescription& self) {
  std::string urdf = in.byte() & 1 ? fuzz::asText(in.rest()) : textFrom(in, 200);
  std_msgs_msg_dds__String_ m{};
  m.data = urdf.data();
  const std::string r = self.onRobotDescription(m);
  if (!r.empty()) checkReason(r, {"bad_urdf", "urdf_too_large"});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  SelfDescriptionFiles files;
  SelfDescription self(files);
  TransformTree tree;
  while (!in.empty()) {
    switch (in.byte() % 6) {
      case 0:
        cameraInfo(in, self);
        break;
      case 1:
        transforms(in, tree, self);
        break;
      case 2:
        format(in);
        break;
      case 3:
        remap(in);
        break;
      case 4:
        description(in, self);
        break;
      case 5:
        self.noteFrames(kFrames[in.byte() % 6], kFrames[in.byte() % 6]);
        break;
    }
    if (self.complete() != self.waitingFor().empty()) {
      fuzz::fail("complete() and waitingFor() disagree");
    }
  }
  return 0;
}
