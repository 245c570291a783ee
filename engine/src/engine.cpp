#include "spir/engine/engine.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iterator>
#include <cmath>
#include <stdexcept>

namespace spir {

std::pair<double, double> ackermannWheelAngles(const Kinematics& kinematics, double steering) {
  if (kinematics.type != DriveType::kAckermann) return {0.0, 0.0};
  const CentreOfRotation c =
      ackermannCentre(kinematics.wheelbase,
                      std::clamp(steering, -kinematics.max_steering, kinematics.max_steering));
  if (c.straight) return {0.0, 0.0};
  const double half = 0.5 * kinematics.track;
  return {std::atan(kinematics.wheelbase / (c.radius - half)),
          std::atan(kinematics.wheelbase / (c.radius + half))};
}

RobotModel robotModelFor(const RobotDescription& robot) {
  if (!robot.urdf.empty()) {
    std::ifstream in(robot.urdf);
    if (!in) throw MeshError(robot.urdf.string() + ": cannot open the URDF");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    UrdfOptions options;
    const std::filesystem::path package_root = robot.urdf.parent_path().parent_path();
    const std::string marker = "package://";
    for (std::size_t at = text.find(marker); at != std::string::npos;
         at = text.find(marker, at + 1)) {
      const std::size_t begin = at + marker.size();
      const std::size_t end = text.find('/', begin);
      if (end == std::string::npos) break;
      const std::string name = text.substr(begin, end - begin);
      const bool known = std::any_of(options.packages.begin(), options.packages.end(),
                                     [&](const auto& p) { return p.first == name; });
      if (!known) options.packages.emplace_back(name, package_root);
    }
    return loadUrdfModel(robot.urdf, options);
  }
  if (!robot.mesh.empty()) return meshRobotModel(loadMesh(robot.mesh), robot.name);
  UgvShape shape;
  shape.body = robot.body;
  shape.wheelbase = robot.kinematics.wheelbase > 0.0 ? robot.kinematics.wheelbase
                                                     : 0.6 * robot.body.sizes().x();
  shape.track = robot.kinematics.track;
  shape.wheel_radius = robot.wheel_radius;
  shape.wheel_width = std::clamp(shape.track * (0.14 / 0.6), 0.05, 0.3);  // the default UGV's ratio
  return defaultRobotModel(shape);
}

namespace {

std::unique_ptr<SelectionPolicy> makePolicy(const EngineSettings& s) {
  if (s.selection == SelectionRule::kInView) {
    return std::make_unique<InViewPolicy>(s.robot.body, s.in_view);
  }
  return std::make_unique<DistanceThresholdPolicy>(s.distance_threshold, s.robot.body);
}

}  // namespace

Engine::Engine(EngineSettings settings, RobotModel model)
    : settings_(std::move(settings)),
      poses_(settings_.poses),
      records_(settings_.store),
      policy_(makePolicy(settings_)),
      caster_(std::move(model)),
      compositor_(settings_.compositor) {}

Engine::~Engine() = default;

RecordStore::InsertResult Engine::pushImage(ImageMessage message) {
  return records_.insert(std::move(message), &poses_);
}

StateInsert Engine::pushState(const RobotState& state) {
  return poses_.insert(state);
}

FrameInfo Engine::renderFrame(StationTime now, cv::Mat& out) {
  const auto started = std::chrono::steady_clock::now();
  if (out.empty()) out.create(720, 1280, CV_8UC3);
  FrameInfo info;
  info.t = now;
  const int W = out.cols;
  const int H = out.rows;
  const RobotTime robot_now = settings_.clock.toRobot(now);

  const std::optional<RobotState> latest = poses_.newest();
  Selection selection;
  if (latest) {
    selection = policy_->select({records_, latest->world_T_robot, latest->stamp, current_});
  }
  const DecodedImage background =
      selection.record ? records_.decoded(selection.record->id) : nullptr;
  if (!latest || !selection.record || !background) {
    // Nothing to show yet: a plain screen that says what is missing.
    out.setTo(cv::Scalar::all(40));
    cv::putText(out, !latest ? "waiting for robot state" : "waiting for images", {W / 20, H / 2},
                cv::FONT_HERSHEY_SIMPLEX, std::max(0.5, H / 700.0), cv::Scalar(220, 220, 220), 2,
                cv::LINE_AA);
    info.stale = true;
    info.render_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started)
            .count();
    return info;
  }
  const PastImageRecord& record = *selection.record;
  if (current_ != record.id) {
    // Only a change of background takes the store's writer lock.
    current_ = record.id;
    records_.setOnScreen(record.id);
  }
  info.has_background = true;
  info.record_id = record.id;
  info.record_stamp = record.stamp;
  info.pose_stamp = latest->stamp;
  info.world_T_robot = latest->world_T_robot;
  info.selection = selection.kind;

  // The past camera sees the robot at its current pose.
  const Pose3 camera_T_robot = record.world_T_camera().inverse() * latest->world_T_robot;
  const RobotDescription& robot = settings_.robot;
  info.zoom =
      computeZoom(record.camera, camera_T_robot, robot.body, robot.height(), settings_.zoom, W, H);
  const CameraModel& camera = info.zoom->output;
  info.origin_px = camera.project(camera_T_robot.translation());

  const auto [left, right] = ackermannWheelAngles(robot.kinematics, latest->steering);
  steeredPartTransforms(caster_.model(), left, right, part_transforms_);
  caster_.setPartTransforms(part_transforms_);  // re-commits only on a change
  caster_.render(camera, camera_T_robot.inverse(), settings_.shading, robot_layer_);

  line_layer_.clear(W, H);
  if (settings_.guide_lines) {
    polylines_.clear();
    for (const GuideLine& line :
         computeGuideLines(robot.kinematics, *latest, settings_.lines).lines) {
      polylines_.push_back({line.points_R, line.kind == GuideKind::kAxleExtension
                                               ? settings_.axle_style
                                               : settings_.path_style});
    }
    drawLines(camera, camera_T_robot, polylines_, line_layer_);
  }

  HudInfo hud;
  hud.background_age = (robot_now - record.stamp).count();
  hud.pose_age = (robot_now - latest->stamp).count();
  if (const RecordPtr newest = records_.newest())
    hud.newest_image_age = (robot_now - newest->stamp).count();
  hud.zoom = info.zoom->s;
  hud.link = settings_.link_label;
  hud.fallback = selection.fallback();
  info.stale = compositor_.stale(hud);
  compositor_.compose(*background, info.zoom->crop, &robot_layer_, &line_layer_, &hud, out);

  // The robot's drawn pixels, for metrics.
  const cv::Rect b = robot_layer_.bounds;
  if (b.area() > 0) {
    int x0 = b.x + b.width, y0 = b.y + b.height, x1 = -1, y1 = -1;
    for (int y = b.y; y < b.y + b.height; ++y) {
      const float* a = robot_layer_.alpha.ptr<float>(y);
      for (int x = b.x; x < b.x + b.width; ++x) {
        if (a[x] <= 0.5f) continue;
        ++info.robot_pixels;
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
    }
    if (info.robot_pixels > 0) info.robot_bbox = cv::Rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  }
  info.render_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  return info;
}

}  // namespace spir
