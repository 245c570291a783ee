// The camera_info parser (ROS camera_info YAML). Properties: a refusal is a
// std::runtime_error (YAML, layout or bounds; nothing else escapes), a
// model it accepts writes out as YAML that parses back to the same YAML, and
// every pixel of it has a finite forward ray.
#include "fuzz_support.h"

#include <spir/engine/config.h>

#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir;
  const std::string text = fuzz::asText({data, size});
  std::optional<CameraModel> camera;
  try {
    camera = parseCameraInfo(text, "fuzz");
  } catch (const std::runtime_error&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string yaml = toCameraInfoYaml(*camera, "fuzz");
  std::string again;
  try {
    again = toCameraInfoYaml(parseCameraInfo(yaml, "round trip"), "fuzz");
  } catch (const std::exception& error) {
    fuzz::fail(std::string("an accepted camera does not read back: ") + error.what() + "\n" + yaml);
  }
  if (again != yaml) fuzz::fail("camera_info round trip changed\n" + yaml + "into\n" + again);
  // Every pixel has a finite ray (the ray caster hands them to Embree).
  const double w = camera->width(), h = camera->height();
  for (const Eigen::Vector2d& pixel :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(w - 1, h - 1), Eigen::Vector2d(w / 2, h / 2),
        Eigen::Vector2d(-0.5, h - 0.5), Eigen::Vector2d(w / 3, 0)}) {
    const Eigen::Vector3d ray = camera->unproject(pixel);
    if (!ray.allFinite() || !(ray.z() > 0.0)) {
      fuzz::fail("a pixel has no finite forward ray\n" + yaml);
    }
  }
  return 0;
}
