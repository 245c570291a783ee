// Uses the installed headers and libraries the way an embedding GUI would.
#include <spir/engine/pose_history.h>
#include <spir/engine/record_store.h>
#include <spir/raster/camera.h>

#include <cstdio>

int main() {
  spir::PoseHistory poses;
  for (int i = 0; i <= 10; ++i) {
    spir::RobotState s;
    s.stamp = spir::robotTime(0.1 * i);
    s.world_T_robot = spir::planarPose(0.1 * i, 0.0, 0.0);
    poses.insert(s);
  }
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(64, 48, 1.0);
  cv::Mat image(48, 64, CV_8UC3, cv::Scalar(40, 90, 200));
  spir::RecordStore store;
  const auto result = store.insert(
      {spir::robotTime(0.55), spir::encodeJpeg(image, 50), camera, spir::Pose3::Identity(), {}},
      &poses);
  if (!result.ok()) {
    std::printf("insert failed: %s\n", result.detail.c_str());
    return 1;
  }
  const double x = store.find(result.id)->world_T_robot.translation().x();
  std::printf("spir consumer: record %llu at x=%.3f, %zu record(s)\n",
              static_cast<unsigned long long>(result.id), x, store.size());
  return (x > 0.549 && x < 0.551) ? 0 : 1;
}
