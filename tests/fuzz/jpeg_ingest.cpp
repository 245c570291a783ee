// JPEG ingest: the bytes as a camera frame, through decodeJpeg and through
// RecordStore::insert, which Engine::pushImage calls (header check, full
// decode, pose lookup, store). Properties: nothing
// escapes as an exception, an image is either stored or rejected with a
// reason, and a rejection costs that image only: a valid frame pushed right
// after is stored.
#include "fuzz_support.h"

#include <spir/engine/config.h>
#include <spir/engine/jpeg.h>
#include <spir/engine/pose_history.h>
#include <spir/engine/record_store.h>

#include <opencv2/core.hpp>

namespace {

using namespace spir;

const CameraModel kValidCamera = CameraModel::fromVerticalFov(32, 24, 1.0);

RobotState stateAt(double t) {
  RobotState state;
  state.stamp = robotTime(t);
  state.world_T_robot.translation().x() = t;
  return state;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const JpegLimits limits{512, 512};
  const JpegDecodeResult decoded = decodeJpeg(bytes, limits);
  if (decoded.ok() != !decoded.image.empty())
    fuzz::fail("decodeJpeg: ok() disagrees with the image");
  if (decoded.ok() &&
      (decoded.image.cols != decoded.header.width || decoded.image.rows != decoded.header.height)) {
    fuzz::fail("decodeJpeg: the image's size is not the header's");
  }

  // A fresh store per input, so that a crash replays from its input alone.
  RecordStore::Options options;
  options.jpeg = limits;
  options.max_records = 4;
  RecordStore store(options);
  PoseHistory poses;
  poses.insert(stateAt(1.0));
  poses.insert(stateAt(2.0));
  const Pose3 robot_T_camera = defaultRobotDescription().robot_T_camera;
  // The camera model the robot would send with a frame of the header's size,
  // so that the fuzzed stream reaches the decoder.
  const JpegHeaderResult header = readJpegHeader(bytes, limits);
  const CameraModel camera =
      header.ok() ? CameraModel::fromVerticalFov(header.header.width, header.header.height, 1.0)
                  : kValidCamera;
  const auto fuzzed =
      store.insert({robotTime(1.0), std::vector<std::uint8_t>(bytes.begin(), bytes.end()), camera,
                    robot_T_camera, std::nullopt},
                   &poses);
  if (fuzzed.ok() != decoded.ok()) fuzz::fail("insert and decodeJpeg disagree on the same bytes");
  if (store.rejected() != (fuzzed.ok() ? 0u : 1u)) fuzz::fail("a rejection was not counted");

  const auto valid = store.insert(
      {robotTime(1.5), fuzz::smallJpeg(), kValidCamera, robot_T_camera, std::nullopt}, &poses);
  if (!valid.ok())
    fuzz::fail(std::string("a valid frame after the input was refused: ") + valid.detail);
  return 0;
}
