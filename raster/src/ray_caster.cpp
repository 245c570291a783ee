// All Embree calls of the project live in this file.
#include "spir/raster/ray_caster.h"

#include "spir/raster/colour.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include "spir/util/parallel.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>

namespace spir {

struct RayCaster::Impl {
  RobotModel model;
  RTCDevice device = nullptr;
  RTCScene top = nullptr;
  std::vector<RTCScene> mesh_scenes;
  std::vector<RTCGeometry> instances;
  std::vector<std::vector<float>> vertices;  // padded copies Embree reads in place
  std::vector<std::vector<unsigned>> indices;
  std::vector<Eigen::Matrix3f> part_rotation;      // R_part, for normals
  std::vector<Eigen::Isometry3d> part_transforms;  // as last committed
  Eigen::AlignedBox3d bounds;                      // all parts, current transforms
  SrgbTables srgb;
  // Written by Embree's error callback from any thread, render() included.
  mutable std::mutex error_mutex;
  mutable std::string error;

  static void onError(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard lock(self->error_mutex);
    if (self->error.empty()) {
      self->error = "Embree error " + std::to_string(static_cast<int>(code)) + ": " +
                    (message ? message : "(no message)");
    }
  }

  void throwIfError(const char* during) const {
    std::lock_guard lock(error_mutex);
    if (!error.empty()) {
      const std::string message = std::string(during) + ": " + error;
      error.clear();
      throw RasterError(message);
    }
  }

  void createDevice();
  void addMeshScene(const TriangleMesh& mesh);  // one BVH a mesh, built once
  void buildTopScene();                         // an instance a part, over the mesh BVHs

  ~Impl() {
    for (RTCGeometry g : instances) rtcReleaseGeometry(g);
    if (top) rtcReleaseScene(top);
    for (RTCScene s : mesh_scenes) rtcReleaseScene(s);
    if (device) rtcReleaseDevice(device);
  }
};

namespace {

void setTransform(RTCGeometry instance, const Eigen::Isometry3d& t) {
  float m[12];  // float3x4, column major: the three rotation columns, then translation
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) m[c * 3 + r] = static_cast<float>(t.linear()(r, c));
  }
  for (int r = 0; r < 3; ++r) m[9 + r] = static_cast<float>(t.translation()(r));
  rtcSetGeometryTransform(instance, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, m);
  rtcCommitGeometry(instance);
}

}  // namespace

void RayCaster::Impl::createDevice() {
  // Embree's TBB workers take up work the creating thread set up, through the
  // uninstrumented libtbb; under TSan Embree works on the calling thread
  // (spir/util/parallel.h).
  device = rtcNewDevice(detail::kThreadSanitizer ? "threads=1" : nullptr);
  if (!device) {
    throw RasterError("Embree: cannot create a device (error " +
                      std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
  }
  // Registered the moment the device exists, so no error goes unseen.
  rtcSetDeviceErrorFunction(device, &Impl::onError, this);
}

void RayCaster::Impl::addMeshScene(const TriangleMesh& mesh) {
  RTCScene scene = rtcNewScene(device);
  rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  std::vector<float>& v = vertices.emplace_back(mesh.positions.size() * 3 + 1, 0.0f);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k) v[i * 3 + k] = mesh.positions[i][k];
  }
  std::vector<unsigned>& idx = indices.emplace_back(mesh.triangles.size() * 3 + 1, 0u);
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) idx[i * 3 + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  }
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, v.data(), 0,
                             3 * sizeof(float), mesh.positions.size());
  rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, idx.data(), 0,
                             3 * sizeof(unsigned), mesh.triangles.size());
  rtcCommitGeometry(geometry);
  rtcAttachGeometryByID(scene, geometry, 0);
  rtcReleaseGeometry(geometry);
  rtcCommitScene(scene);
  mesh_scenes.push_back(scene);
}

void RayCaster::Impl::buildTopScene() {
  top = rtcNewScene(device);
  rtcSetSceneFlags(top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(top, RTC_BUILD_QUALITY_LOW);
  for (std::size_t p = 0; p < model.parts.size(); ++p) {
    RTCGeometry instance = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(instance, mesh_scenes[model.parts[p].mesh]);
    rtcSetGeometryTimeStepCount(instance, 1);
    rtcAttachGeometryByID(top, instance, static_cast<unsigned>(p));
    instances.push_back(instance);
  }
}

RayCaster::RayCaster(RobotModel model) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.model = std::move(model);
  if (m.model.parts.empty()) throw RasterError("RayCaster: the model has no parts");
  for (std::size_t i = 0; i < m.model.meshes.size(); ++i) {
    m.model.meshes[i].validate(m.model.name + " mesh " + std::to_string(i));
  }
  m.createDevice();
  for (const TriangleMesh& mesh : m.model.meshes) m.addMeshScene(mesh);
  m.throwIfError("building the mesh BVHs");
  m.buildTopScene();
  std::vector<Eigen::Isometry3d> rest;
  for (const RobotPart& part : m.model.parts) rest.push_back(part.robot_T_part);
  setPartTransforms(rest);
}

RayCaster::~RayCaster() = default;
RayCaster::RayCaster(RayCaster&&) noexcept = default;
RayCaster& RayCaster::operator=(RayCaster&&) noexcept = default;

const RobotModel& RayCaster::model() const {
  return impl_->model;
}

void RayCaster::setPartTransforms(const std::vector<Eigen::Isometry3d>& robot_T_parts) {
  Impl& m = *impl_;
  if (robot_T_parts.size() != m.model.parts.size()) {
    throw RasterError("RayCaster::setPartTransforms: one transform per part is required");
  }
  // An unchanged frame (no steering change) costs nothing: no re-commit.
  if (robot_T_parts.size() == m.part_transforms.size() &&
      std::equal(robot_T_parts.begin(), robot_T_parts.end(), m.part_transforms.begin(),
                 [](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
                   return a.matrix() == b.matrix();
                 })) {
    return;
  }
  m.part_transforms = robot_T_parts;
  m.part_rotation.resize(robot_T_parts.size());
  m.bounds.setEmpty();
  for (std::size_t p = 0; p < robot_T_parts.size(); ++p) {
    setTransform(m.instances[p], robot_T_parts[p]);
    m.part_rotation[p] = robot_T_parts[p].linear().cast<float>();
    const Eigen::AlignedBox3f b = m.model.meshes[m.model.parts[p].mesh].bounds();
    for (int i = 0; i < 8; ++i) {
      m.bounds.extend(robot_T_parts[p] *
                      b.corner(static_cast<Eigen::AlignedBox3f::CornerType>(i)).cast<double>());
    }
  }
  rtcCommitScene(m.top);  // the top level only: a handful of instances
  m.throwIfError("updating the part transforms");
}

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// 16 sample offsets in a pixel, stratified in a 4x4 grid and N-rooks at once
// (16 distinct x and 16 distinct y): a near-vertical or near-horizontal edge,
// common on robots, gets 16 coverage levels instead of a grid's 4.
struct SamplePattern {
  float offsets[16][2];
  constexpr SamplePattern() : offsets{} {
    for (int j = 0; j < 4; ++j) {
      for (int i = 0; i < 4; ++i) {
        offsets[4 * j + i][0] = (i + (j + 0.5f) / 4.0f) / 4.0f - 0.5f;
        offsets[4 * j + i][1] = (j + (i + 0.5f) / 4.0f) / 4.0f - 0.5f;
      }
    }
  }
  const float* operator[](int k) const { return offsets[k]; }
};
constexpr SamplePattern kSamples;

// 4 offsets on a rotated grid (4 distinct x and y), for edges between two
// robot surfaces: the pattern of 4x MSAA.
constexpr float kSamples4[4][2] = {
    {-0.125f, -0.375f}, {0.375f, -0.125f}, {0.125f, 0.375f}, {-0.375f, 0.125f}};

// A shaded packet, lane by lane: linear colour, camera depth, the surface
// key (0: no hit; else (part + 1) << 16 | material) and the part (-1: none).
struct Shaded {
  alignas(64) float r[16];
  alignas(64) float g[16];
  alignas(64) float b[16];
  alignas(64) float depth[16];
  alignas(64) int key[16];
  alignas(64) int part[16];
};

void ensure(cv::Mat& mat, int rows, int cols, int type, const cv::Scalar& value) {
  if (mat.rows != rows || mat.cols != cols || mat.type() != type) {
    mat.create(rows, cols, type);
    mat.setTo(value);
  }
}

// Sizes the layer to W x H and clears what the previous frame wrote.
void prepareLayer(RobotLayer& out, int W, int H) {
  const bool resized = out.alpha.rows != H || out.alpha.cols != W;
  ensure(out.colour, H, W, CV_8UC3, cv::Scalar::all(0));
  ensure(out.alpha, H, W, CV_32FC1, cv::Scalar::all(0));
  ensure(out.depth, H, W, CV_32FC1, cv::Scalar::all(kInf));
  ensure(out.id, H, W, CV_32SC1, cv::Scalar::all(0));
  ensure(out.key, H, W, CV_32SC1, cv::Scalar::all(0));
  if (!resized && out.bounds.area() > 0) {
    out.alpha(out.bounds).setTo(0);
    out.depth(out.bounds).setTo(kInf);
    out.id(out.bounds).setTo(0);
    out.key(out.bounds).setTo(0);
  }
  out.bounds = cv::Rect();
}

// The pixels the model can cover: its box projected (corners and, with
// distortion, edges), with a margin, or the whole image when a corner is
// behind the camera. Empty when the whole box is behind.
std::optional<cv::Rect> screenRegion(const CameraModel& camera, const Eigen::AlignedBox3d& bounds_R,
                                     const Eigen::Isometry3d& camera_T_robot) {
  const int W = camera.width();
  const int H = camera.height();
  const BoxProjection box = camera.projectBox(bounds_R, camera_T_robot, 1e-3);
  if (!box.anyInFront()) return std::nullopt;
  if (!box.allInFront()) return cv::Rect(0, 0, W, H);
  const Eigen::Vector2d lo = box.pixels.min();
  const Eigen::Vector2d hi = box.pixels.max();
  // projectBox follows distorted edges; the margin covers the sub-samples
  // and what bends between its points.
  const double margin = camera.distortion().isZero() ? 2.0 : 0.01 * (hi - lo).maxCoeff() + 2;
  const int ix0 = static_cast<int>(std::floor(std::max(0.0, lo.x() - margin)));
  const int iy0 = static_cast<int>(std::floor(std::max(0.0, lo.y() - margin)));
  const int ix1 = static_cast<int>(std::ceil(std::min(W - 1.0, hi.x() + margin)));
  const int iy1 = static_cast<int>(std::ceil(std::min(H - 1.0, hi.y() + margin)));
  if (ix1 < ix0 || iy1 < iy0) return std::nullopt;
  return cv::Rect(ix0, iy0, ix1 - ix0 + 1, iy1 - iy0 + 1);
}

// Ray directions in C with z = 1, so that a hit's distance along the ray is
// its depth. An undistorted camera inverts K in closed form; a distorted one
// interpolates a grid of exact undistortions every 8 pixels (4 for a
// fisheye, whose x/z grows fastest towards the edge; the maps are smooth, so
// the grid's error is far below a pixel), or, as a test reference,
// undistorts every ray exactly.
class RayGenerator {
 public:
  static constexpr int kGridOrigin = -1;  // the grid spans the image and a pixel beyond

  RayGenerator(const CameraModel& camera, bool exact, cv::Mat& grid)
      : camera_(camera),
        kind_(camera.distortion().isZero() ? Kind::kPinhole
              : exact                      ? Kind::kExact
                                           : Kind::kGrid),
        step_(camera.distortion().model == DistortionModel::kEquidistant ? 4 : 8),
        cx_(static_cast<float>(camera.cx())),
        cy_(static_cast<float>(camera.cy())),
        inv_fx_(1.0f / static_cast<float>(camera.fx())),
        inv_fy_(1.0f / static_cast<float>(camera.fy())),
        grid_(grid) {}

  // Fills the grid cells `region` (and a pixel of margin for the sub-samples)
  // needs; allocated once per image size.
  void prepare(const cv::Rect& region) {
    if (kind_ != Kind::kGrid) return;
    const int nx = (camera_.width() + 2 + step_ - 1) / step_ + 1;
    const int ny = (camera_.height() + 2 + step_ - 1) / step_ + 1;
    if (grid_.rows != ny || grid_.cols != nx) grid_.create(ny, nx, CV_32FC2);
    const int i0 = (region.x - 1 - kGridOrigin) / step_;
    const int j0 = (region.y - 1 - kGridOrigin) / step_;
    const int i1 = std::min(nx - 1, (region.x + region.width + 1 - kGridOrigin) / step_ + 1);
    const int j1 = std::min(ny - 1, (region.y + region.height + 1 - kGridOrigin) / step_ + 1);
    for (int j = j0; j <= j1; ++j) {
      for (int i = i0; i <= i1; ++i) {
        const Eigen::Vector3d d =
            camera_.unproject({kGridOrigin + i * step_, kGridOrigin + j * step_});
        grid_.at<cv::Vec2f>(j, i) =
            cv::Vec2f(static_cast<float>(d.x() / d.z()), static_cast<float>(d.y() / d.z()));
      }
    }
  }

  Eigen::Vector3f direction(float u, float v) const {
    switch (kind_) {
      case Kind::kPinhole:
        return {(u - cx_) * inv_fx_, (v - cy_) * inv_fy_, 1.0f};
      case Kind::kExact: {
        const Eigen::Vector3d d = camera_.unproject({u, v});
        return (d / d.z()).cast<float>();
      }
      case Kind::kGrid:
        break;
    }
    return interpolated(u, v);
  }

 private:
  enum class Kind { kPinhole, kGrid, kExact };

  Eigen::Vector3f interpolated(float u, float v) const {
    const float gx = (u - kGridOrigin) * inv_step_;
    const float gy = (v - kGridOrigin) * inv_step_;
    const int i = std::clamp(static_cast<int>(gx), 0, grid_.cols - 2);
    const int j = std::clamp(static_cast<int>(gy), 0, grid_.rows - 2);
    const float a = gx - i;
    const float b = gy - j;
    const cv::Vec2f d =
        (1 - b) * ((1 - a) * grid_.at<cv::Vec2f>(j, i) + a * grid_.at<cv::Vec2f>(j, i + 1)) +
        b * ((1 - a) * grid_.at<cv::Vec2f>(j + 1, i) + a * grid_.at<cv::Vec2f>(j + 1, i + 1));
    return {d[0], d[1], 1.0f};
  }

  const CameraModel& camera_;
  Kind kind_;
  int step_;  // px between grid points
  float inv_step_ = 1.0f / static_cast<float>(step_);
  float cx_, cy_, inv_fx_, inv_fy_;
  cv::Mat& grid_;
};

// What the steps of one render() call share: the scene, where the rays
// start and how they leave the camera, the shading, and the layer written.
struct RenderContext {
  const RobotModel& model;
  RTCScene scene;
  const std::vector<Eigen::Matrix3f>& part_rotation;  // R_part per part, for normals
  const SrgbTables& srgb;
  const ShadingSettings& shading;
  const RayGenerator& rays;
  Eigen::Matrix3f rotation;  // R_C
  Eigen::Vector3f origin;    // the camera centre in R
  Eigen::Vector3f light;     // unit, towards the light, in R
  RobotLayer& out;
  cv::Rect region;
  int width;
  int height;
};

cv::Vec3b toSrgb(const RenderContext& c, float r, float g, float b) {
  return cv::Vec3b(c.srgb.toSrgb8(b), c.srgb.toSrgb8(g), c.srgb.toSrgb8(r));
}

// A packet's fields that no cast changes (Embree writes only tfar and the
// hit), set once per packet buffer.
void initPacket(const RenderContext& c, RTCRayHit16& rh) {
  for (int i = 0; i < 16; ++i) {
    rh.ray.org_x[i] = c.origin.x();
    rh.ray.org_y[i] = c.origin.y();
    rh.ray.org_z[i] = c.origin.z();
    rh.ray.tnear[i] = 1e-3f;
    rh.ray.time[i] = 0.0f;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = static_cast<unsigned>(i);
    rh.ray.flags[i] = 0;
  }
}

// Casts up to 16 rays (pixel-space sample positions) in one packet prepared
// by initPacket; the directions in R stay in rh.ray.dir.
void cast16(const RenderContext& c, const std::array<Eigen::Vector2f, 16>& at, int count,
            RTCRayHit16& rh) {
  alignas(64) int valid[16];
  for (int i = 0; i < 16; ++i) {
    valid[i] = i < count ? -1 : 0;
    const Eigen::Vector3f d =
        i < count ? c.rays.direction(at[i].x(), at[i].y()) : Eigen::Vector3f(0, 0, 1);
    const Eigen::Vector3f dr = c.rotation * d;
    rh.ray.dir_x[i] = dr.x();
    rh.ray.dir_y[i] = dr.y();
    rh.ray.dir_z[i] = dr.z();
    rh.ray.tfar[i] = kInf;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, c.scene, &context, &rh);
}

// The texel under a hit's barycentric (u, v), as linear RGB.
Eigen::Vector3f textureAt(const RenderContext& c, const TriangleMesh& mesh,
                          const Material& material, unsigned prim, float u, float v) {
  const Eigen::Vector3i& t = mesh.triangles[prim];
  const Eigen::Vector2f uv = (1 - u - v) * mesh.uvs[t[0]] + u * mesh.uvs[t[1]] + v * mesh.uvs[t[2]];
  const cv::Mat& tex = mesh.textures[static_cast<std::size_t>(material.texture)];
  // Nearest texel, the texture repeating: u across the columns, v up the
  // rows (image row 0 is v = 1).
  const int tx = std::min(tex.cols - 1, static_cast<int>((uv.x() - std::floor(uv.x())) * tex.cols));
  const int ty =
      std::min(tex.rows - 1, static_cast<int>((1.0f - (uv.y() - std::floor(uv.y()))) * tex.rows));
  const cv::Vec3b& texel = tex.at<cv::Vec3b>(std::max(ty, 0), std::max(tx, 0));
  return {c.srgb.toLinear(texel[2]), c.srgb.toLinear(texel[1]), c.srgb.toLinear(texel[0])};
}

// Fills one lane of `s` from the hit: albedo (part colour, material, texture),
// depth, surface key and part; the normal, rotated into R, goes to n.
void gatherHit(const RenderContext& c, const RTCRayHit16& rh, int lane, Shaded& s,
               Eigen::Vector3f& n) {
  const int part_index = static_cast<int>(rh.hit.instID[0][lane]);
  const RobotPart& part = c.model.parts[static_cast<std::size_t>(part_index)];
  const TriangleMesh& mesh = c.model.meshes[part.mesh];
  const unsigned prim = rh.hit.primID[lane];
  // A single-material mesh (all of the Husky's) skips the per-triangle
  // table, a likely cache miss.
  const std::uint32_t material_id = mesh.materials.size() == 1 ? 0 : mesh.material_ids[prim];
  const Material& material = mesh.materials[material_id];
  Eigen::Vector3f albedo = part.colour ? *part.colour : material.diffuse;
  if (material.texture >= 0 && !mesh.uvs.empty() && !part.colour) {
    albedo =
        albedo.cwiseProduct(textureAt(c, mesh, material, prim, rh.hit.u[lane], rh.hit.v[lane]));
  }
  n = c.part_rotation[static_cast<std::size_t>(part_index)] *
      Eigen::Vector3f(rh.hit.Ng_x[lane], rh.hit.Ng_y[lane], rh.hit.Ng_z[lane]);
  s.r[lane] = albedo.x();
  s.g[lane] = albedo.y();
  s.b[lane] = albedo.z();
  s.depth[lane] = rh.ray.tfar[lane];
  s.key[lane] = ((part_index + 1) << 16) | static_cast<int>(material_id & 0xFFFF);
  s.part[lane] = part_index;
}

// Shades lanes [0, count) of a packet cast by cast16 (the other lanes come
// out as misses). The gathers go lane by lane; the Lambert term runs over
// the 16 lanes at once. Embree reports the geometric normal unnormalised in
// the part's frame: it is rotated into R, turned to face the ray (two-sided)
// and normalised only inside the Lambert term.
void shadePacket(const RenderContext& c, const RTCRayHit16& rh, int count, Shaded& s) {
  alignas(64) float nx[16], ny[16], nz[16];
  for (int lane = 0; lane < 16; ++lane) {
    s.key[lane] = 0;
    s.part[lane] = -1;
    s.depth[lane] = kInf;
    nx[lane] = ny[lane] = nz[lane] = 0.0f;
    s.r[lane] = s.g[lane] = s.b[lane] = 0.0f;
    if (lane >= count || rh.hit.geomID[lane] == RTC_INVALID_GEOMETRY_ID) continue;
    Eigen::Vector3f n;
    gatherHit(c, rh, lane, s, n);
    nx[lane] = n.x();
    ny[lane] = n.y();
    nz[lane] = n.z();
  }
  const float ambient = c.shading.ambient;
  const Eigen::Vector3f& light = c.light;
  for (int lane = 0; lane < 16; ++lane) {
    const float facing = nx[lane] * rh.ray.dir_x[lane] + ny[lane] * rh.ray.dir_y[lane] +
                         nz[lane] * rh.ray.dir_z[lane];
    const float towards = nx[lane] * light.x() + ny[lane] * light.y() + nz[lane] * light.z();
    const float length2 = nx[lane] * nx[lane] + ny[lane] * ny[lane] + nz[lane] * nz[lane];
    // A miss or a degenerate normal has length2 = 0: no light, black.
    const float length = std::sqrt(std::max(length2, 1e-30f));
    const float lambert = std::max(0.0f, (facing > 0.0f ? -towards : towards) / length);
    const float k = ambient + (1.0f - ambient) * lambert;
    s.r[lane] *= k;
    s.g[lane] *= k;
    s.b[lane] *= k;
  }
}

// Pass 1 over one tile: one ray per pixel centre, in 4x4 packets. Returns
// the rays cast.
std::size_t primaryPass(const RenderContext& c, const tbb::blocked_range2d<int>& r) {
  alignas(64) RTCRayHit16 rh;
  initPacket(c, rh);
  Shaded shaded;
  std::array<Eigen::Vector2f, 16> at;
  std::array<cv::Point, 16> pixel;
  std::size_t rays = 0;
  RobotLayer& out = c.out;
  for (int by = r.rows().begin(); by < r.rows().end(); by += 4) {
    for (int bx = r.cols().begin(); bx < r.cols().end(); bx += 4) {
      int n = 0;
      for (int y = by; y < std::min(by + 4, r.rows().end()); ++y) {
        for (int x = bx; x < std::min(bx + 4, r.cols().end()); ++x) {
          at[n] = {static_cast<float>(x), static_cast<float>(y)};
          pixel[n++] = {x, y};
        }
      }
      cast16(c, at, n, rh);
      shadePacket(c, rh, n, shaded);
      rays += static_cast<std::size_t>(n);
      for (int i = 0; i < n; ++i) {
        const cv::Point p = pixel[i];
        out.key.at<int>(p) = shaded.key[i];
        out.id.at<int>(p) = shaded.part[i] + 1;
        if (shaded.key[i] != 0) {
          out.colour.at<cv::Vec3b>(p) = toSrgb(c, shaded.r[i], shaded.g[i], shaded.b[i]);
          out.alpha.at<float>(p) = 1.0f;
          out.depth.at<float>(p) = shaded.depth[i];
        }
      }
    }
  }
  return rays;
}

// Pass 2 over one tile: where a pixel's centre key differs from one of its
// four neighbours', the surface changes inside it or next to it. A
// silhouette pixel (a miss there or beside it) gets 16 samples in one
// packet; an edge between two robot surfaces, where coverage stays 1 and
// only the colour blends, gets 4, and four such pixels share a packet.
class EdgeRefiner {
 public:
  explicit EdgeRefiner(const RenderContext& c) : c_(c), out_(c.out) { initPacket(c, rh_); }

  void refine(const tbb::blocked_range2d<int>& r) {
    const bool everything = c_.shading.supersample_everything;
    for (int y = r.rows().begin(); y < r.rows().end(); ++y) {
      if (everything || y == 0 || y == c_.height - 1) {
        for (int x = r.cols().begin(); x < r.cols().end(); ++x) visit(x, y);
      } else {
        scanInnerRow(y, r.cols().begin(), r.cols().end());
      }
    }
    flushInterior();
  }

  std::size_t outline() const { return outline_; }
  std::size_t interior() const { return interior_; }

 private:
  // Away from the image's border every neighbour exists, and outside the
  // bounds the key image holds 0 (cleared, and pass 1 writes only inside):
  // a branch-free scan for candidates, then the exact test.
  void scanInnerRow(int y, int xb, int xe) {
    const int* row = out_.key.ptr<int>(y);
    const int* above = out_.key.ptr<int>(y - 1);
    const int* below = out_.key.ptr<int>(y + 1);
    const int x_lo = std::max(xb, 1);
    const int x_hi = std::min(xe, c_.width - 1);
    for (int x = xb; x < x_lo; ++x) visit(x, y);
    for (int x0 = x_lo; x0 < x_hi; x0 += 64) {
      const int n = std::min(64, x_hi - x0);
      alignas(64) std::uint8_t candidate[64];
      for (int j = 0; j < n; ++j) {
        const int x = x0 + j;
        const int key = row[x];
        candidate[j] = static_cast<std::uint8_t>((row[x - 1] != key) | (row[x + 1] != key) |
                                                 (above[x] != key) | (below[x] != key));
      }
      for (int j = 0; j < n; ++j) {
        if (candidate[j]) visit(x0 + j, y);
      }
    }
    for (int x = std::max(x_hi, xb); x < xe; ++x) visit(x, y);
  }

  // Refines pixel (x, y) if it lies on an edge.
  void visit(int x, int y) {
    const cv::Rect& b = c_.region;
    const int* row = out_.key.ptr<int>(y);
    const int key = row[x];
    // Outside the bounds there is no robot: key 0.
    const int left = x > b.x ? row[x - 1] : 0;
    const int right = x < b.x + b.width - 1 ? row[x + 1] : 0;
    const int up = y > b.y ? out_.key.ptr<int>(y - 1)[x] : 0;
    const int down = y < b.y + b.height - 1 ? out_.key.ptr<int>(y + 1)[x] : 0;
    const bool everything = c_.shading.supersample_everything;
    if (!everything && left == key && right == key && up == key && down == key) return;
    const bool on_outline =
        everything || key == 0 || left == 0 || right == 0 || up == 0 || down == 0;
    if (on_outline) {
      refineOutline({x, y});
    } else {
      queued_[nqueued_++] = {x, y};
      if (nqueued_ == 4) flushInterior();
    }
  }

  void refineOutline(cv::Point p) {
    for (int k = 0; k < 16; ++k) at_[k] = {p.x + kSamples[k][0], p.y + kSamples[k][1]};
    cast16(c_, at_, 16, rh_);
    shadePacket(c_, rh_, 16, shaded_);
    resolve(p, 0, 16);
    ++outline_;
  }

  void flushInterior() {
    if (nqueued_ == 0) return;
    for (int q = 0; q < nqueued_; ++q) {
      for (int k = 0; k < 4; ++k) {
        at_[static_cast<std::size_t>(4 * q + k)] = {queued_[q].x + kSamples4[k][0],
                                                    queued_[q].y + kSamples4[k][1]};
      }
    }
    cast16(c_, at_, 4 * nqueued_, rh_);
    shadePacket(c_, rh_, 4 * nqueued_, shaded_);
    for (int q = 0; q < nqueued_; ++q) resolve(queued_[q], 4 * q, 4);
    interior_ += static_cast<std::size_t>(nqueued_);
    nqueued_ = 0;
  }

  // Averages `count` consecutive shaded lanes from `first` into pixel p.
  void resolve(cv::Point p, int first, int count) {
    float r = 0.0f, g = 0.0f, b = 0.0f;
    int hits = 0;
    float depth = kInf;
    for (int i = first; i < first + count; ++i) {
      if (shaded_.key[i] == 0) continue;
      r += shaded_.r[i];
      g += shaded_.g[i];
      b += shaded_.b[i];
      depth = std::min(depth, shaded_.depth[i]);
      ++hits;
    }
    out_.alpha.at<float>(p) = static_cast<float>(hits) / static_cast<float>(count);
    out_.depth.at<float>(p) = depth;
    if (hits > 0) {
      const float n = static_cast<float>(hits);
      out_.colour.at<cv::Vec3b>(p) = toSrgb(c_, r / n, g / n, b / n);
    }
  }

  const RenderContext& c_;
  RobotLayer& out_;
  alignas(64) RTCRayHit16 rh_;
  Shaded shaded_;
  std::array<Eigen::Vector2f, 16> at_;
  std::array<cv::Point, 4> queued_;
  int nqueued_ = 0;
  std::size_t outline_ = 0;
  std::size_t interior_ = 0;
};

}  // namespace

void validate(const ShadingSettings& shading) {
  if (!shading.light_R.allFinite() || !(shading.light_R.norm() > 1e-9) ||
      !(shading.ambient >= 0.0f && shading.ambient <= 1.0f)) {
    throw std::invalid_argument("ShadingSettings: light_R finite and not zero, ambient in [0, 1]");
  }
}

RenderStats RayCaster::render(const CameraModel& camera, const Eigen::Isometry3d& robot_T_camera,
                              const ShadingSettings& shading, RobotLayer& out) const {
  validate(shading);
  // Embree asserts on non-finite rays: a camera pose that would make them is
  // refused here (the camera model's own values are bounded by CameraModel).
  if (!robot_T_camera.matrix().allFinite()) {
    throw RasterError("RayCaster::render: the camera pose must be finite");
  }
  const Impl& m = *impl_;
  prepareLayer(out, camera.width(), camera.height());
  RenderStats stats;
  // Rays from farther away lose their origin to float rounding (6 cm at
  // 1e6 m); the model is not drawn.
  if (robot_T_camera.translation().norm() > kMaxCameraDistance) return stats;
  const std::optional<cv::Rect> region = screenRegion(camera, m.bounds, robot_T_camera.inverse());
  if (!region) return stats;
  out.bounds = *region;
  stats.bounds = *region;

  RayGenerator rays(camera, shading.exact_distortion, out.rays);
  rays.prepare(*region);
  const RenderContext c{m.model,
                        m.top,
                        m.part_rotation,
                        m.srgb,
                        shading,
                        rays,
                        robot_T_camera.linear().cast<float>(),
                        robot_T_camera.translation().cast<float>(),
                        shading.light_R.normalized().cast<float>(),
                        out,
                        *region,
                        camera.width(),
                        camera.height()};
  const tbb::blocked_range2d<int> tiles(region->y, region->y + region->height, 16, region->x,
                                        region->x + region->width, 16);
  std::atomic<std::size_t> primary{0};
  detail::parallelFor(tiles,
                      [&](const tbb::blocked_range2d<int>& r) { primary += primaryPass(c, r); });
  std::atomic<std::size_t> outline{0};
  std::atomic<std::size_t> interior{0};
  if (shading.antialias || shading.supersample_everything) {
    detail::parallelFor(tiles, [&](const tbb::blocked_range2d<int>& r) {
      EdgeRefiner refiner(c);
      refiner.refine(r);
      outline += refiner.outline();
      interior += refiner.interior();
    });
  }
  stats.primary_rays = primary.load();
  stats.interior_pixels = interior.load();
  stats.refined_pixels = outline.load() + stats.interior_pixels;
  stats.extra_rays = 16 * outline.load() + 4 * stats.interior_pixels;
  m.throwIfError("RayCaster::render");
  return stats;
}

void RayCasterTesting::provokeDeviceError(const RayCaster& caster) {
  // An unknown geometry type: Embree reports RTC_ERROR_INVALID_ARGUMENT
  // through the device's error function and returns no geometry.
  RTCGeometry geometry = rtcNewGeometry(caster.impl_->device, static_cast<RTCGeometryType>(0x7fff));
  if (geometry) rtcReleaseGeometry(geometry);
}

namespace {

// `n` directions over the upper hemisphere with density cos(theta) / pi:
// a stratified disc (Fibonacci spiral, equal areas) lifted onto it.
std::vector<Eigen::Vector3f> cosineHemisphere(int n) {
  std::vector<Eigen::Vector3f> directions;
  directions.reserve(static_cast<std::size_t>(n));
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < n; ++i) {
    const double r = std::sqrt((i + 0.5) / n);  // equal-area rings of the unit disc
    const double phi = golden * i;
    const double x = r * std::cos(phi);
    const double y = r * std::sin(phi);
    directions.emplace_back(static_cast<float>(x), static_cast<float>(y),
                            static_cast<float>(std::sqrt(std::max(0.0, 1.0 - r * r))));
  }
  return directions;
}

}  // namespace

std::vector<float> RayCaster::skyOcclusion(const std::vector<Eigen::Vector3d>& points_R,
                                           int rays) const {
  const Impl& m = *impl_;
  const std::vector<Eigen::Vector3f> sky = cosineHemisphere(std::max(1, rays));
  std::vector<float> hidden(points_R.size(), 0.0f);
  detail::parallelFor(tbb::blocked_range<std::size_t>(0, points_R.size(), 64),
                      [&](const tbb::blocked_range<std::size_t>& range) {
                        RTCIntersectContext context;
                        rtcInitIntersectContext(&context);
                        for (std::size_t i = range.begin(); i < range.end(); ++i) {
                          const Eigen::Vector3f p = points_R[i].cast<float>();
                          int blocked = 0;
                          for (const Eigen::Vector3f& d : sky) {
                            RTCRay ray{};
                            ray.org_x = p.x();
                            ray.org_y = p.y();
                            ray.org_z = p.z();
                            ray.dir_x = d.x();
                            ray.dir_y = d.y();
                            ray.dir_z = d.z();
                            ray.tnear = 1e-4f;
                            ray.tfar = std::numeric_limits<float>::infinity();
                            ray.mask = 0xFFFFFFFFu;
                            rtcOccluded1(m.top, &context, &ray);
                            blocked += ray.tfar < 0.0f;  // Embree sets -inf on a hit
                          }
                          hidden[i] = static_cast<float>(blocked) / static_cast<float>(sky.size());
                        }
                      });
  m.throwIfError("casting occlusion rays");
  return hidden;
}

}  // namespace spir
