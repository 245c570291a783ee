// Uses the installed headers and libraries the way an embedding GUI would:
// the README's Engine snippet, then a check of what it drew; then records
// the session with spir::log and plays it back into a second engine.
#include <spir/engine/engine.h>
#include <spir/log/frames_csv.h>
#include <spir/log/log.h>
#include <spir/log/log_player.h>
#include <spir/util/percentile.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace {

// Records states and one image, reads the log back and plays it into an
// engine over an ideal link: the image comes back with its capture pose.
bool recordAndReplay(const spir::RobotDescription& robot, const spir::CameraModel& camera,
                     const std::vector<std::uint8_t>& jpeg) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "spir_consumer_log";
  std::filesystem::remove_all(dir);
  {
    spir::LogWriter writer(dir, robot, camera, "spir consumer");
    for (int i = 0; i <= 50; ++i) {
      spir::RobotState state;
      state.stamp = spir::robotTime(0.02 * i);
      state.world_T_robot = spir::planarPose(0.02 * i, 0.0, 0.0);
      writer.addPose(state);
    }
    writer.addImage(spir::robotTime(0.5), jpeg, spir::planarPose(0.5, 0.0, 0.0));
  }
  const spir::Log log = spir::readLog(dir);
  spir::LogPlayer player(log, spir::LinkModel(spir::linkPreset("ideal"), 1));
  spir::Engine replayed(spir::EngineSettings{}, spir::defaultRobotModel());
  spir::PlaybackCounts counts;
  player.pushArrived(replayed, spir::stationTime(1.0), log.robot.robot_T_camera, counts);
  spir::FramesCsvRow row;
  row.set("frame", "0");
  std::printf(
      "spir consumer: log of %zu states and %zu image replayed, %zu record; frames.csv "
      "has %zu columns\n",
      log.poses.size(), log.images.size(), replayed.records().size(),
      spir::framesCsvColumns().size());
  return log.poses.size() == 51 && counts.images == 1 && replayed.records().size() == 1 &&
         row.text().rfind("0,", 0) == 0;
}

}  // namespace

int main() {
  spir::Engine engine(spir::EngineSettings{}, spir::defaultRobotModel());
  const spir::RobotDescription& robot = engine.settings().robot;
  for (int i = 0; i <= 300; ++i) {
    spir::RobotState state;
    state.stamp = spir::robotTime(0.02 * i);
    state.world_T_robot = spir::planarPose(0.02 * i, 0.0, 0.0);
    state.speed = 1.0;
    engine.pushState(state);
  }
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(64, 48, 1.0);
  const cv::Mat image(48, 64, CV_8UC3, cv::Scalar(40, 90, 200));
  const auto result = engine.pushImage(
      {spir::robotTime(0.55), spir::encodeJpeg(image, 50), camera, robot.robot_T_camera, {}});
  if (!result.ok()) {
    std::printf("insert failed: %s\n", result.detail.c_str());
    return 1;
  }
  const double x = engine.records().find(result.id)->world_T_robot.translation().x();
  cv::Mat frame(240, 320, CV_8UC3);
  const spir::FrameInfo info = engine.renderFrame(spir::stationTime(6.0), frame);
  // The closed loop: a command, and the view switched to predict from it.
  engine.pushCommand({spir::stationTime(5.0), 1.0, 0.0});
  spir::ViewSettings view = engine.view();
  view.prediction.mode = spir::PredictionMode::kCommands;
  engine.setView(view);
  const spir::FrameInfo predicted = engine.renderFrame(spir::stationTime(6.5), frame);
  std::printf(
      "spir consumer: record %llu at x=%.3f, frame with %d robot pixels, predicted "
      "%.2f s to x=%.2f\n",
      static_cast<unsigned long long>(result.id), x, info.robot_pixels, predicted.horizon.count(),
      predicted.world_T_robot.translation().x());
  const bool ahead = predicted.world_T_robot.translation().x() > 6.4;
  const bool replayed = recordAndReplay(robot, camera, spir::encodeJpeg(image, 50));
  // The ground floor is installed too: the percentile the summaries report.
  const bool floor = spir::percentile({info.render_ms, predicted.render_ms}, 1.0) ==
                     std::max(info.render_ms, predicted.render_ms);
  return (x > 0.549 && x < 0.551 && info.has_background && info.robot_pixels > 0 && ahead &&
          replayed && floor)
             ? 0
             : 1;
}
