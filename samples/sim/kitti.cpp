#include "sim/kitti.h"

#include <spir/engine/kinematics.h>
#include <spir/log/mcap_log.h>
#include <spir/util/file.h>
#include <spir/util/image_header.h>
#include <spir/util/utf8.h>

#include <spir/engine/jpeg.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <span>
#include <sstream>

namespace spir::samples {

namespace fs = std::filesystem;

namespace {

// The numbers of one whitespace-separated line, after an optional "NAME:".
std::vector<double> numbers(const fs::path& file, int line, std::string text) {
  if (const auto colon = text.find(':'); colon != std::string::npos) text = text.substr(colon + 1);
  std::istringstream in(text);
  std::vector<double> out;
  std::string word;
  while (in >> word) {
    char* end = nullptr;
    const double value = std::strtod(word.c_str(), &end);
    if (end == word.c_str() || *end != '\0' || !std::isfinite(value)) {
      throw LogError(file, line, "expected a number, got '" + word + "'");
    }
    out.push_back(value);
  }
  return out;
}

// A text file of the sequence, refused unread when it is not a regular file
// (a link to /dev/zero would never end) or larger than any KITTI file.
std::ifstream openText(const fs::path& path) {
  try {
    checkBoundedFile(path, kMaxKittiTextBytes);
  } catch (const InputError& e) {
    throw LogError(path, 0, e.problem());
  }
  std::ifstream in(path);
  if (!in) throw LogError(path, 0, "cannot read");
  skipByteOrderMark(in);
  return in;
}

}  // namespace

RobotDescription kittiCar(const Eigen::Vector3d& camera_xyz) {
  RobotDescription car;
  car.name = "kitti-passat";
  car.body = Eigen::AlignedBox3d(Eigen::Vector3d(-1.0, -0.9, 0.0), Eigen::Vector3d(3.8, 0.9, 1.5));
  car.kinematics = {DriveType::kAckermann, 2.7, 1.55, 0.6};
  car.wheel_radius = 0.32;
  car.robot_T_camera = poseFromXyzRpy(camera_xyz, Eigen::Vector3d::Zero()) * bodyToOptical();
  return car;
}

std::vector<Pose3> readKittiPoses(const fs::path& path) {
  std::ifstream in = openText(path);
  std::vector<Pose3> poses;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<double> v = numbers(path, line, text);
    if (v.size() != 12) {
      throw LogError(path, line,
                     "expected 12 numbers (a 3x4 pose), got " + std::to_string(v.size()));
    }
    Eigen::Matrix3d r;
    r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    // A shear or a scale has no place in a camera pose: R^T R must be I.
    const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (std::abs(r.determinant() - 1.0) > 1e-3 || off > 1e-3) {
      throw LogError(path, line,
                     "the rotation is not a rotation (det " + std::to_string(r.determinant()) +
                         ", |R^T R - I| " + std::to_string(off) + ")");
    }
    if (Eigen::Vector3d(v[3], v[7], v[11]).norm() > kMaxPoseDistance) {
      throw LogError(path, line, "the translation lies beyond 1e6 m");
    }
    Pose3 pose = Pose3::Identity();
    pose.linear() = Eigen::Quaterniond(r).normalized().toRotationMatrix();
    pose.translation() = Eigen::Vector3d(v[3], v[7], v[11]);
    poses.push_back(pose);
  }
  if (poses.empty()) throw LogError(path, 0, "no poses");
  return poses;
}

CameraModel readKittiCalib(const fs::path& path, int width, int height) {
  std::ifstream in = openText(path);
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<double> p = numbers(path, line, text);
    if (p.size() != 12) throw LogError(path, line, "expected 12 numbers (P0, 3x4)");
    if (!(p[0] > 0.0 && p[5] > 0.0)) throw LogError(path, line, "P0 needs positive focal lengths");
    // A rectified pinhole: no skew, and a last row of 0 0 1.
    if (std::abs(p[1]) > 1e-9 * p[0] || std::abs(p[4]) > 1e-9 || std::abs(p[8]) > 1e-9 ||
        std::abs(p[9]) > 1e-9 || std::abs(p[10] - 1.0) > 1e-9) {
      throw LogError(path, line,
                     "P0 is not a rectified pinhole [fx 0 cx tx; 0 fy cy ty; 0 0 1 tz]");
    }
    try {
      return CameraModel(width, height, p[0], p[5], p[2], p[6]);  // the first line is P0
    } catch (const std::invalid_argument& e) {
      throw LogError(path, line, std::string("P0: ") + e.what());
    }
  }
  throw LogError(path, 0, "no P0 line");
}

namespace {

// times.txt: one increasing number a line, one per pose; without the file,
// 10 Hz from 0.
std::vector<double> readKittiTimes(const fs::path& sequence, std::size_t n) {
  std::vector<double> times;
  const fs::path file = sequence / "times.txt";
  if (!fs::exists(file)) {
    for (std::size_t i = 0; i < n; ++i) times.push_back(0.1 * static_cast<double>(i));
    return times;
  }
  std::ifstream in = openText(file);
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<double> v = numbers(file, line, text);
    if (v.size() != 1) throw LogError(file, line, "expected one number");
    if (!times.empty() && v[0] <= times.back()) throw LogError(file, line, "times must increase");
    times.push_back(v[0]);
  }
  if (times.size() != n) {
    throw LogError(file, 0,
                   std::to_string(times.size()) + " times for " + std::to_string(n) + " poses");
  }
  return times;
}

fs::path kittiImagePath(const fs::path& image_dir, std::size_t i) {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.png", i);
  return image_dir / name;
}

// Robot poses in the z-up world, then speeds and yaw rates by central
// differences, and the bicycle steering angle that explains them; the
// drive's length into `result`.
std::vector<RobotState> kittiStates(const std::vector<Pose3>& kitti_T_camera,
                                    const std::vector<double>& times, const RobotDescription& robot,
                                    KittiImport& result) {
  const std::size_t n = kitti_T_camera.size();
  const Pose3 robot_T_camera = robot.robot_T_camera;
  std::vector<RobotState> states(n);
  for (std::size_t i = 0; i < n; ++i) {
    states[i].stamp = robotTime(times[i]);
    states[i].world_T_robot = robot_T_camera * kitti_T_camera[i] * robot_T_camera.inverse();
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t a = i == 0 ? 0 : i - 1;
    const std::size_t b = std::min(n - 1, i + 1);
    if (a == b) continue;
    const Pose3 step = states[a].world_T_robot.inverse() * states[b].world_T_robot;
    const double dt = times[b] - times[a];
    states[i].speed = step.translation().x() / dt;
    states[i].yaw_rate = std::atan2(step.linear()(1, 0), step.linear()(0, 0)) / dt;
    // Below walking pace the angle is noise over a near-zero step.
    states[i].steering =
        bicycleSteering(robot.kinematics.wheelbase, states[i].speed, states[i].yaw_rate, 0.5);
    if (i > 0) {
      result.length +=
          (states[i].world_T_robot.translation() - states[i - 1].world_T_robot.translation())
              .norm();
    }
  }
  return states;
}

// A frame of the sequence, decoded only once its header is within the
// frame budget (a 30000 x 30000 PNG header cost 5.1 GB decoded). Empty when
// it is missing or does not decode; LogError beyond the budget.
cv::Mat readKittiImage(const fs::path& file) {
  std::string bytes;
  try {
    bytes = readBoundedFile(file, kMaxKittiImageBytes);
  } catch (const InputError&) {
    return cv::Mat();
  }
  const std::span<const std::uint8_t> view(reinterpret_cast<const std::uint8_t*>(bytes.data()),
                                           bytes.size());
  const std::string refusal = imageBudgetRefusal(view, kMaxKittiPixels, 8192);
  if (!refusal.empty()) throw LogError(file, 0, refusal);
  const cv::Mat encoded(1, static_cast<int>(bytes.size()), CV_8UC1, bytes.data());
  return cv::imdecode(encoded, cv::IMREAD_COLOR);
}

// Written to a hidden temporary folder beside `out`, read back by the log's
// own reader, and only then renamed into place (over an earlier log that
// claimOutput allowed): a failed import leaves no log that looks whole, and
// no other folder is touched.
void writeKittiLog(const fs::path& sequence, const fs::path& image_dir, const fs::path& out,
                   const RobotDescription& robot, const std::vector<RobotState>& states,
                   const cv::Mat& first, int jpeg_quality) {
  const fs::path partial = temporaryBeside(out);
  try {
    LogWriter log(partial, robot, *robot.camera,
                  "spir_import_kitti: " + fs::absolute(sequence).lexically_normal().string());
    for (std::size_t i = 0; i < states.size(); ++i) {
      const fs::path file = kittiImagePath(image_dir, i);
      cv::Mat image = i == 0 ? first : readKittiImage(file);
      if (image.empty()) throw LogError(file, 0, "missing or not an image");
      if (image.size() != first.size()) throw LogError(file, 0, "size differs from frame 0");
      log.addPose(states[i]);
      log.addImage(states[i].stamp, encodeJpeg(image, jpeg_quality), states[i].world_T_robot);
    }
    log.close();
    readLog(partial);
    replaceOutput(partial, out);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(partial, ignored);
    throw;
  }
}

}  // namespace

KittiImport importKitti(const fs::path& sequence, const fs::path& out, const RobotDescription& car,
                        int jpeg_quality, bool force) {
  claimOutput(out, force, "--out", "a spir log", isSpirLog);
  fs::path image_dir = sequence / "image_l";
  if (!fs::is_directory(image_dir)) image_dir = sequence / "image_0";
  if (!fs::is_directory(image_dir)) throw LogError(sequence, 0, "no image_l/ or image_0/ folder");
  if (const PoseDefect d = checkPose(car.robot_T_camera); d != PoseDefect::kNone) {
    throw std::invalid_argument(std::string("the camera mount: ") + toString(d));
  }
  const std::vector<Pose3> kitti_T_camera = readKittiPoses(sequence / "poses.txt");
  const std::vector<double> times = readKittiTimes(sequence, kitti_T_camera.size());
  const cv::Mat first = readKittiImage(kittiImagePath(image_dir, 0));
  if (first.empty()) throw LogError(kittiImagePath(image_dir, 0), 0, "missing or not an image");
  RobotDescription robot = car;
  robot.camera = readKittiCalib(sequence / "calib.txt", first.cols, first.rows);

  KittiImport result;
  result.frames = kitti_T_camera.size();
  result.duration = times.back() - times.front();
  const std::vector<RobotState> states = kittiStates(kitti_T_camera, times, robot, result);
  writeKittiLog(sequence, image_dir, out, robot, states, first, jpeg_quality);
  return result;
}

}  // namespace spir::samples
