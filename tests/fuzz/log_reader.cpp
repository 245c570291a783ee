// The log reader (docs/log-format.md). A valid template log is written once;
// each input replaces one of its files, picked by the first byte (manifest,
// robot.yaml, camera.yaml, images.csv, poses.csv, commands.csv,
// centre_line.csv, an image), and the log is read as the replay reads it:
// readLog(), then every image's bytes through decodeJpeg(). Properties: a
// refusal is a LogError naming a file inside the log (robot.yaml's and
// camera.yaml's parsers' errors included), nothing else escapes, and every
// accepted image names a file inside the log.
#include "fuzz_support.h"

#include <log.h>

#include <spir/engine/jpeg.h>

#include <opencv2/core.hpp>

#include <array>
#include <string_view>

namespace {

namespace fs = std::filesystem;
using namespace spir;
using namespace spir::samples;

constexpr std::array<std::string_view, 8> kFiles = {
    "manifest.yaml", "robot.yaml",      "camera.yaml",       "images.csv",
    "poses.csv",     "commands.csv",    "centre_line.csv",   "images/000000.jpg"};

fs::path logDir() { return fuzz::scratchDir() / "log"; }

void writeTemplate() {
  const CameraModel camera = CameraModel::fromVerticalFov(32, 24, 1.0);
  LogWriter writer(logDir(), defaultRobotDescription(), camera, "fuzz template", true, Seconds(0.5));
  cv::Mat card(24, 32, CV_8UC3);
  cv::randu(card, 0, 255);
  const std::vector<std::uint8_t> jpeg = encodeJpeg(card, 80);
  for (int i = 0; i < 3; ++i) {
    RobotState state;
    state.stamp = robotTime(0.1 * i);
    state.world_T_robot.translation().x() = 0.1 * i;
    state.speed = 1.0;
    writer.addPose(state);
    writer.addImage(state.stamp, jpeg, state.world_T_robot);
    writer.addCommand({stationTime(0.1 * i), 1.0, 0.05 * i});
  }
  writer.setCentreLine({{0.0, 0.0}, {1.0, 0.0}, {1.0, 1.0}});
  writer.close();
}

std::string readAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

std::array<std::string, kFiles.size()>& originals() {
  static std::array<std::string, kFiles.size()> files;
  return files;
}

bool inside(const fs::path& file) {
  const fs::path dir = fs::weakly_canonical(logDir());
  const fs::path canonical = fs::weakly_canonical(file);
  const auto [end, ignored] = std::mismatch(dir.begin(), dir.end(), canonical.begin(), canonical.end());
  return end == dir.end();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  writeTemplate();
  for (std::size_t i = 0; i < kFiles.size(); ++i) originals()[i] = readAll(logDir() / kFiles[i]);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  const std::size_t pick = in.byte() % kFiles.size();
  const fs::path replaced = logDir() / kFiles[pick];
  fuzz::writeFile(replaced, in.rest());
  try {
    const Log log = readLog(logDir());
    for (const LogImage& image : log.images) {
      if (!inside(image.file)) fuzz::fail("an accepted image lies outside the log: " + image.file.string());
      try {
        decodeJpeg(readImageBytes(image), JpegLimits{});
      } catch (const LogError&) {
        // a missing or unreadable image file: the replay counts it
      }
    }
  } catch (const LogError& error) {
    if (!inside(error.file())) fuzz::fail("a LogError names a file outside the log: " + error.file().string());
  }
  fuzz::writeFile(replaced, originals()[pick]);
  return 0;
}
