#include "spir/raster/mesh.h"
#include "spir/raster/ray_caster.h"
#include "spir/raster/robot_model.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <opencv2/imgcodecs.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <random>

namespace spir {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = test::scratchPath("spir_mesh_test");
  std::filesystem::create_directories(dir);
  return dir / name;
}

std::filesystem::path writeFile(const std::string& name, const std::string& text) {
  const auto path = scratch(name);
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const MeshError& e) {
    return e.what();
  }
  return "(no error)";
}

// A unit square in z = 0 as two triangles, with a red material.
constexpr const char* kObj =
    "mtllib square.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
    "usemtl red\nf 1 2 3\nf 1 3 4\n";
constexpr const char* kMtl = "newmtl red\nKd 1.0 0.0 0.0\n";

TEST(Mesh, PrimitivesAreClosedAndSized) {
  const TriangleMesh box = boxMesh({2, 1, 0.5f}, {1, 0, 0});
  EXPECT_EQ(box.triangleCount(), 12u);
  EXPECT_TRUE(box.bounds().min().isApprox(Eigen::Vector3f(-1, -0.5f, -0.25f)));
  EXPECT_TRUE(box.bounds().max().isApprox(Eigen::Vector3f(1, 0.5f, 0.25f)));
  const TriangleMesh wheel = cylinderMesh(0.2f, 0.1f, 24, {0, 0, 0});
  EXPECT_EQ(wheel.triangleCount(), 96u);
  EXPECT_NEAR(wheel.bounds().max().y(), 0.05f, 1e-6);
  EXPECT_NEAR(wheel.bounds().max().x(), 0.2f, 1e-6);
  // Every box face points outwards: the signed volume is positive.
  double volume = 0.0;
  for (const auto& t : box.triangles) {
    volume += box.positions[t[0]].cast<double>().dot(
                  box.positions[t[1]].cast<double>().cross(box.positions[t[2]].cast<double>())) /
              6.0;
  }
  EXPECT_NEAR(volume, 1.0, 1e-6);
  box.validate("box");
}

TEST(Mesh, LoadsObjWithMaterialsAndUnitScale) {
  writeFile("square.mtl", kMtl);
  const auto path = writeFile("square.obj", kObj);
  const TriangleMesh mesh = loadMesh(path);
  EXPECT_EQ(mesh.triangleCount(), 2u);
  ASSERT_FALSE(mesh.materials.empty());
  EXPECT_NEAR(mesh.materials[mesh.material_ids[0]].diffuse.x(), 1.0f, 1e-6);
  EXPECT_NEAR(mesh.materials[mesh.material_ids[0]].diffuse.y(), 0.0f, 1e-6);
  const TriangleMesh mm = loadMesh(path, {0.001});
  EXPECT_NEAR(mm.bounds().max().x(), 0.001f, 1e-9);
}

TEST(Mesh, LoadsStlAndPly) {
  const auto stl = writeFile("tri.stl",
                             "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 2 0 0\n"
                             "vertex 0 3 0\nendloop\nendfacet\nendsolid t\n");
  const TriangleMesh a = loadMesh(stl);
  EXPECT_EQ(a.triangleCount(), 1u);
  EXPECT_NEAR(a.bounds().max().y(), 3.0f, 1e-6);
  const auto ply = writeFile("tri.ply",
                             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                             "property float y\nproperty float z\nelement face 1\n"
                             "property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n"
                             "0 1 1\n3 0 1 2\n");
  // Refused since the mesh fuzz target made Assimp's PLY importer loop for
  // ever on a damaged file: only the formats robots are described in load.
  EXPECT_NE(errorOf([&] { loadMesh(ply); }).find("mesh format '.ply' is not accepted"),
            std::string::npos);
  const auto upper = writeFile("TRI.STL",
                               "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                               "vertex 2 0 0\nvertex 0 3 0\nendloop\nendfacet\nendsolid t\n");
  EXPECT_EQ(loadMesh(upper).triangleCount(), 1u);
}

// A minimal glTF 2.0 file: one triangle, its buffer embedded as base64.
TEST(Mesh, LoadsGltfWithBaseColour) {
  // 3 float3 positions (36 bytes) then 3 uint16 indices (6 bytes, padded to 8).
  const std::string buffer_b64 = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";
  const std::string gltf = R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
 "nodes":[{"mesh":0}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1,"material":0}]}],
 "materials":[{"pbrMetallicRoughness":{"baseColorFactor":[0.0,1.0,0.0,1.0]}}],
 "buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" +
                           buffer_b64 + R"("}],
 "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
              {"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}]})";
  const TriangleMesh mesh = loadMesh(writeFile("tri.gltf", gltf));
  EXPECT_EQ(mesh.triangleCount(), 1u);
  const Material& m = mesh.materials[mesh.material_ids[0]];
  EXPECT_NEAR(m.diffuse.y(), 1.0f, 1e-6);
  EXPECT_NEAR(m.diffuse.x(), 0.0f, 1e-6);
}

// Textures as users' files hold them. A 2 x 2 texture whose quadrants are
// distinct, on a unit square whose uvs span it.
cv::Mat quadrantTexture() {
  cv::Mat t(2, 2, CV_8UC3);
  t.at<cv::Vec3b>(0, 0) = {255, 0, 0};
  t.at<cv::Vec3b>(0, 1) = {0, 255, 0};
  t.at<cv::Vec3b>(1, 0) = {0, 0, 255};
  t.at<cv::Vec3b>(1, 1) = {255, 255, 255};
  return t;
}

void expectQuadrantTexture(const TriangleMesh& mesh, const std::string& what) {
  ASSERT_EQ(mesh.textures.size(), 1u) << what;
  const Material& m = mesh.materials[mesh.material_ids.at(0)];
  EXPECT_EQ(m.texture, 0) << what;
  EXPECT_EQ(mesh.uvs.size(), mesh.positions.size()) << what;
  const cv::Mat& t = mesh.textures[0];
  ASSERT_EQ(t.size(), cv::Size(2, 2)) << what;
  EXPECT_EQ(cv::norm(t, quadrantTexture(), cv::NORM_INF), 0.0) << what;
}

std::string base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const auto at = [&](std::size_t j) {
      return j < bytes.size() ? static_cast<unsigned char>(bytes[j]) : 0u;
    };
    const unsigned v = at(i) << 16 | at(i + 1) << 8 | at(i + 2);
    out += k[v >> 18 & 63];
    out += k[v >> 12 & 63];
    out += i + 1 < bytes.size() ? k[v >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? k[v & 63] : '=';
  }
  return out;
}

// A textured unit square as glTF; `image` is the images[0] entry.
std::string texturedGltf(const std::string& image) {
  std::string buffer;
  const auto put = [&buffer](const auto& value) {
    buffer.append(reinterpret_cast<const char*>(&value), sizeof value);
  };
  for (float p : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 1.f, 1.f, 0.f, 0.f, 1.f, 0.f}) put(p);  // 48 B
  for (float t : {0.f, 1.f, 1.f, 1.f, 1.f, 0.f, 0.f, 0.f}) put(t);                      // 32 B
  for (std::uint16_t i : {0, 1, 2, 0, 2, 3}) put(i);                                    // 12 B
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0,"TEXCOORD_0":1},"indices":2,"material":0}]}],
 "materials":[{"name":"checker","pbrMetallicRoughness":{"baseColorTexture":{"index":0}}}],
 "textures":[{"source":0}],"images":[)" +
         image + R"(],
 "buffers":[{"byteLength":92,"uri":"data:application/octet-stream;base64,)" +
         base64(buffer) +
         R"("}],
 "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":32},
                {"buffer":0,"byteOffset":80,"byteLength":12}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,0]},
              {"bufferView":1,"componentType":5126,"count":4,"type":"VEC2"},
              {"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}]})";
}

TEST(Mesh, TexturesLoadFromEveryPlaceFormatsKeepThem) {
  std::vector<std::uint8_t> png;
  cv::imencode(".png", quadrantTexture(), png);
  const std::string png_bytes(png.begin(), png.end());
  const auto dir = scratch("textured");
  std::filesystem::create_directories(dir / "textures");
  std::ofstream(dir / "textures/checker.png", std::ios::binary) << png_bytes;
  std::ofstream(dir / "my texture.png", std::ios::binary) << png_bytes;

  // glTF: embedded as a data URI, and an external file named by a URI.
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
  };
  expectQuadrantTexture(
      loadMesh(write("embedded.gltf", texturedGltf(R"({"uri":"data:image/png;base64,)" +
                                                   base64(png_bytes) + "\"}"))),
      "glTF, embedded");
  expectQuadrantTexture(loadMesh(write("uri.gltf", texturedGltf(R"({"uri":"my%20texture.png"})"))),
                        "glTF, a URI with an escaped space");
  // OBJ: a relative path with Windows separators, an author's absolute path
  // (found by its file name under textures/), and only the material's name.
  const std::string obj_body =
      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n"
      "usemtl checker\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
  write("relative.mtl", "newmtl checker\nKd 1 1 1\nmap_Kd textures\\checker.png\n");
  expectQuadrantTexture(loadMesh(write("relative.obj", "mtllib relative.mtl\n" + obj_body)),
                        "OBJ, textures\\checker.png");
  write("absolute.mtl", "newmtl checker\nKd 1 1 1\nmap_Kd C:/Users/artist/rover/checker.png\n");
  expectQuadrantTexture(loadMesh(write("absolute.obj", "mtllib absolute.mtl\n" + obj_body)),
                        "OBJ, an absolute path from another machine");
  write("renamed.mtl", "newmtl checker\nKd 1 1 1\nmap_Kd lost_in_export.tga\n");
  expectQuadrantTexture(loadMesh(write("renamed.obj", "mtllib renamed.mtl\n" + obj_body)),
                        "OBJ, found by the material's name");
  // A texture that is nowhere leaves the material's colour, not an error.
  write("missing.mtl", "newmtl plain\nKd 0.5 0.5 0.5\nmap_Kd nowhere.png\n");
  const TriangleMesh plain = loadMesh(write(
      "missing.obj", "mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl plain\nf 1 2 3\n"));
  EXPECT_TRUE(plain.textures.empty());
  EXPECT_EQ(plain.materials[plain.material_ids[0]].texture, -1);
}

// A texture's header is read before it is decoded: one that claims 30000 x
// 30000 pixels in a few bytes (2.6 GB decoded, for the whole run) is refused
// by its size, in a file beside an OBJ and embedded in a glTF alike.
TEST(Mesh, ATextureBeyondThePixelBudgetIsRefusedBeforeItIsDecoded) {
  std::string huge = "\x89PNG\r\n\x1a\n";
  huge += std::string("\0\0\0\x0dIHDR", 8);
  for (const std::uint32_t side : {30000u, 30000u}) {
    for (int shift = 24; shift >= 0; shift -= 8) huge += static_cast<char>((side >> shift) & 0xFF);
  }
  huge += std::string("\x08\x02\0\0\0", 5) + std::string(64, '\0');
  const auto dir = scratch("huge_texture");
  std::filesystem::create_directories(dir);
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name, std::ios::binary) << text;
    return dir / name;
  };
  write("huge.png", huge);
  write("huge.mtl", "newmtl huge\nKd 1 1 1\nmap_Kd huge.png\n");
  const auto obj = write("huge.obj",
                         "mtllib huge.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
                         "usemtl huge\nf 1/1 2/2 3/3\n");
  const auto refusal = [](const std::filesystem::path& path) {
    try {
      loadMesh(path);
    } catch (const MeshError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  EXPECT_NE(refusal(obj).find("texture: 30000x30000 pixels (png header), beyond the budget"),
            std::string::npos)
      << refusal(obj);
  const auto gltf =
      write("huge.gltf", texturedGltf(R"({"uri":"data:image/png;base64,)" + base64(huge) + "\"}"));
  EXPECT_NE(refusal(gltf).find("30000x30000 pixels"), std::string::npos) << refusal(gltf);
  // Within a smaller budget of the caller's, a real texture is refused too.
  std::vector<std::uint8_t> png;
  cv::imencode(".png", quadrantTexture(), png);
  write("small.png", std::string(png.begin(), png.end()));
  write("small.mtl", "newmtl small\nKd 1 1 1\nmap_Kd small.png\n");
  const auto small = write("small.obj",
                           "mtllib small.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
                           "usemtl small\nf 1/1 2/2 3/3\n");
  MeshLoadOptions tight;
  tight.max_texture_pixels = 3;  // the 2 x 2 texture has 4
  EXPECT_THROW(loadMesh(small, tight), MeshError);
  EXPECT_EQ(loadMesh(small).textures.size(), 1u);
}

// The texture is what the ray caster draws: the square seen face on shows
// its four quadrants where the uvs put them (v up, image rows down).
TEST(Mesh, TheRayCasterDrawsTheTexture) {
  std::vector<std::uint8_t> png;
  cv::imencode(".png", quadrantTexture(), png);
  const auto dir = scratch("textured_render");
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "checker.png", std::ios::binary)
      .write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  std::ofstream(dir / "quad.gltf") << texturedGltf(R"({"uri":"checker.png"})");
  RayCaster caster(meshRobotModel(loadMesh(dir / "quad.gltf"), "quad"));
  // Looking down -z at the square in z = 0 from 2 m: camera x = model x,
  // camera y (down) = model -y.
  Eigen::Isometry3d robot_T_camera = Eigen::Isometry3d::Identity();
  robot_T_camera.linear() = Eigen::Vector3d(1, -1, -1).asDiagonal();
  robot_T_camera.translation() = Eigen::Vector3d(0.5, 0.5, 2.0);
  const CameraModel camera = CameraModel::fromVerticalFov(64, 64, 0.6);
  ShadingSettings shading;
  shading.ambient = 1.0f;  // the albedo as it is
  shading.antialias = false;
  RobotLayer layer;
  caster.render(camera, robot_T_camera, shading, layer);
  const int c = 32, d = 6;  // quadrant centres 6 px off the image centre
  // Top-left of the view (model x < 0.5, y > 0.5) is uv (0..0.5, 0.5..1):
  // the texture's top-left texel, blue in BGR {255, 0, 0}.
  EXPECT_EQ(layer.colour.at<cv::Vec3b>(c - d, c - d), cv::Vec3b(255, 0, 0));
  EXPECT_EQ(layer.colour.at<cv::Vec3b>(c - d, c + d), cv::Vec3b(0, 255, 0));
  EXPECT_EQ(layer.colour.at<cv::Vec3b>(c + d, c - d), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(layer.colour.at<cv::Vec3b>(c + d, c + d), cv::Vec3b(255, 255, 255));
}

TEST(Mesh, BadFilesGiveClearErrors) {
  EXPECT_EQ(errorOf([] { loadMesh("/nonexistent/robot.stl"); }),
            "/nonexistent/robot.stl: no such file");
  const auto empty = writeFile("empty.obj", "");
  EXPECT_NE(errorOf([&] { loadMesh(empty); }).find(empty.string() + ": "), std::string::npos);
  const auto garbage = writeFile("garbage.stl", std::string("\x01\x02\x03\xff\xfe solid?", 12));
  const std::string g = errorOf([&] { loadMesh(garbage); });
  EXPECT_NE(g.find(garbage.string()), std::string::npos) << g;
  const auto points = writeFile("points.obj", "v 0 0 0\nv 1 0 0\n");
  EXPECT_NE(errorOf([&] { loadMesh(points); }).find(points.string()), std::string::npos);
  const auto unknown = writeFile("robot.xyz123", "hello");
  EXPECT_NE(errorOf([&] { loadMesh(unknown); }).find("mesh format '.xyz123' is not accepted"),
            std::string::npos);
  const auto bad_index = writeFile("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  EXPECT_NE(errorOf([&] { loadMesh(bad_index); }).find(bad_index.string()), std::string::npos);
  EXPECT_NE(errorOf([&] { loadMesh(writeFile("square.obj", kObj), {-1.0}); }).find("unit scale"),
            std::string::npos);
}

// A 10M-face OBJ took 55 s and 3.4 GB; budgets refuse
// such a file by its size before reading it, or by its triangle count.
// Found by the mesh fuzz target: this damaged Collada file makes Debian's
// Assimp 5.2 loop for ever. The import is given up at the deadline.
TEST(Mesh, AnImportThatDoesNotEndIsGivenUp) {
  MeshLoadOptions options;
  options.max_seconds = 1.0;
  const auto started = std::chrono::steady_clock::now();
  const std::string error =
      errorOf([&] { loadMesh(std::string(SPIR_TEST_DATA_DIR) + "/collada_hang.dae", options); });
  const double took =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_NE(error.find("the import did not finish within 1 s"), std::string::npos) << error;
  EXPECT_LT(took, 30.0);  // the deadline, not the hang (generous: a loaded machine)
  // A good file still loads with the same deadline.
  EXPECT_EQ(loadMesh(writeFile("ok.stl",
                               "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                               "vertex 2 0 0\nvertex 0 3 0\nendloop\nendfacet\nendsolid t\n"),
                     options)
                .triangleCount(),
            1u);
}

// Resident memory of this process, MiB (/proc/self/status).
double residentMiB() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return 0.0;
}

// The import runs in a child process that is killed at the deadline: the
// looping importer's memory goes with it (in a thread, abandoned, it went on
// allocating: 3.1 GB before std::bad_alloc). Here its process is gone and
// this one has not grown, seconds after the deadline.
TEST(Mesh, ALoopingImportCostsOnlyItsOwnProcess) {
  MeshLoadOptions options;
  options.max_seconds = 1.0;
  const double before = residentMiB();
  const std::string error =
      errorOf([&] { loadMesh(std::string(SPIR_TEST_DATA_DIR) + "/collada_hang.dae", options); });
  EXPECT_NE(error.find("its process was stopped"), std::string::npos) << error;
  // $SPIR_LOOPING_IMPORT_WAIT seconds (3 by default; the closing note's
  // figure waited 60).
  const char* wait = std::getenv("SPIR_LOOPING_IMPORT_WAIT");
  std::this_thread::sleep_for(std::chrono::duration<double>(wait ? std::atof(wait) : 3.0));
  const double after = residentMiB();
  std::printf("resident memory: %.1f MiB before the import, %.1f MiB after its deadline\n", before,
              after);
  EXPECT_LT(after - before, 64.0) << before << " MiB before, " << after << " MiB after";
  // No child is left: waitpid reaped it, and none other is running.
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
}

// Found by the mesh fuzz target: Assimp tries all its importers on a file the
// extension's importers decline, so a ".gltf" holding Collada reached the
// Collada importer (and this file would have looped there until the
// deadline). Only the extension's importers see the file.
TEST(Mesh, OnlyTheExtensionsImportersReadTheFile) {
  std::ifstream hang(std::string(SPIR_TEST_DATA_DIR) + "/collada_hang.dae", std::ios::binary);
  const std::string collada((std::istreambuf_iterator<char>(hang)), {});
  ASSERT_FALSE(collada.empty());
  MeshLoadOptions options;
  options.max_seconds = 20.0;
  for (const char* name : {"collada.gltf", "collada.glb", "collada.obj", "collada.stl"}) {
    const auto path = writeFile(name, collada);
    const std::string error = errorOf([&] { loadMesh(path, options); });
    EXPECT_EQ(error.find("did not finish"), std::string::npos) << error;
    EXPECT_NE(error.find(path.string() + ": "), std::string::npos) << error;
  }
}

TEST(Mesh, BudgetsBoundFileSizeAndTriangles) {
  std::string grid;
  for (int i = 0; i < 60; ++i)
    grid += "v " + std::to_string(i) + " 0 0\nv " + std::to_string(i) + " 1 0\n";
  for (int i = 0; i + 1 < 60; ++i) {
    const int a = 2 * i + 1;
    grid += "f " + std::to_string(a) + " " + std::to_string(a + 2) + " " + std::to_string(a + 1) +
            "\nf " + std::to_string(a + 1) + " " + std::to_string(a + 2) + " " +
            std::to_string(a + 3) + "\n";
  }
  const auto strip = writeFile("strip.obj", grid);  // 118 triangles
  EXPECT_EQ(loadMesh(strip).triangleCount(), 118u);
  MeshLoadOptions tight;
  tight.max_triangles = 100;
  EXPECT_NE(
      errorOf([&] { loadMesh(strip, tight); }).find("118 triangles, beyond the budget of 100"),
      std::string::npos);
  tight = MeshLoadOptions{};
  tight.max_bytes = 1000;
  EXPECT_NE(errorOf([&] { loadMesh(strip, tight); }).find("larger than the 1000-byte limit"),
            std::string::npos);
}

// A binary STL: 80-byte header, the declared triangle count, 50 bytes a
// triangle (normal, three vertices, attribute).
std::string binaryStl(int triangles, std::uint32_t declared) {
  std::string bytes(80, ' ');
  bytes.append(reinterpret_cast<const char*>(&declared), 4);
  for (int t = 0; t < triangles; ++t) {
    const float values[12] = {0, 0, 1, float(t), 0, 0, float(t) + 1, 0, 0, float(t), 1, 0};
    bytes.append(reinterpret_cast<const char*>(values), sizeof values);
    bytes.append(2, '\0');
  }
  return bytes;
}

// A binary STL's declared count is checked in 64 bits before Assimp sees the
// file: Assimp compares `count * 50 + 84` with the size in 32 bits to tell
// binary from ASCII, and 2^31 + 2 triangles in a 184-byte file pass that
// comparison. A count over the budget is refused before the import.
TEST(Mesh, ABinaryStlsDeclaredCountIsCheckedBeforeTheImport) {
  const auto good = writeFile("two.stl", binaryStl(2, 2));
  EXPECT_EQ(loadMesh(good).triangleCount(), 2u);
  const std::uint32_t wraps = (1u << 31) + 2;
  ASSERT_EQ(static_cast<std::uint32_t>(84 + 50u * wraps), 184u);  // what Assimp computes
  const auto lying = writeFile("lying.stl", binaryStl(2, wraps));
  EXPECT_EQ(errorOf([&] { loadMesh(lying); }),
            lying.string() +
                ": the binary STL header declares 2147483650 triangles (107374182584 bytes) in a "
                "file of 184 bytes");
  MeshLoadOptions tight;
  tight.max_triangles = 1;
  EXPECT_EQ(errorOf([&] { loadMesh(good, tight); }),
            good.string() + ": 2 triangles, beyond the budget of 1");
  // An ASCII STL is not taken for binary.
  EXPECT_EQ(loadMesh(writeFile("ascii.stl",
                               "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n"
                               "vertex 2 0 0\nvertex 0 3 0\nendloop\nendfacet\nendsolid t\n"))
                .triangleCount(),
            1u);
}

TEST(RobotModel, DefaultUgvHasFourWheelsAndSteersOnlyTheFront) {
  const RobotModel model = defaultRobotModel();
  int wheels = 0;
  for (const RobotPart& part : model.parts) wheels += part.role != PartRole::kBody;
  EXPECT_EQ(wheels, 4);
  const Eigen::AlignedBox3d b = model.bounds();
  EXPECT_NEAR(b.min().z(), 0.0, 1e-6);  // wheels on the ground
  EXPECT_NEAR(b.max().z(), 0.7, 1e-6);
  const auto rest = steeredPartTransforms(model, 0.0, 0.0);
  const auto steered = steeredPartTransforms(model, 0.3, 0.25);
  for (std::size_t i = 0; i < model.parts.size(); ++i) {
    const bool front = model.parts[i].role == PartRole::kFrontLeftWheel ||
                       model.parts[i].role == PartRole::kFrontRightWheel;
    EXPECT_EQ(rest[i].isApprox(steered[i]), !front) << model.parts[i].name;
    EXPECT_TRUE(steered[i].translation().isApprox(rest[i].translation()));
  }
}

TEST(RobotModel, HuskyUrdfLoadsWholeWithTheRightGeometry) {
  SPIR_REQUIRE_SHARED_DATA("husky/urdf/husky.urdf");
  const auto husky = test::sharedData() / "husky";
  UrdfOptions options;
  options.packages = {{"husky_description", husky}};
  const RobotModel model = loadUrdfModel(husky / "urdf/husky.urdf", options);
  // The data README: base_link 7,260, top_chassis 16,208, wheel 25,104 (x4),
  // user_rail 7,844, bumper 2,050, top_plate 28: about 134k in all.
  std::size_t expected = 0;
  for (const RobotPart& part : model.parts) expected += model.meshes[part.mesh].triangleCount();
  EXPECT_EQ(model.triangleCount(), expected);
  EXPECT_GT(model.triangleCount(), 130000u);
  EXPECT_LT(model.triangleCount(), 140000u);
  std::size_t wheel_triangles = 0;
  int wheels = 0;
  for (const RobotPart& part : model.parts) {
    if (part.role == PartRole::kBody) continue;
    ++wheels;
    wheel_triangles = model.meshes[part.mesh].triangleCount();
    // Wheel joints at (+-0.256, +-0.2854) and, in base_footprint, at the wheel radius.
    EXPECT_NEAR(std::abs(part.robot_T_part.translation().x()), 0.256, 1e-6) << part.name;
    EXPECT_NEAR(std::abs(part.robot_T_part.translation().y()), 0.2854, 1e-6) << part.name;
    EXPECT_NEAR(part.robot_T_part.translation().z(), 0.1651, 1e-5) << part.name;
  }
  EXPECT_EQ(wheels, 4);
  EXPECT_EQ(wheel_triangles, 25104u);
  // Meshes are loaded once: the wheel mesh is shared by the four wheels.
  EXPECT_LT(model.meshes.size(), model.parts.size());
  // Per-mesh counts from the data README. The bumper is listed at 2,050; Assimp
  // reads 2,028 (it drops degenerate faces while triangulating).
  const std::map<std::string, std::size_t> counts{{"base_link", 7260},
                                                  {"top_chassis_link", 16208},
                                                  {"user_rail_link", 7844},
                                                  {"top_plate_link", 28},
                                                  {"front_bumper_link", 2028}};
  for (const RobotPart& part : model.parts) {
    if (counts.count(part.name)) {
      EXPECT_EQ(model.meshes[part.mesh].triangleCount(), counts.at(part.name)) << part.name;
    }
  }
  // Z-up kept (no Y-up rotation): the robot stands on the ground, about 0.4 m
  // tall. The tyre mesh is 0.356 m across against the nominal 0.1651 m radius,
  // so its tread reaches 1.27 cm below base_footprint (measured).
  const Eigen::AlignedBox3d b = model.bounds();
  EXPECT_NEAR(b.min().z(), -0.0127, 0.002);
  EXPECT_GT(b.max().z(), 0.35);
  EXPECT_LT(b.max().z(), 0.6);
  EXPECT_GT(b.sizes().x(), b.sizes().z());
}

// The projected extent of a model's outline against that of every vertex,
// from cameras all around it at 0.8 to 20 m: the worst difference in rows
// and columns, over the vertices' extent.
double worstOutlineShortfall(const RobotModel& model) {
  const std::vector<Eigen::Vector3d> outline = outlinePoints(model);
  EXPECT_GT(outline.size(), 7u);
  EXPECT_LE(outline.size(), 512u);
  const CameraModel camera = CameraModel::fromVerticalFov(640, 480, 1.0);
  const Eigen::Vector3d centre = model.bounds().center();
  std::mt19937 random(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst = 0.0;
  for (int view = 0; view < 200; ++view) {
    const double yaw = 2.0 * M_PI * unit(random);
    const double range = 0.8 + 19.2 * unit(random) * unit(random);
    const double height = 0.2 + 2.0 * unit(random);
    const Eigen::Vector3d eye =
        centre + Eigen::Vector3d(range * std::cos(yaw), range * std::sin(yaw), height);
    // Optical z towards the model's centre, x to the right, y down.
    const Eigen::Vector3d z = (centre - eye).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Isometry3d world_T_camera = Eigen::Isometry3d::Identity();
    world_T_camera.linear() << x, y, z;
    world_T_camera.translation() = eye;
    const Eigen::Isometry3d camera_T_world = world_T_camera.inverse();
    Eigen::AlignedBox2d all;
    bool in_front = true;
    for (const RobotPart& part : model.parts) {
      for (const Eigen::Vector3f& v : model.meshes[part.mesh].positions) {
        const auto p = camera.project(camera_T_world * (part.robot_T_part * v.cast<double>()));
        if (!p) in_front = false;
        if (p) all.extend(*p);
      }
    }
    if (!in_front) continue;
    Eigen::AlignedBox2d hull;
    for (const Eigen::Vector3d& v : outline) hull.extend(*camera.project(camera_T_world * v));
    EXPECT_TRUE(all.contains(hull.min()) &&
                all.contains(hull.max()));  // outline points are vertices
    const Eigen::Vector2d size = all.sizes();
    worst = std::max({worst, (size.y() - hull.sizes().y()) / size.y(),
                      (size.x() - hull.sizes().x()) / size.x()});
  }
  return worst;
}

TEST(RobotModel, OutlineSpansWhatEveryVertexSpans) {
  const double worst = worstOutlineShortfall(defaultRobotModel());
  std::printf("default UGV: the outline's extent falls short of the vertices' by at most %.4f %%\n",
              100.0 * worst);
  EXPECT_LT(worst, 0.005);
  // A model without vertices has no outline.
  RobotModel empty;
  EXPECT_TRUE(outlinePoints(empty).empty());
}

TEST(RobotModel, HuskyOutlineSpansWhatEveryVertexSpans) {
  SPIR_REQUIRE_SHARED_DATA("husky/urdf/husky.urdf");
  const auto husky = test::sharedData() / "husky";
  UrdfOptions options;
  options.packages = {{"husky_description", husky}};
  const double worst = worstOutlineShortfall(loadUrdfModel(husky / "urdf/husky.urdf", options));
  std::printf("Husky: the outline's extent falls short of the vertices' by at most %.4f %%\n",
              100.0 * worst);
  EXPECT_LT(worst, 0.005);
}

TEST(RobotModel, UrdfErrorsNameTheFileAndLink) {
  const auto urdf = writeFile("broken.urdf",
                              "<robot name='r'><link name='base'><visual><geometry>"
                              "<mesh filename='package://nowhere/m.stl'/></geometry></visual>"
                              "</link></robot>");
  EXPECT_NE(errorOf([&] { loadUrdfModel(urdf); }).find("link 'base': package 'nowhere'"),
            std::string::npos);
  const auto missing = writeFile("missing.urdf",
                                 "<robot name='r'><link name='base'><visual><geometry>"
                                 "<mesh filename='no_such_mesh.stl'/></geometry></visual>"
                                 "</link></robot>");
  EXPECT_NE(errorOf([&] { loadUrdfModel(missing); }).find("no_such_mesh.stl: no such file"),
            std::string::npos);
  // A cycle (root -> a -> b -> c -> a) walked forever.
  const auto cyclic = writeFile(
      "cyclic.urdf",
      "<robot name='r'><link name='root'/><link name='a'/><link name='b'/><link name='c'/>"
      "<joint name='j0' type='fixed'><parent link='root'/><child link='a'/></joint>"
      "<joint name='j1' type='fixed'><parent link='a'/><child link='b'/></joint>"
      "<joint name='j2' type='fixed'><parent link='b'/><child link='c'/></joint>"
      "<joint name='j3' type='fixed'><parent link='c'/><child link='a'/></joint></robot>");
  const std::string cycle = errorOf([&] { loadUrdfModel(cyclic); });
  EXPECT_NE(cycle.find("the joints form a cycle at link 'a'"), std::string::npos) << cycle;
  std::string chain = "<robot name='r'><link name='l0'/>";
  for (int i = 1; i <= 20; ++i) {
    chain += "<link name='l" + std::to_string(i) + "'/><joint name='j" + std::to_string(i) +
             "' type='fixed'><parent link='l" + std::to_string(i - 1) + "'/><child link='l" +
             std::to_string(i) + "'/></joint>";
  }
  const auto long_chain = writeFile("chain.urdf", chain + "</robot>");
  UrdfOptions small;
  small.max_links = 10;
  EXPECT_NE(errorOf([&] { loadUrdfModel(long_chain, small); }).find("more than 10 links"),
            std::string::npos);
  small.max_bytes = 100;
  EXPECT_NE(errorOf([&] {
              loadUrdfModel(long_chain, small);
            }).find("the URDF: larger than the 100-byte limit"),
            std::string::npos);
  const auto malformed = writeFile("malformed.urdf", "<robot name='r'><link name=");
  EXPECT_NE(errorOf([&] { loadUrdfModel(malformed); }).find("not a valid URDF"), std::string::npos);
  // Found by the URDF fuzz target: a UTF-8 lead byte at the very end made
  // TinyXML read past its buffer (ASan: heap-buffer-overflow).
  const auto cut = writeFile("cut.urdf", "<robot name='r'><link name='base'/></robot>\xf0");
  EXPECT_NE(errorOf([&] { loadUrdfModel(cut); }).find("cut.urdf: not UTF-8 text"),
            std::string::npos);
  const auto primitives = writeFile("primitives.urdf",
                                    "<robot name='r'><link name='base'><visual><geometry>"
                                    "<box size='1 2 3'/></geometry></visual><visual>"
                                    "<origin xyz='0 0 1'/><geometry><cylinder radius='0.5' "
                                    "length='2'/></geometry></visual></link></robot>");
  const RobotModel model = loadUrdfModel(primitives);
  ASSERT_EQ(model.parts.size(), 2u);
  // The cylinder runs along z, as URDF says: 2 m tall around z = 1.
  const Eigen::AlignedBox3f c = model.meshes[model.parts[1].mesh].bounds();
  EXPECT_NEAR(c.sizes().z(), 2.0f, 1e-5);
  EXPECT_NEAR(c.sizes().x(), 1.0f, 1e-5);
  // Found by the URDF fuzz target: the cylinder's triangles named a material
  // it did not have, so the model could not be rendered.
  for (const TriangleMesh& mesh : model.meshes) EXPECT_NO_THROW(mesh.validate("primitive"));
  EXPECT_NO_THROW(RayCaster{model});
}

}  // namespace
}  // namespace spir
