#pragma once
// Triangle meshes: loaded from files with Assimp, or built from primitives.
//
// Units are metres after loading (times MeshLoadOptions::unit_scale); frames
// are the file's own, kept Z-up for Collada (Assimp's Y-up rotation is
// switched off, so ROS meshes keep x forward, z up). Colours are linear
// RGB in [0, 1]. A mesh is a plain value: copy it, share it read-only between
// threads.

#include "spir/util/input_error.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace spir {

/// A file could not be turned into a mesh: missing, unreadable, corrupt,
/// empty, or in a format Assimp does not know. source() names the file (or
/// the mesh), as "source: problem".
class MeshError : public InputError {
 public:
  MeshError(std::string source, const std::string& problem)
      : InputError(std::move(source), 0, "", problem) {}
};

struct Material {
  Eigen::Vector3f diffuse{0.7f, 0.7f, 0.7f};  ///< linear RGB
  int texture = -1;                           ///< index into TriangleMesh::textures, or -1
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> positions;   ///< metres
  std::vector<Eigen::Vector3i> triangles;   ///< indices into positions, counter-clockwise
  std::vector<Eigen::Vector2f> uvs;         ///< per vertex; empty if none
  std::vector<std::uint32_t> material_ids;  ///< per triangle, into materials
  std::vector<Material> materials;          ///< at least one
  std::vector<cv::Mat> textures;            ///< CV_8UC3 BGR base-colour images

  std::size_t triangleCount() const { return triangles.size(); }
  Eigen::AlignedBox3f bounds() const;
  /// Appends another mesh, transformed by `transform` (materials and textures
  /// are appended too).
  void append(const TriangleMesh& other, const Eigen::Affine3f& transform);
  /// Checks indices, material ids and finiteness; throws MeshError naming `what`.
  void validate(const std::string& what) const;
};

/// Folders a model's files may come from (MeshLoadOptions::allowed), checked
/// by spir/util/file.h's isInsideFolder.
struct AllowedFolders {
  std::vector<std::filesystem::path> folders;
  /// Follow symbolic links before the check: yes for a folder from
  /// elsewhere (a log's links may point anywhere), no for the user's own
  /// package path (a ROS workspace built with --symlink-install points into
  /// its sources).
  bool follow_links = true;
};

struct MeshLoadOptions {
  double unit_scale = 1.0;  ///< multiplies every position (e.g. 0.001 for millimetres)
  /// Budgets: a larger file is refused before it is read, a mesh with more
  /// triangles once Assimp has counted them. The Husky has 134k triangles
  /// in 20 MB of Collada.
  std::uintmax_t max_bytes = 256ull << 20;
  std::size_t max_triangles = 4'000'000;
  /// s an import may take (Assimp's importers can loop for ever on a damaged
  /// file, and cannot be interrupted: the import runs in a child process,
  /// which is killed at the deadline, its memory with it).
  double max_seconds = 60.0;
  /// A texture (embedded, or a file beside the mesh) is read from its
  /// header before it is decoded, and refused beyond this many pixels or
  /// 16384 on a side (8192 x 8192 is 200 MB decoded); a texture file beyond
  /// 64 MiB is refused unread.
  std::int64_t max_texture_pixels = 8192ll * 8192;
  /// Where the files may come from. Unset: anywhere. Set: the mesh file and
  /// every file its import opens or finds (an OBJ's material library, a
  /// glTF's buffers, texture files) must lie inside one of its folders,
  /// else MeshError naming the file; no folders allow no file at all.
  std::optional<AllowedFolders> allowed = std::nullopt;
};

/// Empty when `file` may be read under `options.allowed`; else the
/// refusal, naming the file and the folders ("'/etc/x.stl' lies outside
/// the folders its files may come from: /data/log").
std::string outsideAllowedFolders(const std::filesystem::path& file,
                                  const MeshLoadOptions& options);

/// Loads STL, OBJ, Collada (.dae) and glTF 2.0 (.gltf, .glb) files, told by
/// their extension, flattening the node hierarchy into one mesh, with
/// diffuse or base colours and base-colour textures (files beside the mesh,
/// or embedded). Other formats are refused: Assimp's importers for them are
/// not trusted with files from elsewhere (its PLY importer can loop for ever
/// on a damaged file). Throws MeshError for a missing, corrupt or empty file,
/// another format, one beyond the options' budgets, or one whose import takes
/// longer than max_seconds. The import and the conversion to a mesh run in
/// a child process (fork; the mesh comes back over a pipe), so a looping
/// importer costs only that process. Thread-safe (each call forks its own;
/// the child runs OpenCV serially and starts no threads).
TriangleMesh loadMesh(const std::filesystem::path& path, const MeshLoadOptions& options = {});

/// An axis-aligned box centred on the origin with the given full sizes.
TriangleMesh boxMesh(const Eigen::Vector3f& size, const Eigen::Vector3f& colour);
/// A closed cylinder along the y axis (a wheel), centred on the origin.
TriangleMesh cylinderMesh(float radius, float length, int segments, const Eigen::Vector3f& colour);
/// A UV sphere centred on the origin.
TriangleMesh sphereMesh(float radius, int segments, const Eigen::Vector3f& colour);

}  // namespace spir
