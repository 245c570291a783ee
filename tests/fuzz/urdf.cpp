// The URDF loader. The input is the URDF file; package://fuzz/ resolves to
// the scratch folder, which holds a small valid STL mesh (box.stl), so a
// URDF that names it loads a mesh too. Properties: a refusal is a MeshError
// or std::runtime_error (nothing else escapes, nothing hangs: cycles and
// sizes are bounded), and an accepted model is one a RayCaster can build.
#include "fuzz_support.h"

#include <spir/raster/mesh.h>
#include <spir/raster/ray_caster.h>
#include <spir/raster/robot_model.h>

#include <stdexcept>

namespace {

// A unit cube as ASCII STL: 12 facets.
std::string cubeStl() {
  static const int faces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7},
                                   {0, 1, 5}, {0, 5, 4}, {1, 2, 6}, {1, 6, 5},
                                   {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  static const double corners[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                                       {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  std::string stl = "solid cube\n";
  for (const auto& face : faces) {
    stl += " facet normal 0 0 0\n  outer loop\n";
    for (int corner : face) {
      stl += "   vertex " + std::to_string(corners[corner][0]) + " " +
             std::to_string(corners[corner][1]) + " " + std::to_string(corners[corner][2]) + "\n";
    }
    stl += "  endloop\n endfacet\n";
  }
  return stl + "endsolid cube\n";
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spir::fuzz::writeFile(spir::fuzz::scratchDir() / "box.stl", cubeStl());
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir;
  const std::filesystem::path path = fuzz::scratchDir() / "robot.urdf";
  fuzz::writeFile(path, std::span(data, size));
  UrdfOptions options;
  options.packages = {{"fuzz", fuzz::scratchDir()}};
  options.max_links = 64;
  options.mesh.max_bytes = 1 << 20;
  options.mesh.max_triangles = 10'000;
  options.mesh.max_seconds = 2.0;
  std::optional<RobotModel> model;
  try {
    model = loadUrdfModel(path, options);
  } catch (const std::runtime_error&) {
    return 0;  // MeshError and the loader's other refusals
  }
  try {
    RayCaster caster(std::move(*model));
  } catch (const std::exception& error) {
    fuzz::fail(std::string("an accepted URDF model does not build: ") + error.what());
  }
  return 0;
}
