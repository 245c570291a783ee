// spir_ingest: how past image records come to be, step by step.
//
// A robot drives a circle. Its pose streams at 50 Hz and its camera sends a
// JPEG at 10 Hz; the link delivers some of them late, some twice, and some
// broken. This walkthrough feeds all of it into a PoseHistory and a
// RecordStore and shows what each kept, what each refused, and why.
//
//   spir_ingest [seconds=20]

#include <spir/engine/config.h>
#include <spir/engine/pose_history.h>
#include <spir/engine/record_store.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace {

// Ground truth: 1 m/s on a circle of radius 8 m.
spir::RobotState truth(double t) {
  constexpr double v = 1.0;
  constexpr double w = v / 8.0;
  spir::RobotState s;
  s.stamp = spir::robotTime(t);
  s.world_T_robot = spir::planarPose(std::sin(w * t) / w, (1 - std::cos(w * t)) / w, w * t);
  s.speed = v;
  s.yaw_rate = w;
  return s;
}

// What the camera sends: a frame with its number on it, JPEG quality 50 (the
// paper's SPIR setting).
std::vector<std::uint8_t> cameraFrame(int index, const spir::CameraModel& camera) {
  cv::Mat image(camera.height(), camera.width(), CV_8UC3, cv::Scalar(90, 120, 60));
  cv::rectangle(image, {0, camera.height() / 2}, {camera.width(), camera.height()},
                cv::Scalar(70, 70, 70), cv::FILLED);
  cv::putText(image, "frame " + std::to_string(index), {20, 40}, cv::FONT_HERSHEY_SIMPLEX, 1.0,
              cv::Scalar(255, 255, 255), 2);
  return spir::encodeJpeg(image, 50);
}

// Step 1: the pose stream. Every 97th sample arrives with a NaN, every 50th
// twice, and every 13th one 0.3 s late (out of order).
void feedPoses(double duration, spir::PoseHistory& poses) {
  std::vector<spir::RobotState> late;
  for (int i = 0; i <= static_cast<int>(duration * 50); ++i) {
    spir::RobotState s = truth(i * 0.02);
    if (i % 97 == 96) s.world_T_robot.translation().x() = std::nan("");
    if (i % 13 == 12) {
      late.push_back(s);
      continue;
    }
    poses.insert(s);
    if (i % 50 == 49) poses.insert(s);
    if (late.size() == 15) {
      for (const auto& l : late) poses.insert(l);
      late.clear();
    }
  }
  for (const auto& l : late) poses.insert(l);
}

// Step 2: the images. The capture pose is looked up in the history at the
// capture stamp. Every 17th is cut short in transit and every 23rd is a PNG
// by mistake.
void feedImages(double duration, const spir::CameraModel& camera, const spir::Pose3& mount,
                const spir::PoseHistory& poses, spir::RecordStore& store) {
  for (int i = 0; i < static_cast<int>(duration * 10); ++i) {
    spir::ImageMessage message{spir::robotTime(i * 0.1), cameraFrame(i, camera), camera, mount,
                               std::nullopt};
    if (i % 17 == 16) message.jpeg.resize(message.jpeg.size() * 2 / 3);
    if (i % 23 == 22) message.jpeg = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const auto result = store.insert(std::move(message), &poses);
    if (!result.ok() && i < 40) {
      std::printf("  image %3d refused: %s\n", i, result.detail.c_str());
    }
    // Step 3: pin what would be on screen (here simply the newest record).
    if (result.ok() && i % 20 == 0) store.setOnScreen(result.id);
  }
}

// Step 4: what each kept and refused.
void printCounts(const spir::PoseHistory& poses, const spir::RecordStore& store) {
  std::printf("\npose history: %zu samples kept, %llu refused\n", poses.size(),
              static_cast<unsigned long long>(poses.rejected()));
  for (auto outcome : {spir::StateInsert::kDuplicate, spir::StateInsert::kNonFinitePose,
                       spir::StateInsert::kTooOld}) {
    std::printf("  %-45s %llu\n", spir::toString(outcome),
                static_cast<unsigned long long>(poses.count(outcome)));
  }
  std::printf("record store: %zu records (%.1f KiB of JPEG), %llu evicted, %llu refused\n",
              store.size(), store.bytes() / 1024.0,
              static_cast<unsigned long long>(store.evicted()),
              static_cast<unsigned long long>(store.rejected()));
  for (auto outcome : {spir::RecordInsert::kCorruptData, spir::RecordInsert::kNotJpeg,
                       spir::RecordInsert::kNoPose}) {
    std::printf("  %-45s %llu\n", spir::toString(outcome),
                static_cast<unsigned long long>(store.count(outcome)));
  }
}

// Step 5: the records are geometry: the worst capture position against the
// ground truth, in m.
double worstCaptureError(const spir::RecordStore& store) {
  double worst = 0.0;
  for (const spir::RecordPtr& record : store.snapshot()) {
    const double t = spir::toSeconds(record->stamp);
    worst = std::max(
        worst, (record->world_T_robot.translation() - truth(t).world_T_robot.translation()).norm());
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  const double duration = argc > 1 ? std::atof(argv[1]) : 20.0;
  if (!(duration > 0.0)) {
    std::fprintf(stderr, "usage: spir_ingest [seconds > 0]\n");
    return 2;
  }
  const spir::RobotDescription robot = spir::defaultRobotDescription();
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(640, 480, 60.0 * M_PI / 180);
  spir::PoseHistory poses(spir::PoseHistory::Options{spir::Seconds(30.0)});
  feedPoses(duration, poses);
  spir::RecordStore::Options options;
  options.max_records = 64;  // the store keeps at most 64 records
  spir::RecordStore store(options);
  feedImages(duration, camera, robot.robot_T_camera, poses, store);
  printCounts(poses, store);
  const double worst = worstCaptureError(store);
  std::printf("capture poses vs ground truth: worst error %.2e m over %zu records\n", worst,
              store.size());
  if (const auto on_screen = store.onScreen()) {
    std::printf("on screen: record %llu (kept through eviction)\n",
                static_cast<unsigned long long>(*on_screen));
  }
  return worst < 1e-6 ? 0 : 1;
}
