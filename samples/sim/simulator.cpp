#include "sim/simulator.h"

#include <spir/log/mcap_log.h>

#include "sim/world.h"

#include <spir/engine/engine.h>
#include <spir/engine/jpeg.h>
#include <spir/engine/robot_file.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace spir::samples {

namespace {

SimSettings checked(SimSettings s) {
  if (!(s.duration > 0.0) || !(s.speed > 0.0) || s.width < 16 || s.height < 16 ||
      !(s.horizontal_fov > 0.0 && s.horizontal_fov < M_PI) || !(s.image_rate > 0.0) ||
      !(s.pose_rate > 0.0) || s.jpeg_quality < 1 || s.jpeg_quality > 100) {
    throw std::invalid_argument(
        "simulator: duration, speed, rates must be positive, size >= 16 px, fov in (0, 180) deg, "
        "JPEG quality in [1, 100]");
  }
  for (const double rate : {s.image_rate, s.command_rate}) {
    const double ratio = s.pose_rate / rate;
    if (!(rate > 0.0) || std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0) {
      throw std::invalid_argument(
          "simulator: the pose rate must be a whole multiple of the image and command rates");
    }
  }
  if (!(s.command_delay.count() >= 0.0 && s.command_delay.count() <= 60.0)) {
    throw std::invalid_argument("simulator: the command delay must lie in [0, 60] s");
  }
  if (s.speed > 100.0) {  // 1e20 m/s made rays Embree cannot take
    throw std::invalid_argument("simulator: the top speed must not exceed 100 m/s");
  }
  if (s.duration * s.pose_rate > 1e8) {
    throw std::invalid_argument("simulator: more than 1e8 poses (duration x pose rate)");
  }
  return s;
}

CameraModel cameraFor(const SimSettings& s) {
  if (s.lens == SimSettings::Lens::kFisheye) {
    const double f = 0.5 * s.width / (0.5 * s.horizontal_fov);
    return CameraModel(s.width, s.height, f, f, 0.5 * (s.width - 1), 0.5 * (s.height - 1),
                       Distortion::equidistant(0.0, 0.0, 0.0, 0.0));
  }
  const double vertical = 2.0 * std::atan(std::tan(s.horizontal_fov / 2) * s.height / s.width);
  return CameraModel::fromVerticalFov(s.width, s.height, vertical);
}

RobotDescription simRobot(const CameraModel& camera, double pose_rate) {
  RobotDescription robot = defaultRobotDescription();
  robot.camera = camera;
  robot.dynamics.control_period = 1.0 / pose_rate;  // a state per controller tick
  return robot;
}

}  // namespace

RobotDescription Simulator::robotFor(const SimSettings& settings) {
  const SimSettings s = checked(settings);
  return simRobot(cameraFor(s), s.pose_rate);
}

Simulator::Simulator(SimSettings settings)
    : settings_(checked(settings)),
      course_(Course::drivingSchool()),
      robot_(simRobot(cameraFor(settings_), settings_.pose_rate)),
      camera_(cameraFor(settings_)),
      world_(drivingSchoolWorld(course_)),
      robot_caster_(robotModelFor(robot_)) {
  Driver driver(course_, robot_.kinematics, settings_.speed, 4.0, settings_.seed);
  RobotState state;
  state.stamp = robotTime(0.0);
  state.world_T_robot = course_.poseAt(0.0);
  state.speed = settings_.speed;
  RobotPlant plant(robot_, settings_.disturbance, state, {ClockOffset{}, settings_.command_delay});
  const long every = std::lround(settings_.pose_rate / settings_.command_rate);
  const long samples = std::lround(settings_.duration * settings_.pose_rate);
  truth_.reserve(static_cast<std::size_t>(samples) + 1);
  truth_.push_back(plant.state());
  for (long i = 0; i < samples; ++i) {
    if (i % every == 0) {
      // The script sees the true state as it sends (station = robot clock).
      const DriveInputs wanted = driver.command(plant.state());
      const OperatorCommand command{stationTime(toSeconds(plant.state().stamp)), wanted.speed,
                                    wanted.steering};
      commands_.push_back(command);
      plant.send(command);
    }
    truth_.push_back(plant.step());
  }
}

RobotState Simulator::truthAt(RobotTime t) const {
  return spir::truthAt(truth_, t);
}

void Simulator::renderOnboard(const RobotState& state, cv::Mat& out) {
  renderWorld(world_, camera_, state.world_T_robot * robot_.robot_T_camera, world_layer_, out);
}

void Simulator::renderThirdPerson(const CameraModel& camera, const Pose3& world_T_camera,
                                  const RobotState& robot, cv::Mat& out, cv::Mat* robot_mask) {
  renderWorld(world_, camera, world_T_camera, world_layer_, out);
  const auto [left, right] = ackermannWheelAngles(robot_.kinematics, robot.steering);
  steeredPartTransforms(robot_caster_.model(), left, right, part_transforms_);
  robot_caster_.setPartTransforms(part_transforms_);
  ShadingSettings shading;
  robot_caster_.render(camera, robot.world_T_robot.inverse() * world_T_camera, shading,
                       robot_layer_);
  if (robot_mask) {
    robot_mask->create(out.size(), CV_8UC1);
    robot_mask->setTo(0);
  }
  const cv::Rect b = robot_layer_.bounds;
  for (int y = b.y; y < b.y + b.height; ++y) {
    const float* alpha = robot_layer_.alpha.ptr<float>(y);
    const float* depth = robot_layer_.depth.ptr<float>(y);
    const float* world_depth = world_layer_.depth.ptr<float>(y);
    const cv::Vec3b* colour = robot_layer_.colour.ptr<cv::Vec3b>(y);
    cv::Vec3b* row = out.ptr<cv::Vec3b>(y);
    for (int x = b.x; x < b.x + b.width; ++x) {
      const float a = alpha[x];
      if (a <= 0.0f || depth[x] >= world_depth[x]) continue;  // hidden by the world
      for (int c = 0; c < 3; ++c) {
        row[x][c] = cv::saturate_cast<uchar>(colour[x][c] * a + row[x][c] * (1.0f - a));
      }
      if (robot_mask && a > 0.5f) robot_mask->at<uchar>(y, x) = 255;
    }
  }
}

namespace {

// The drive into either writer (a directory's LogWriter, an MCAP session's
// McapLogWriter: the same calls).
template <class Writer>
std::size_t writeDrive(Writer& log, const std::vector<RobotState>& truth,
                       const std::vector<OperatorCommand>& commands, std::size_t every,
                       int jpeg_quality,
                       const std::function<void(const RobotState&, cv::Mat&)>& render,
                       const std::function<void(double)>& progress) {
  for (const OperatorCommand& command : commands) log.addCommand(command);
  cv::Mat frame;
  std::size_t images = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    log.addPose(truth[i]);
    if (i % every != 0) continue;
    render(truth[i], frame);
    log.addImage(truth[i].stamp, encodeJpeg(frame, jpeg_quality), truth[i].world_T_robot);
    ++images;
    if (progress) progress(static_cast<double>(i + 1) / truth.size());
  }
  log.close();
  if (progress) progress(1.0);
  return images;
}

}  // namespace

std::size_t Simulator::writeLog(const std::filesystem::path& dir,
                                const std::function<void(double)>& progress) {
  char source[160];
  std::snprintf(source, sizeof source,
                "spir_sim: driving-school course, seed %llu, %.1f s at %.2f m/s, %dx%d %.0f deg",
                static_cast<unsigned long long>(settings_.seed), settings_.duration,
                settings_.speed, settings_.width, settings_.height,
                settings_.horizontal_fov * 180.0 / M_PI);
  const std::size_t every =
      static_cast<std::size_t>(std::lround(settings_.pose_rate / settings_.image_rate));
  const auto render = [this](const RobotState& state, cv::Mat& frame) {
    renderOnboard(state, frame);
  };
  if (isMcapPath(dir)) {
    McapLogWriter log(dir, robot_, camera_, source, settings_.command_delay);
    log.setCentreLine(course_.centreLine());
    return writeDrive(log, truth_, commands_, every, settings_.jpeg_quality, render, progress);
  }
  LogWriter log(dir, robot_, camera_, source, true, settings_.command_delay);
  log.setCentreLine(course_.centreLine());
  return writeDrive(log, truth_, commands_, every, settings_.jpeg_quality, render, progress);
}

}  // namespace spir::samples
