#include "sim/world.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdint>
#include <utility>

namespace spir::samples {

namespace {

// A flat strip of width `half_width * 2` along a polyline, lifted by `z`.
TriangleMesh strip(const std::vector<Eigen::Vector2d>& points, double half_width, double z,
                   bool closed, const Eigen::Vector3f& colour) {
  TriangleMesh mesh;
  mesh.materials.push_back({colour, -1});
  const std::size_t n = points.size();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d next = points[(i + 1) % n];
    const Eigen::Vector2d prev = points[(i + n - 1) % n];
    Eigen::Vector2d dir = (closed || (i > 0 && i + 1 < n)) ? Eigen::Vector2d(next - prev)
                          : i == 0                         ? Eigen::Vector2d(next - points[i])
                                                           : Eigen::Vector2d(points[i] - prev);
    dir.normalize();
    const Eigen::Vector2d left(-dir.y(), dir.x());
    const Eigen::Vector2d a = points[i] + half_width * left;
    const Eigen::Vector2d b = points[i] - half_width * left;
    mesh.positions.emplace_back(static_cast<float>(a.x()), static_cast<float>(a.y()),
                                static_cast<float>(z));
    mesh.positions.emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()),
                                static_cast<float>(z));
  }
  const std::size_t segments = closed ? n : n - 1;
  for (std::size_t i = 0; i < segments; ++i) {
    const int a = static_cast<int>(2 * i);
    const int b = static_cast<int>(2 * ((i + 1) % n));
    mesh.triangles.emplace_back(a, a + 1, b + 1);
    mesh.triangles.emplace_back(a, b + 1, b);
    mesh.material_ids.push_back(0);
    mesh.material_ids.push_back(0);
  }
  return mesh;
}

void addPart(RobotModel& model, TriangleMesh mesh, const std::string& name,
             const Eigen::Isometry3d& at = Eigen::Isometry3d::Identity()) {
  model.meshes.push_back(std::move(mesh));
  RobotPart part;
  part.name = name;
  part.mesh = model.meshes.size() - 1;
  part.robot_T_part = at;
  model.parts.push_back(part);
}

// A seeded noise texture around `base` (BGR), for grass and asphalt.
cv::Mat noiseTexture(int size, const cv::Vec3b& base, int spread, std::uint64_t seed) {
  cv::Mat noise(size, size, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
  cv::Mat soft;
  cv::GaussianBlur(noise, soft, {0, 0}, 1.2, 1.2, cv::BORDER_WRAP);
  cv::normalize(soft, soft, 0, 255, cv::NORM_MINMAX);
  cv::Mat texture(size, size, CV_8UC3);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      const int n = (soft.at<uchar>(y, x) + noise.at<uchar>(y, x) / 3) * spread / 340 - spread / 2;
      cv::Vec3b& t = texture.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) t[c] = cv::saturate_cast<uchar>(base[c] + n);
    }
  }
  return texture;
}

// A textured ground rectangle in z = 0 with UVs in tiles of `tile` metres.
TriangleMesh groundPlane(double size_x, double size_y, double tile, cv::Mat texture) {
  TriangleMesh mesh;
  mesh.materials.push_back({{1.0f, 1.0f, 1.0f}, 0});
  mesh.textures.push_back(std::move(texture));
  const float hx = static_cast<float>(size_x / 2);
  const float hy = static_cast<float>(size_y / 2);
  for (const auto& [x, y] : {std::pair{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}}) {
    mesh.positions.emplace_back(x, y, 0.0f);
    mesh.uvs.emplace_back(static_cast<float>(x / tile), static_cast<float>(y / tile));
  }
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh.material_ids = {0, 0};
  return mesh;
}

}  // namespace

namespace {

// Asphalt 4 m wide, textured along the lap (a tile every 4 m), and its solid
// edge markings: the 0.1 m of a wider white strip beside it.
void addRoad(const Course& course, RobotModel& world) {
  const std::vector<Eigen::Vector2d>& line = course.centreLine();
  TriangleMesh road = strip(line, 2.0, 0.003, true, {1.0f, 1.0f, 1.0f});
  road.materials[0].texture = 0;
  road.textures.push_back(noiseTexture(128, {62, 60, 58}, 40, 12));
  road.uvs.resize(road.positions.size());
  for (std::size_t i = 0; i < line.size(); ++i) {
    const float u = static_cast<float>(i * course.length() / line.size() / 4.0);
    road.uvs[2 * i] = {u, 0.0f};
    road.uvs[2 * i + 1] = {u, 1.0f};
  }
  addPart(world, std::move(road), "road");
  addPart(world, strip(line, 2.12, 0.002, true, {0.8f, 0.8f, 0.8f}), "road-edge");
}

// Dashed centre marking: 1 m paint every 3 m.
void addCentreMarking(const Course& course, RobotModel& world) {
  const std::vector<Eigen::Vector2d>& line = course.centreLine();
  TriangleMesh dashes;
  const double spacing = course.length() / line.size();
  const std::size_t per_dash = static_cast<std::size_t>(std::round(1.0 / spacing));
  const std::size_t period = static_cast<std::size_t>(std::round(3.0 / spacing));
  for (std::size_t start = 0; start + per_dash < line.size(); start += period) {
    const std::vector<Eigen::Vector2d> piece(line.begin() + start,
                                             line.begin() + start + per_dash + 1);
    dashes.append(strip(piece, 0.07, 0.004, false, {0.85f, 0.85f, 0.75f}),
                  Eigen::Affine3f::Identity());
  }
  dashes.materials.resize(1);
  for (auto& m : dashes.material_ids) m = 0;
  addPart(world, std::move(dashes), "centre-marking");
}

// Instances of one mesh at several places.
void scatter(RobotModel& world, TriangleMesh mesh, const std::string& name,
             const std::vector<Eigen::Vector3d>& places) {
  addPart(world, std::move(mesh), name, Eigen::Isometry3d(Eigen::Translation3d(places[0])));
  for (std::size_t i = 1; i < places.size(); ++i) {
    RobotPart part = world.parts.back();
    part.robot_T_part = Eigen::Isometry3d(Eigen::Translation3d(places[i]));
    world.parts.push_back(part);
  }
}

// Cones on the outside edge every 12 m and white posts on the inside every
// 20 m: depth cues near the road.
void addConesAndPosts(const Course& course, RobotModel& world) {
  std::vector<Eigen::Vector3d> cones;
  std::vector<Eigen::Vector3d> posts;
  for (double s = 0.0; s < course.length(); s += 12.0) {
    const Pose3 p = course.poseAt(s);
    cones.push_back(p.translation() + 2.6 * (p.linear() * Eigen::Vector3d(0, -1, 0)) +
                    Eigen::Vector3d(0, 0, 0.25));
  }
  for (double s = 6.0; s < course.length(); s += 20.0) {
    const Pose3 p = course.poseAt(s);
    posts.push_back(p.translation() + 3.0 * (p.linear() * Eigen::Vector3d(0, 1, 0)) +
                    Eigen::Vector3d(0, 0, 0.6));
  }
  scatter(world, boxMesh({0.3f, 0.3f, 0.5f}, {0.9f, 0.25f, 0.02f}), "cone", cones);
  scatter(world, boxMesh({0.12f, 0.12f, 1.2f}, {0.92f, 0.92f, 0.9f}), "post", posts);
}

// A few buildings around the course and one in the infield.
void addBuildings(RobotModel& world) {
  struct Building {
    Eigen::Vector3f size;
    Eigen::Vector3d at;
    Eigen::Vector3f colour;
  };
  const Building buildings[] = {
      {{24.0f, 8.0f, 7.0f}, {-8.0, 34.0, 3.5}, {0.75f, 0.62f, 0.45f}},
      {{8.0f, 16.0f, 5.0f}, {-53.0, -4.0, 2.5}, {0.55f, 0.58f, 0.65f}},
      {{10.0f, 10.0f, 10.0f}, {52.0, -30.0, 5.0}, {0.7f, 0.7f, 0.72f}},
      {{14.0f, 6.0f, 4.0f}, {4.0, 0.0, 2.0}, {0.62f, 0.35f, 0.3f}},
  };
  for (const Building& b : buildings) {
    addPart(world, boxMesh(b.size, b.colour), "building",
            Eigen::Isometry3d(Eigen::Translation3d(b.at)));
  }
}

}  // namespace

RobotModel drivingSchoolWorld(const Course& course) {
  RobotModel world;
  world.name = "driving-school";
  // The 120 m x 80 m area: textured grass, in 2 m tiles.
  addPart(world, groundPlane(120.0, 80.0, 2.0, noiseTexture(128, {40, 110, 60}, 60, 11)), "grass",
          Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.001)));
  addRoad(course, world);
  addCentreMarking(course, world);
  addConesAndPosts(course, world);
  addBuildings(world);
  return world;
}

void renderWorld(const RayCaster& world, const CameraModel& camera,
                 const Eigen::Isometry3d& world_T_camera, RobotLayer& scratch, cv::Mat& out) {
  ShadingSettings shading;
  shading.light_R = Eigen::Vector3d(0.3, -0.4, 1.0).normalized();
  shading.ambient = 0.55f;
  world.render(camera, world_T_camera, shading, scratch);
  out.create(camera.height(), camera.width(), CV_8UC3);
  for (int y = 0; y < out.rows; ++y) {
    const cv::Vec3b sky(static_cast<uchar>(235 - 60.0 * y / out.rows), 200, 160);
    cv::Vec3b* row = out.ptr<cv::Vec3b>(y);
    const float* alpha = scratch.alpha.ptr<float>(y);
    const cv::Vec3b* colour = scratch.colour.ptr<cv::Vec3b>(y);
    for (int x = 0; x < out.cols; ++x) {
      const float a = alpha[x];
      row[x] = a <= 0.0f ? sky
                         : cv::Vec3b(static_cast<uchar>(colour[x][0] * a + sky[0] * (1 - a)),
                                     static_cast<uchar>(colour[x][1] * a + sky[1] * (1 - a)),
                                     static_cast<uchar>(colour[x][2] * a + sky[2] * (1 - a)));
    }
  }
}

}  // namespace spir::samples
