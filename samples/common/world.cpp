#include "world.h"

#include <cmath>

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
                          : i == 0 ? Eigen::Vector2d(next - points[i])
                                   : Eigen::Vector2d(points[i] - prev);
    dir.normalize();
    const Eigen::Vector2d left(-dir.y(), dir.x());
    const Eigen::Vector2d a = points[i] + half_width * left;
    const Eigen::Vector2d b = points[i] - half_width * left;
    mesh.positions.emplace_back(static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(z));
    mesh.positions.emplace_back(static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(z));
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

}  // namespace

RobotModel drivingSchoolWorld(const Course& course) {
  RobotModel world;
  world.name = "driving-school";
  addPart(world, boxMesh({120.0f, 80.0f, 0.02f}, {0.10f, 0.22f, 0.06f}), "grass",
          Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.01)));
  const std::vector<Eigen::Vector2d>& line = course.centreLine();
  addPart(world, strip(line, 2.0, 0.003, true, {0.09f, 0.09f, 0.10f}), "road");
  addPart(world, strip(line, 2.1, 0.002, true, {0.8f, 0.8f, 0.8f}), "road-edge");
  // Dashed centre marking: 1 m paint every 3 m.
  TriangleMesh dashes;
  dashes.materials.push_back({{0.85f, 0.85f, 0.75f}, -1});
  const double spacing = course.length() / line.size();
  const std::size_t per_dash = static_cast<std::size_t>(std::round(1.0 / spacing));
  const std::size_t period = static_cast<std::size_t>(std::round(3.0 / spacing));
  for (std::size_t start = 0; start + per_dash < line.size(); start += period) {
    const std::vector<Eigen::Vector2d> piece(line.begin() + start, line.begin() + start + per_dash + 1);
    dashes.append(strip(piece, 0.07, 0.004, false, {0.85f, 0.85f, 0.75f}), Eigen::Affine3f::Identity());
  }
  dashes.materials.resize(1);
  for (auto& m : dashes.material_ids) m = 0;
  addPart(world, std::move(dashes), "centre-marking");
  // Cones on the outside edge every 12 m, as depth cues.
  const TriangleMesh cone = boxMesh({0.3f, 0.3f, 0.5f}, {0.9f, 0.25f, 0.02f});
  for (double s = 0.0; s < course.length(); s += 12.0) {
    const Pose3 p = course.poseAt(s);
    const Eigen::Vector3d right = p.linear() * Eigen::Vector3d(0, -1, 0);
    Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
    at.translation() = p.translation() + 2.6 * right + Eigen::Vector3d(0, 0, 0.25);
    if (world.parts.size() == 4) {
      addPart(world, cone, "cone", at);
    } else {
      RobotPart part;
      part.name = "cone";
      part.mesh = world.parts.back().mesh;
      part.robot_T_part = at;
      world.parts.push_back(part);
    }
  }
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
