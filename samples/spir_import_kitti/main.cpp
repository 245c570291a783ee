// spir_import_kitti: a KITTI odometry sequence as a spir log, for replaying a
// real car's drive through SPIR.
//
//   spir_import_kitti --sequence DIR --out DIR [--camera-mount x,y,z] [--quality Q] [--force]
//
// DIR holds image_l/ (or image_0/), poses.txt, calib.txt and optionally
// times.txt. The car is a Passat-sized box (4.8 m x 1.8 m x 1.5 m, wheelbase
// 2.7 m) with camera 0 at --camera-mount in the car frame (rear axle on the
// ground; default 1.3,0,1.65: KITTI's published 1.65 m camera height).

#include "sim/kitti.h"

#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  CLI::App app{"spir_import_kitti: a KITTI odometry sequence as a spir log"};
  std::string sequence;
  std::string out;
  std::vector<double> mount{1.3, 0.0, 1.65};
  int quality = 90;
  bool force = false;
  app.add_option("--sequence", sequence, "the sequence folder")->required();
  app.add_option("--out", out, "the log folder to write")->required();
  app.add_flag("--force", force, "replace an earlier spir log at --out (never other files)");
  app.add_option("--camera-mount", mount, "camera 0 in the car frame, m: x,y,z")
      ->delimiter(',')
      ->expected(3)
      ->capture_default_str();
  app.add_option("--quality", quality, "JPEG quality of the logged images")
      ->capture_default_str()
      ->check(CLI::Range(1, 100));
  CLI11_PARSE(app, argc, argv);
  for (double v : mount) {
    if (!std::isfinite(v) || std::abs(v) > 100.0) {
      std::fprintf(stderr,
                   "spir_import_kitti: --camera-mount: each value must be finite and "
                   "within 100 m\n");
      return 2;
    }
  }
  try {
    const spir::samples::KittiImport result = spir::samples::importKitti(
        sequence, out, spir::samples::kittiCar({mount[0], mount[1], mount[2]}), quality, force);
    std::printf("log: %s (%zu frames, %.2f s, %.1f m driven, %.1f m/s on average)\n", out.c_str(),
                result.frames, result.duration, result.length,
                result.duration > 0 ? result.length / result.duration : 0.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_import_kitti: %s\n", e.what());
    return 1;
  }
  return 0;
}
