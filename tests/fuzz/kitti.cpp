// The KITTI importer's readers. A valid two-frame sequence is written once;
// each input replaces one of its files, picked by the first byte (poses.txt,
// calib.txt, times.txt, the first PNG), and the sequence is imported.
// Properties: a refusal is a LogError or std::invalid_argument, nothing else
// escapes, an accepted sequence makes a log readLog() accepts, and a refused
// one leaves no partial log behind (hardening issue, defect 9).
#include "fuzz_support.h"

#include <kitti.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <stdexcept>
#include <string_view>

namespace {

namespace fs = std::filesystem;
using namespace spir;
using namespace spir::samples;

constexpr std::array<std::string_view, 4> kFiles = {"poses.txt", "calib.txt", "times.txt",
                                                     "image_0/000000.png"};

fs::path sequenceDir() { return fuzz::scratchDir() / "sequence"; }
fs::path outDir() { return fuzz::scratchDir() / "log"; }

std::array<std::string, kFiles.size()>& originals() {
  static std::array<std::string, kFiles.size()> files;
  return files;
}

void writeTemplate() {
  fs::create_directories(sequenceDir() / "image_0");
  cv::Mat frame(24, 32, CV_8UC1);
  for (int i = 0; i < 2; ++i) {
    cv::randu(frame, 0, 255);
    cv::imwrite((sequenceDir() / "image_0" / ("00000" + std::to_string(i) + ".png")).string(), frame);
  }
  fuzz::writeFile(sequenceDir() / "poses.txt",
                  "1 0 0 0 0 1 0 0 0 0 1 0\n"
                  "1 0 0 0 0 1 0 0 0 0 1 0.8\n");
  fuzz::writeFile(sequenceDir() / "calib.txt",
                  "P0: 30 0 16 0 0 30 12 0 0 0 1 0\n"
                  "P1: 30 0 16 -16 0 30 12 0 0 0 1 0\n");
  fuzz::writeFile(sequenceDir() / "times.txt", "0.0\n0.1\n");
}

std::string readAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  writeTemplate();
  for (std::size_t i = 0; i < kFiles.size(); ++i) originals()[i] = readAll(sequenceDir() / kFiles[i]);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz::Bytes in(data, size);
  const std::size_t pick = in.byte() % kFiles.size();
  const fs::path replaced = sequenceDir() / kFiles[pick];
  fuzz::writeFile(replaced, in.rest());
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
  fuzz::writeFile(replaced, originals()[pick]);
  return 0;
}
