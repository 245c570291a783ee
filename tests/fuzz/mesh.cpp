// The mesh loader (Assimp). The first byte picks the file's extension, which
// picks Assimp's importer; the rest is the file. Properties: a refusal is a
// MeshError (nothing else escapes; budgets hold), and an accepted mesh
// passes TriangleMesh::validate().
#include "fuzz_support.h"

#include <spir/raster/mesh.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir;
  // The formats loadMesh() accepts, and one it refuses. Not Collada: its
  // importer loops for ever on some damaged files (found here), and the
  // abandoned import goes on allocating until the fuzzer runs out of memory;
  // the deadline that contains it is tested by Mesh.AnImportThatDoesNotEndIsGivenUp.
  static const char* const kExtensions[] = {".stl", ".obj", ".ply", ".gltf", ".glb"};
  fuzz::Bytes in(data, size);
  const char* extension = kExtensions[in.byte() % std::size(kExtensions)];
  const std::filesystem::path path = fuzz::scratchDir() / (std::string("mesh") + extension);
  fuzz::writeFile(path, in.rest());
  MeshLoadOptions options;
  options.max_bytes = 1 << 20;
  options.max_triangles = 10'000;
  options.max_seconds = 2.0;  // past it, a refusal (Assimp's Collada importer can hang)
  std::optional<TriangleMesh> mesh;
  try {
    mesh = loadMesh(path, options);
  } catch (const MeshError&) {
    return 0;
  }
  if (mesh->triangles.size() > options.max_triangles)
    fuzz::fail("the triangle budget did not hold");
  try {
    mesh->validate("fuzzed mesh");
  } catch (const MeshError& error) {
    fuzz::fail(std::string("loadMesh returned an invalid mesh: ") + error.what());
  }
  return 0;
}
