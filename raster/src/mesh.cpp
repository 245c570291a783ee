#include "spir/raster/mesh.h"

#include "spir/raster/colour.h"
#include "spir/util/file.h"
#include "spir/util/image_header.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <assimp/BaseImporter.h>
#include <assimp/DefaultIOSystem.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>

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
// A file the texture names outside the allowed folders is refused; the
// folders searched are searched only where they are allowed.
std::optional<std::filesystem::path> findTextureFile(const std::string& written,
                                                     const std::string& material,
                                                     const std::filesystem::path& directory,
                                                     const MeshLoadOptions& options) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto exists = [&ec, &options](const fs::path& p) {
    return fs::is_regular_file(p, ec) && outsideAllowedFolders(p, options).empty();
  };
  const fs::path given = texturePath(written);
  if (!given.empty()) {
    const fs::path beside = given.is_absolute() ? given : directory / given;
    if (const std::string refusal = outsideAllowedFolders(beside, options); !refusal.empty()) {
      throw MeshError(directory.string(), "texture: " + refusal);
    }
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
                    const std::filesystem::path& directory, const MeshLoadOptions& options) {
  const std::int64_t max_pixels = options.max_texture_pixels;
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
    // By hand, not cv::cvtColor: this runs in the import's child process,
    // where OpenCV's thread pool (TBB) is not to be used.
    cv::Mat bgr(static_cast<int>(embedded->mHeight), static_cast<int>(embedded->mWidth), CV_8UC3);
    const aiTexel* texel = embedded->pcData;
    for (int y = 0; y < bgr.rows; ++y) {
      for (int x = 0; x < bgr.cols; ++x, ++texel)
        bgr.at<cv::Vec3b>(y, x) = {texel->b, texel->g, texel->r};
    }
    return bgr;
  }
  const std::optional<std::filesystem::path> file =
      findTextureFile(name.C_Str(), material, directory, options);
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

// Assimp's file access held to the allowed folders: a file outside them
// does not exist for the importer, and the first such file it asked for is
// kept, so that the import is refused by name rather than read without it
// (an OBJ without its material library would lose only its colours).
class AllowedFoldersIO : public Assimp::DefaultIOSystem {
 public:
  AllowedFoldersIO(const MeshLoadOptions& options, std::string& refusal)
      : options_(options), refusal_(refusal) {}

  bool Exists(const char* file) const override {
    return allowed(file) && Assimp::DefaultIOSystem::Exists(file);
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    return allowed(file) ? Assimp::DefaultIOSystem::Open(file, mode) : nullptr;
  }

 private:
  bool allowed(const char* file) const {
    const std::string refusal = outsideAllowedFolders(file, options_);
    if (!refusal.empty() && refusal_.empty()) refusal_ = refusal;
    return refusal.empty();
  }

  const MeshLoadOptions& options_;
  std::string& refusal_;
};

// One Assimp import (in the import's child process, importInChild).
struct Import {
  Assimp::Importer importer;
  const aiScene* scene = nullptr;
  std::string refusal;  // a file outside the allowed folders that it asked for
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
                      const std::filesystem::path& directory, const MeshLoadOptions& options,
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
    cv::Mat image = loadTexture(scene, texture, name.C_Str(), directory, options);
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

namespace {

// The import and the mesh made of it: what the child process does.
TriangleMesh importMesh(const std::filesystem::path& path, const std::string& extension,
                        const MeshLoadOptions& options) {
  Import import;
  keepOnlyImportersFor(import.importer, extension);
  // Keep ROS/URDF meshes Z-up, X-forward (Assimp rotates Collada to Y-up).
  import.importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  import.importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                                     aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  if (options.allowed) import.importer.SetIOHandler(new AllowedFoldersIO(options, import.refusal));
  import.scene = import.importer.ReadFile(
      path.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                         aiProcess_SortByPType | aiProcess_PreTransformVertices |
                         aiProcess_ValidateDataStructure);
  if (!import.refusal.empty()) throw MeshError(path.string(), import.refusal);
  checkImported(path, import, options.max_triangles);
  const aiScene* scene = import.scene;

  TriangleMesh mesh;
  for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
    mesh.materials.push_back(
        readMaterial(scene, scene->mMaterials[i], path.parent_path(), options, mesh.textures));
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

// The mesh over the pipe from the child: counts, then the arrays as they
// lie in memory (same host, same build), each texture's size and texels.
template <class T>
void put(std::string& out, const std::vector<T>& v) {
  const std::uint64_t n = v.size();
  out.append(reinterpret_cast<const char*>(&n), sizeof n);
  if (n > 0) out.append(reinterpret_cast<const char*>(v.data()), n * sizeof(T));
}

std::string serialise(const TriangleMesh& mesh) {
  std::string out = "M";
  put(out, mesh.positions);
  put(out, mesh.triangles);
  put(out, mesh.uvs);
  put(out, mesh.material_ids);
  put(out, mesh.materials);
  const std::uint64_t textures = mesh.textures.size();
  out.append(reinterpret_cast<const char*>(&textures), sizeof textures);
  for (const cv::Mat& t : mesh.textures) {
    const std::int32_t size[2] = {t.rows, t.cols};
    out.append(reinterpret_cast<const char*>(size), sizeof size);
    const cv::Mat whole = t.isContinuous() ? t : t.clone();
    out.append(reinterpret_cast<const char*>(whole.data), whole.total() * whole.elemSize());
  }
  return out;
}

class Reader {
 public:
  explicit Reader(const std::string& bytes) : bytes_(bytes) {}
  template <class T>
  void get(std::vector<T>& v) {
    std::uint64_t n = 0;
    take(&n, sizeof n);
    if (n > (bytes_.size() - at_) / sizeof(T)) throw std::runtime_error("short");
    v.resize(n);
    take(v.data(), n * sizeof(T));
  }
  void take(void* to, std::size_t n) {
    if (n == 0) return;  // an empty vector's data() may be null
    if (n > bytes_.size() - at_) throw std::runtime_error("short");
    std::memcpy(to, bytes_.data() + at_, n);
    at_ += n;
  }

 private:
  const std::string& bytes_;
  std::size_t at_ = 1;
};

TriangleMesh deserialise(const std::string& bytes) {
  TriangleMesh mesh;
  Reader in(bytes);
  in.get(mesh.positions);
  in.get(mesh.triangles);
  in.get(mesh.uvs);
  in.get(mesh.material_ids);
  in.get(mesh.materials);
  std::uint64_t textures = 0;
  in.take(&textures, sizeof textures);
  for (std::uint64_t i = 0; i < textures; ++i) {
    std::int32_t size[2] = {0, 0};
    in.take(size, sizeof size);
    if (size[0] < 0 || size[1] < 0 || size[0] > 16384 || size[1] > 16384) {
      throw std::runtime_error("short");
    }
    cv::Mat t(size[0], size[1], CV_8UC3);
    in.take(t.data, t.total() * t.elemSize());
    mesh.textures.push_back(t);
  }
  return mesh;
}

// The child: the import, its mesh or its MeshError's message down the pipe,
// then _exit (no destructors or atexit handlers of the parent's copy run).
[[noreturn]] void runChild(int fd, const std::filesystem::path& path, const std::string& extension,
                           const MeshLoadOptions& options) {
  cv::setNumThreads(0);  // OpenCV's TBB pool belongs to the parent: run serially
  std::string reply;
  try {
    reply = serialise(importMesh(path, extension, options));
  } catch (const MeshError& e) {  // its source and problem, as they were
    reply = "E" + e.source() + '\0' + e.problem();
  } catch (const std::exception& e) {
    reply = "E" + path.string() + '\0' + e.what();
  }
  std::size_t sent = 0;
  while (sent < reply.size()) {
    const ssize_t n = ::write(fd, reply.data() + sent, reply.size() - sent);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) ::_exit(2);
    sent += static_cast<std::size_t>(n);
  }
  ::_exit(0);
}

// All the child sends, until it closes its end (true) or `seconds` pass (false).
bool readReply(int fd, double seconds, std::string& reply) {
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(seconds));
  char buffer[1 << 16];
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready < 0 && errno != EINTR) return false;
    if (ready <= 0) continue;
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return true;  // the child closed its end: it is done
    reply.append(buffer, static_cast<std::size_t>(n));
  }
}

// The import in a child process, which is killed at the deadline: an
// importer that loops (Assimp's Collada one does on some damaged files, and
// cannot be interrupted) costs only the child, and its memory goes with it.
TriangleMesh importInChild(const std::filesystem::path& path, const std::string& extension,
                           const MeshLoadOptions& options) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw MeshError(path.string(), std::string("cannot start the import: ") + std::strerror(errno));
  }
  const pid_t child = ::fork();
  if (child < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw MeshError(path.string(), std::string("cannot start the import: ") + std::strerror(errno));
  }
  if (child == 0) {
    ::close(fds[0]);
    runChild(fds[1], path, extension, options);
  }
  ::close(fds[1]);
  std::string reply;
  const bool finished = readReply(fds[0], options.max_seconds, reply);
  ::close(fds[0]);
  if (!finished) ::kill(child, SIGKILL);
  int status = 0;
  while (::waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (!finished) {
    throw MeshError(path.string(), "the import did not finish within " +
                                       std::to_string(static_cast<int>(options.max_seconds)) +
                                       " s (a damaged file?); its process was stopped");
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || reply.empty()) {
    throw MeshError(path.string(),
                    "the import's process failed (" +
                        (WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                             : "exit " + std::to_string(WEXITSTATUS(status))) +
                        ")");
  }
  if (reply[0] == 'E') {
    const std::size_t split = reply.find('\0');
    if (split == std::string::npos) throw MeshError(path.string(), reply.substr(1));
    throw MeshError(reply.substr(1, split - 1), reply.substr(split + 1));
  }
  try {
    return deserialise(reply);
  } catch (const std::runtime_error&) {
    throw MeshError(path.string(), "the import's process sent a mesh cut short");
  }
}

}  // namespace

std::string outsideAllowedFolders(const std::filesystem::path& file,
                                  const MeshLoadOptions& options) {
  if (!options.allowed) return "";
  std::string folders;
  for (const std::filesystem::path& folder : options.allowed->folders) {
    if (isInsideFolder(file, folder, options.allowed->follow_links)) return "";
    folders.append(folders.empty() ? "" : ", ").append(folder.string());
  }
  std::string refusal = "'";
  refusal.append(file.string()).append("' lies outside the folders its files may come from: ");
  return refusal.append(folders.empty() ? "none" : folders);
}

TriangleMesh loadMesh(const std::filesystem::path& path, const MeshLoadOptions& options) {
  if (const std::string refusal = outsideAllowedFolders(path, options); !refusal.empty()) {
    throw MeshError(path.string(), refusal);
  }
  const std::string extension = checkBeforeImport(path, options);
  TriangleMesh mesh = importInChild(path, extension, options);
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
