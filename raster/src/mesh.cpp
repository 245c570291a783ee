#include "spir/raster/mesh.h"

#include "spir/raster/colour.h"
#include "spir/util/file.h"
#include "spir/util/image_header.h"

#include <assimp/BaseImporter.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <future>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <thread>

namespace spir {

Eigen::AlignedBox3f TriangleMesh::bounds() const {
  Eigen::AlignedBox3f box;
  for (const Eigen::Vector3f& p : positions) box.extend(p);
  return box;
}

void TriangleMesh::append(const TriangleMesh& other, const Eigen::Affine3f& transform) {
  const int base = static_cast<int>(positions.size());
  const auto material_base = static_cast<std::uint32_t>(materials.size());
  const int texture_base = static_cast<int>(textures.size());
  for (const Eigen::Vector3f& p : other.positions) positions.push_back(transform * p);
  for (const Eigen::Vector3i& t : other.triangles) triangles.push_back(t.array() + base);
  if (!uvs.empty() || !other.uvs.empty()) {  // keep one coordinate per vertex
    uvs.resize(base, Eigen::Vector2f::Zero());
    if (other.uvs.empty()) {
      uvs.resize(positions.size(), Eigen::Vector2f::Zero());
    } else {
      uvs.insert(uvs.end(), other.uvs.begin(), other.uvs.end());
    }
  }
  for (std::uint32_t m : other.material_ids) material_ids.push_back(m + material_base);
  for (Material m : other.materials) {
    if (m.texture >= 0) m.texture += texture_base;
    materials.push_back(m);
  }
  textures.insert(textures.end(), other.textures.begin(), other.textures.end());
}

void TriangleMesh::validate(const std::string& what) const {
  if (triangles.empty()) throw MeshError(what, "the mesh has no triangles");
  if (material_ids.size() != triangles.size()) {
    throw MeshError(what, "one material id per triangle is required");
  }
  if (!uvs.empty() && uvs.size() != positions.size()) {
    throw MeshError(what, "one texture coordinate per vertex is required");
  }
  const int n = static_cast<int>(positions.size());
  for (const Eigen::Vector3i& t : triangles) {
    if ((t.array() < 0).any() || (t.array() >= n).any()) {
      throw MeshError(what, "a triangle indexes a missing vertex");
    }
  }
  for (const Eigen::Vector3f& p : positions) {
    if (!p.allFinite()) throw MeshError(what, "a vertex is NaN or infinite");
  }
  // Texture lookups wrap the coordinates: they must be finite, and small
  // enough that a float keeps their fraction.
  for (const Eigen::Vector2f& uv : uvs) {
    if (!uv.allFinite() || uv.cwiseAbs().maxCoeff() > 1e4f) {
      throw MeshError(what, "a texture coordinate is NaN, infinite or beyond +-1e4");
    }
  }
  for (const cv::Mat& t : textures) {
    if (t.empty() || t.type() != CV_8UC3) throw MeshError(what, "a texture is not 8-bit BGR");
  }
  for (std::uint32_t m : material_ids) {
    if (m >= materials.size()) throw MeshError(what, "a triangle names a missing material");
  }
  for (const Material& m : materials) {
    if (m.texture >= static_cast<int>(textures.size())) {
      throw MeshError(what, "a material names a missing texture");
    }
  }
}

namespace {

// A texture reference as a path: file:// dropped, %XX decoded (glTF and
// Collada write URIs), backslashes (Windows exports) as separators.
std::filesystem::path texturePath(const std::string& written) {
  std::string text = written.rfind("file://", 0) == 0 ? written.substr(7) : written;
  std::string decoded;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '%' && i + 2 < text.size() &&
        std::isxdigit(static_cast<unsigned char>(text[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(text[i + 2]))) {
      decoded += static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      decoded += text[i] == '\\' ? '/' : text[i];
    }
  }
  return std::filesystem::path(decoded);
}

// Where a texture file is: the path as written, beside the model (or as
// given when absolute); else its file name in the model's folder or the
// folders textures usually sit in beside it; else an image named after the
// material there (exports that lose the path keep the material's name).
std::optional<std::filesystem::path> findTextureFile(const std::string& written,
                                                     const std::string& material,
                                                     const std::filesystem::path& directory) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto exists = [&ec](const fs::path& p) { return fs::is_regular_file(p, ec); };
  const fs::path given = texturePath(written);
  if (!given.empty()) {
    const fs::path beside = given.is_absolute() ? given : directory / given;
    if (exists(beside)) return beside;
  }
  const fs::path folders[] = {directory, directory / "textures", directory / "images",
                              directory / ".." / "textures",
                              directory / ".." / "materials" / "textures"};
  std::vector<fs::path> names;
  if (given.has_filename()) names.push_back(given.filename());
  if (!material.empty() && material.find_first_of("/\\") == std::string::npos) {
    for (const char* ext : {".png", ".jpg", ".jpeg"}) names.push_back(material + ext);
  }
  for (const fs::path& name : names) {
    for (const fs::path& folder : folders) {
      if (exists(folder / name)) return (folder / name).lexically_normal();
    }
  }
  return std::nullopt;
}

constexpr int kMaxTextureSide = 16384;
constexpr std::uintmax_t kMaxTextureFileBytes = 64ull << 20;

// Compressed texture bytes decoded once their header is within the budget.
// A format whose header is not read here (not PNG, JPEG or BMP) is not
// decoded: the material keeps its colour, as for a texture that is missing.
cv::Mat decodeTexture(std::span<const std::uint8_t> bytes, const std::string& what,
                      std::int64_t max_pixels) {
  if (!readImageHeader(bytes)) return cv::Mat();
  const std::string refusal = imageBudgetRefusal(bytes, max_pixels, kMaxTextureSide);
  if (!refusal.empty()) throw MeshError(what, "texture: " + refusal);
  const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8UC1,
                        const_cast<std::uint8_t*>(bytes.data()));
  return cv::imdecode(encoded, cv::IMREAD_COLOR);
}

// A material's base-colour texture as 8-bit BGR: embedded in the file
// (compressed or raw texels) or a file found by findTextureFile. Empty when
// there is none or it does not decode (the material keeps its colour); a
// MeshError when its header declares more pixels than the budget allows.
cv::Mat loadTexture(const aiScene* scene, const aiString& name, const std::string& material,
                    const std::filesystem::path& directory, std::int64_t max_pixels) {
  if (const aiTexture* embedded = scene->GetEmbeddedTexture(name.C_Str())) {
    const std::string what = std::string("embedded texture '") + name.C_Str() + "'";
    if (embedded->mHeight == 0) {  // compressed (PNG, JPEG) bytes
      return decodeTexture({reinterpret_cast<const std::uint8_t*>(embedded->pcData),
                            static_cast<std::size_t>(embedded->mWidth)},
                           what, max_pixels);
    }
    if (static_cast<std::int64_t>(embedded->mWidth) * embedded->mHeight > max_pixels) {
      throw MeshError(what, "texture: " + std::to_string(embedded->mWidth) + "x" +
                                std::to_string(embedded->mHeight) + " texels, beyond the budget");
    }
    cv::Mat bgra(static_cast<int>(embedded->mHeight), static_cast<int>(embedded->mWidth), CV_8UC4,
                 const_cast<aiTexel*>(embedded->pcData));
    cv::Mat bgr;
    cv::cvtColor(bgra, bgr, cv::COLOR_BGRA2BGR);
    return bgr;
  }
  const std::optional<std::filesystem::path> file =
      findTextureFile(name.C_Str(), material, directory);
  if (!file) return cv::Mat();
  std::string bytes;
  try {
    bytes = readBoundedFile(*file, kMaxTextureFileBytes);
  } catch (const InputError& e) {
    throw MeshError(file->string(), "texture: " + e.problem());
  }
  return decodeTexture({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()},
                       file->string(), max_pixels);
}

// Assimp picks its importer by the extension. Only the formats robots are
// described in are handed to it: the others' importers were not fuzzed, and
// the PLY one loops for ever on some damaged files (found by the mesh fuzz
// target on Debian's Assimp 5.2).
// Returns the extension, in lower case.
std::string checkMeshFormat(const std::filesystem::path& path) {
  std::string extension = lowerExtension(path);
  for (const char* accepted : {".stl", ".obj", ".dae", ".gltf", ".glb"}) {
    if (extension == accepted) return extension;
  }
  throw MeshError(path.string(), "mesh format '" + extension +
                                     "' is not accepted (use STL, OBJ, Collada or glTF)");
}

// One Assimp import. Its importers have loops a damaged file makes endless
// (the Collada one, found by the mesh fuzz target on Debian's Assimp 5.2),
// and Assimp cannot be interrupted: the import runs on its own thread, and
// past the deadline the caller gets a MeshError while that thread is left to
// finish (or spin) on its own copy of everything it uses.
struct Import {
  Assimp::Importer importer;
  const aiScene* scene = nullptr;
};

// Assimp picks the importers that claim the file's extension and, when they
// all decline the file, tries every importer it has on the content. A
// ".gltf" holding Collada reached the Collada importer that way (found by the
// mesh fuzz target: a 288 MB allocation), so the importers that do not claim
// the extension are taken out of this import's importer.
void keepOnlyImportersFor(Assimp::Importer& importer, const std::string& extension) {
  std::vector<Assimp::BaseImporter*> others;
  for (std::size_t i = 0; i < importer.GetImporterCount(); ++i) {
    Assimp::BaseImporter* candidate = importer.GetImporter(i);
    std::set<std::string> claimed;  // lower case, without the dot
    candidate->GetExtensionList(claimed);
    if (claimed.count(extension.substr(1)) == 0) others.push_back(candidate);
  }
  for (Assimp::BaseImporter* other : others) {
    importer.UnregisterLoader(other);
    delete other;  // unregistering hands the importer back to its caller
  }
}

std::shared_ptr<const Import> importWithDeadline(const std::filesystem::path& path,
                                                 const std::string& extension, double seconds) {
  auto import = std::make_shared<Import>();
  keepOnlyImportersFor(import->importer, extension);
  // Keep ROS/URDF meshes Z-up, X-forward (Assimp rotates Collada to Y-up).
  import->importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  import->importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                                      aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  auto done = std::make_shared<std::promise<void>>();
  std::future<void> finished = done->get_future();
  std::thread([import, done, file = path.string()] {
    import->scene = import->importer.ReadFile(
        file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                  aiProcess_PreTransformVertices | aiProcess_ValidateDataStructure);
    done->set_value();
  }).detach();
  if (finished.wait_for(std::chrono::duration<double>(seconds)) != std::future_status::ready) {
    throw MeshError(path.string(), "the import did not finish within " +
                                       std::to_string(static_cast<int>(seconds)) +
                                       " s (a damaged file?)");
  }
  return import;
}

void checkTriangleBudget(const std::filesystem::path& path, std::uint64_t triangles,
                         std::size_t max_triangles) {
  if (triangles > max_triangles) {
    throw MeshError(path.string(), std::to_string(triangles) + " triangles, beyond the budget of " +
                                       std::to_string(max_triangles));
  }
}

// Assimp tells a binary STL from an ASCII one by `count * 50 + 84 == size`
// in 32-bit arithmetic, so a declared count that wraps round to the file's
// size passes for binary. Such a count is refused here, in 64 bits, with both
// numbers; and a true binary STL's count is held to the triangle budget
// before Assimp reads and post-processes every triangle. The count is read
// as Assimp reads it (little-endian, the hosts spir runs on).
void checkBinaryStl(const std::filesystem::path& path, std::uintmax_t size,
                    std::size_t max_triangles) {
  std::ifstream in(path, std::ios::binary);
  char header[84];
  if (size < sizeof header || !in.read(header, sizeof header)) return;  // not binary to Assimp
  std::uint32_t count = 0;
  std::memcpy(&count, header + 80, sizeof count);
  const std::uint64_t declared = 84 + 50ull * count;
  if (static_cast<std::uint32_t>(declared) != static_cast<std::uint32_t>(size)) return;
  if (declared != size) {
    throw MeshError(path.string(), "the binary STL header declares " + std::to_string(count) +
                                       " triangles (" + std::to_string(declared) +
                                       " bytes) in a file of " + std::to_string(size) + " bytes");
  }
  checkTriangleBudget(path, count, max_triangles);
}

// What can be refused before Assimp reads a byte. Returns the extension, in
// lower case.
std::string checkBeforeImport(const std::filesystem::path& path, const MeshLoadOptions& options) {
  const std::string what = path.string();
  std::uintmax_t size = 0;
  try {
    size = checkBoundedFile(path, options.max_bytes);
  } catch (const InputError& e) {
    throw MeshError(what, e.problem());
  }
  if (!(options.unit_scale > 0.0) || !std::isfinite(options.unit_scale)) {
    throw MeshError(what, "unit scale must be a positive number");
  }
  if (!(options.max_seconds > 0.0 && options.max_seconds <= 86400.0)) {
    throw MeshError(what, "max_seconds must lie in (0, 86400]");
  }
  std::string extension = checkMeshFormat(path);
  if (extension == ".stl") checkBinaryStl(path, size, options.max_triangles);
  return extension;
}

void checkImported(const std::filesystem::path& path, const Import& import,
                   std::size_t max_triangles) {
  const aiScene* scene = import.scene;
  if (!scene || (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !scene->mRootNode) {
    throw MeshError(path.string(),
                    std::string("cannot read mesh: ") + import.importer.GetErrorString());
  }
  std::uint64_t triangles = 0;
  for (unsigned i = 0; i < scene->mNumMeshes; ++i) triangles += scene->mMeshes[i]->mNumFaces;
  checkTriangleBudget(path, triangles, max_triangles);
}

// One material: its diffuse or base colour, or its base-colour texture.
Material readMaterial(const aiScene* scene, const aiMaterial* source,
                      const std::filesystem::path& directory, std::int64_t max_texture_pixels,
                      std::vector<cv::Mat>& textures) {
  Material material;
  aiColor4D colour;
  if (source->Get(AI_MATKEY_BASE_COLOR, colour) == AI_SUCCESS ||
      source->Get(AI_MATKEY_COLOR_DIFFUSE, colour) == AI_SUCCESS) {
    material.diffuse = srgbToLinear(Eigen::Vector3f(colour.r, colour.g, colour.b));
  }
  aiString texture;
  aiString name;
  source->Get(AI_MATKEY_NAME, name);
  if (source->GetTexture(aiTextureType_BASE_COLOR, 0, &texture) == AI_SUCCESS ||
      source->GetTexture(aiTextureType_DIFFUSE, 0, &texture) == AI_SUCCESS) {
    cv::Mat image = loadTexture(scene, texture, name.C_Str(), directory, max_texture_pixels);
    if (!image.empty()) {
      material.texture = static_cast<int>(textures.size());
      textures.push_back(image);
      material.diffuse = Eigen::Vector3f::Ones();  // the texture carries the colour
    }
  }
  return material;
}

// One Assimp mesh's vertices (scaled; texture coordinates when any mesh has
// them) and triangles, appended to `mesh`.
void appendMesh(const aiMesh* source, float scale, bool any_uvs, TriangleMesh& mesh) {
  const int base = static_cast<int>(mesh.positions.size());
  for (unsigned v = 0; v < source->mNumVertices; ++v) {
    const aiVector3D& p = source->mVertices[v];
    mesh.positions.emplace_back(p.x * scale, p.y * scale, p.z * scale);
    if (any_uvs) {
      mesh.uvs.push_back(
          source->HasTextureCoords(0)
              ? Eigen::Vector2f(source->mTextureCoords[0][v].x, source->mTextureCoords[0][v].y)
              : Eigen::Vector2f::Zero());
    }
  }
  const std::uint32_t material =
      source->mMaterialIndex < mesh.materials.size() ? source->mMaterialIndex : 0;
  for (unsigned f = 0; f < source->mNumFaces; ++f) {
    const aiFace& face = source->mFaces[f];
    if (face.mNumIndices != 3) continue;
    mesh.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                base + static_cast<int>(face.mIndices[1]),
                                base + static_cast<int>(face.mIndices[2]));
    mesh.material_ids.push_back(material);
  }
}

}  // namespace

TriangleMesh loadMesh(const std::filesystem::path& path, const MeshLoadOptions& options) {
  const std::string extension = checkBeforeImport(path, options);
  const std::shared_ptr<const Import> import =
      importWithDeadline(path, extension, options.max_seconds);
  checkImported(path, *import, options.max_triangles);
  const aiScene* scene = import->scene;

  TriangleMesh mesh;
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    mesh.materials.push_back(readMaterial(scene, scene->mMaterials[i], path.parent_path(),
                                          options.max_texture_pixels, mesh.textures));
  }
  if (mesh.materials.empty()) mesh.materials.push_back({});
  bool any_uvs = false;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    any_uvs |= scene->mMeshes[m]->HasTextureCoords(0);
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    if (!(scene->mMeshes[m]->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    appendMesh(scene->mMeshes[m], static_cast<float>(options.unit_scale), any_uvs, mesh);
  }
  mesh.validate(path.string());
  return mesh;
}

namespace {

TriangleMesh withColour(const Eigen::Vector3f& colour) {
  TriangleMesh mesh;
  mesh.materials.push_back({colour, -1});
  return mesh;
}

void addTriangle(TriangleMesh& mesh, int a, int b, int c) {
  mesh.triangles.emplace_back(a, b, c);
  mesh.material_ids.push_back(0);
}

}  // namespace

TriangleMesh boxMesh(const Eigen::Vector3f& size, const Eigen::Vector3f& colour) {
  TriangleMesh mesh = withColour(colour);
  const Eigen::Vector3f h = 0.5f * size;
  for (int i = 0; i < 8; ++i) {
    mesh.positions.emplace_back(i & 1 ? h.x() : -h.x(), i & 2 ? h.y() : -h.y(),
                                i & 4 ? h.z() : -h.z());
  }
  // Two triangles a face, counter-clockwise seen from outside.
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    addTriangle(mesh, f[0], f[1], f[2]);
    addTriangle(mesh, f[0], f[2], f[3]);
  }
  return mesh;
}

TriangleMesh cylinderMesh(float radius, float length, int segments, const Eigen::Vector3f& colour) {
  TriangleMesh mesh = withColour(colour);
  segments = std::max(segments, 3);
  for (int side = 0; side < 2; ++side) {
    const float y = side ? 0.5f * length : -0.5f * length;
    for (int i = 0; i < segments; ++i) {
      const float a = 2.0f * static_cast<float>(M_PI) * i / segments;
      mesh.positions.emplace_back(radius * std::cos(a), y, radius * std::sin(a));
    }
  }
  const int centre_left = static_cast<int>(mesh.positions.size());
  mesh.positions.emplace_back(0.0f, -0.5f * length, 0.0f);
  mesh.positions.emplace_back(0.0f, 0.5f * length, 0.0f);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    addTriangle(mesh, i, j, segments + j);
    addTriangle(mesh, i, segments + j, segments + i);
    addTriangle(mesh, centre_left, j, i);
    addTriangle(mesh, centre_left + 1, segments + i, segments + j);
  }
  return mesh;
}

TriangleMesh sphereMesh(float radius, int segments, const Eigen::Vector3f& colour) {
  TriangleMesh mesh = withColour(colour);
  segments = std::max(segments, 4);
  const int rings = segments / 2;
  for (int r = 0; r <= rings; ++r) {
    const float polar = static_cast<float>(M_PI) * r / rings;
    for (int s = 0; s < segments; ++s) {
      const float azimuth = 2.0f * static_cast<float>(M_PI) * s / segments;
      mesh.positions.emplace_back(radius * std::sin(polar) * std::cos(azimuth),
                                  radius * std::sin(polar) * std::sin(azimuth),
                                  radius * std::cos(polar));
    }
  }
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s;
      const int b = r * segments + (s + 1) % segments;
      addTriangle(mesh, a, a + segments, b + segments);
      addTriangle(mesh, a, b + segments, b);
    }
  }
  return mesh;
}

}  // namespace spir
