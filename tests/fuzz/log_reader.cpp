// The log reader (docs/log-format.md). A valid template log is written once;
// each input replaces one of its files, picked by the first byte (manifest,
// robot.yaml, camera.yaml, images.csv, poses.csv, commands.csv,
// centre_line.csv, an image), and the log is read as the replay reads it:
// readLog(), then every image's bytes through decodeJpeg(). Properties: a
// refusal is a LogError naming a file inside the log (robot.yaml's and
// camera.yaml's parsers' errors included), nothing else escapes, and every
// accepted image names a file inside the log.
#include "fuzz_support.h"

#include <spir/log/log.h>

#include <spir/engine/jpeg.h>

#include <opencv2/core.hpp>

namespace {

namespace fs = std::filesystem;
using namespace spir;

fs::path logDir() {
  return fuzz::scratchDir() / "log";
}

void writeTemplate() {
  const CameraModel camera = CameraModel::fromVerticalFov(32, 24, 1.0);
  LogWriter writer(logDir(), defaultRobotDescription(), camera, "fuzz template", true,
                   Seconds(0.5));
  const std::vector<std::uint8_t>& jpeg = fuzz::smallJpeg();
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

std::optional<fuzz::TemplateFiles>& files() {
  static std::optional<fuzz::TemplateFiles> files;
  return files;
}

bool inside(const fs::path& file) {
  const fs::path dir = fs::weakly_canonical(logDir());
  const fs::path canonical = fs::weakly_canonical(file);
  const auto [end, ignored] =
      std::mismatch(dir.begin(), dir.end(), canonical.begin(), canonical.end());
  return end == dir.end();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  writeTemplate();
  files().emplace(logDir(), std::vector<std::string>{"manifest.yaml", "robot.yaml", "camera.yaml",
                                                     "images.csv", "poses.csv", "commands.csv",
                                                     "centre_line.csv", "images/000000.jpg"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  const std::size_t pick = in.byte();
  files()->replace(pick, in.rest());
  try {
    const Log log = readLog(logDir());
    for (const LogImage& image : log.images) {
      if (!inside(image.file))
        fuzz::fail("an accepted image lies outside the log: " + image.file.string());
      try {
        decodeJpeg(readImageBytes(image), JpegLimits{});
      } catch (const LogError&) {
        // a missing or unreadable image file: the replay counts it
      }
    }
  } catch (const LogError& error) {
    if (!inside(error.file()))
      fuzz::fail("a LogError names a file outside the log: " + error.file().string());
  }
  files()->restore();
  return 0;
}
