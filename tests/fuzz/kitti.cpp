// The KITTI importer's readers. A valid two-frame sequence is written once;
// each input replaces one of its files, picked by the first byte (poses.txt,
// calib.txt, times.txt, the first PNG), and the sequence is imported.
// Properties: a refusal is a LogError or std::invalid_argument, nothing else
// escapes, an accepted sequence makes a log readLog() accepts, and a refused
// one leaves no partial log behind.
#include "fuzz_support.h"

#include "sim/kitti.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <stdexcept>

namespace {

namespace fs = std::filesystem;
using namespace spir;
using namespace spir::samples;

fs::path sequenceDir() {
  return fuzz::scratchDir() / "sequence";
}
fs::path outDir() {
  return fuzz::scratchDir() / "log";
}

std::optional<fuzz::TemplateFiles>& files() {
  static std::optional<fuzz::TemplateFiles> files;
  return files;
}

void writeTemplate() {
  fs::create_directories(sequenceDir() / "image_0");
  cv::Mat frame(24, 32, CV_8UC1);
  for (int i = 0; i < 2; ++i) {
    cv::randu(frame, 0, 255);
    cv::imwrite((sequenceDir() / "image_0" / ("00000" + std::to_string(i) + ".png")).string(),
                frame);
  }
  fuzz::writeFile(sequenceDir() / "poses.txt",
                  "1 0 0 0 0 1 0 0 0 0 1 0\n"
                  "1 0 0 0 0 1 0 0 0 0 1 0.8\n");
  fuzz::writeFile(sequenceDir() / "calib.txt",
                  "P0: 30 0 16 0 0 30 12 0 0 0 1 0\n"
                  "P1: 30 0 16 -16 0 30 12 0 0 0 1 0\n");
  fuzz::writeFile(sequenceDir() / "times.txt", "0.0\n0.1\n");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  writeTemplate();
  files().emplace(sequenceDir(), std::vector<std::string>{"poses.txt", "calib.txt", "times.txt",
                                                          "image_0/000000.png"});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  files()->replace(in.byte(), in.rest());
  fs::remove_all(outDir());
  bool imported = false;
  try {
    importKitti(sequenceDir(), outDir(), kittiCar(), 80);
    imported = true;
  } catch (const LogError&) {
  } catch (const std::invalid_argument&) {
  }
  if (imported) {
    try {
      readLog(outDir());
    } catch (const LogError& error) {
      fuzz::fail(std::string("the importer wrote a log its reader refuses: ") + error.what());
    }
  } else if (fs::exists(outDir()) || fs::exists(fs::path(outDir().string() + ".partial"))) {
    fuzz::fail("a refused import left a log or a partial log behind");
  }
  files()->restore();
  return 0;
}
