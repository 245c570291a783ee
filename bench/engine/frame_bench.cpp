// One whole display frame through spir::Engine::renderFrame: selection, zoom,
// steered wheels, ray casting with AA, guide lines, compositing and HUD, for
// the built-in UGV and the Husky (../shared/data; an error when absent).
// Single-threaded caller, the library's TBB tiles inside (2 cores).

#include <spir/engine/engine.h>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>
#include <memory>

namespace {

const std::filesystem::path kShared = SPIR_SHARED_DATA_DIR;

std::optional<spir::RobotModel> model(int which) {
  if (which == 0) return spir::defaultRobotModel();
  const auto urdf = kShared / "husky/urdf/husky.urdf";
  if (!std::filesystem::exists(urdf)) return std::nullopt;
  spir::UrdfOptions options;
  options.packages = {{"husky_description", kShared / "husky"}};
  return spir::loadUrdfModel(urdf, options);
}

// Args: model (0 UGV, 1 Husky), width, height.
void BM_EngineFrame(benchmark::State& state) {
  std::optional<spir::RobotModel> robot_model = model(static_cast<int>(state.range(0)));
  if (!robot_model) {
    state.SkipWithError("../shared/data/husky is absent: Husky benchmark skipped");
    return;
  }
  spir::EngineSettings settings;
  settings.zoom.mode = spir::ZoomMode::kRobotCentred;
  settings.selection = spir::SelectionRule::kInView;
  spir::Engine engine(settings, std::move(*robot_model));
  const spir::RobotDescription& robot = engine.settings().robot;
  // A gentle left curve at 1 m/s, states at 50 Hz, 640x480 images at 10 Hz.
  const auto pose = [](double t) {
    const double w = 0.1;
    return spir::planarPose(std::sin(w * t) / w, (1 - std::cos(w * t)) / w, w * t);
  };
  cv::Mat frame(480, 640, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(frame, cv::RNG::UNIFORM, 40, 200);
  cv::GaussianBlur(frame, frame, {7, 7}, 2.0);
  const std::vector<std::uint8_t> jpeg = spir::encodeJpeg(frame, 50);
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(640, 480, M_PI / 3);
  for (int i = 0; i <= 1000; ++i) {
    spir::RobotState s;
    s.stamp = spir::robotTime(0.02 * i);
    s.world_T_robot = pose(0.02 * i);
    s.speed = 1.0;
    s.steering = 0.1;
    engine.pushState(s);
    if (i % 5 == 0) engine.pushImage({s.stamp, jpeg, camera, robot.robot_T_camera, s.world_T_robot});
  }
  cv::Mat out(static_cast<int>(state.range(2)), static_cast<int>(state.range(1)), CV_8UC3);
  spir::FrameInfo info;
  for (auto _ : state) {
    info = engine.renderFrame(spir::stationTime(20.0), out);
    benchmark::DoNotOptimize(out.data);
  }
  if (!info.has_background) state.SkipWithError("no background selected");
  state.counters["fps"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                             benchmark::Counter::kIsRate);
  state.counters["robot_px"] = info.robot_pixels;
}
BENCHMARK(BM_EngineFrame)
    ->Args({0, 640, 480})
    ->Args({0, 1280, 720})
    ->Args({1, 640, 480})
    ->Args({1, 1280, 720})
    ->Args({1, 1920, 1080})
    ->ArgNames({"model", "w", "h"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
