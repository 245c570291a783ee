// End to end through spir::Engine: selection, zoom, steered wheels, ray
// casting, guide lines, compositing and HUD, for the built-in UGV, the Husky
// (../shared/data; an error when absent) and a synthetic 200k-triangle mesh,
// AA on and off, on 1 and 2 threads.
//
//   BM_EngineFrame   one frame after another through renderFrame() (latency)
//   BM_Pipeline      frames through FrameSource's TBB pipeline, unpaced
//                    (throughput: stages of consecutive frames overlap)
//
// Counters: fps, and headroom against 30 and 60 fps (target period / frame
// time; >= 1 meets the target).

#include <spir/engine/engine.h>
#include <spir/engine/frame_source.h>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>
#include <tbb/global_control.h>

#include <filesystem>
#include <map>
#include <memory>

namespace {

const std::filesystem::path kShared = SPIR_SHARED_DATA_DIR;

std::optional<spir::RobotModel> loadModel(int which) {
  if (which == 0) return spir::defaultRobotModel();
  if (which == 2) {
    // A 448-segment sphere (200,704 triangles) in the UGV's body box.
    spir::TriangleMesh mesh = spir::sphereMesh(0.5f, 448, {0.6f, 0.6f, 0.2f});
    for (auto& p : mesh.positions)
      p = p.cwiseProduct(Eigen::Vector3f(1.6f, 0.7f, 0.7f)) + Eigen::Vector3f(0.5f, 0, 0.35f);
    return spir::meshRobotModel(std::move(mesh), "synthetic-200k");
  }
  const auto urdf = kShared / "husky/urdf/husky.urdf";
  if (!std::filesystem::exists(urdf)) return std::nullopt;
  spir::UrdfOptions options;
  options.packages = {{"husky_description", kShared / "husky"}};
  return spir::loadUrdfModel(urdf, options);
}

// Each model is loaded once per process (the Husky's Collada files take a
// while), then copied for each benchmark's engine.
std::optional<spir::RobotModel> model(int which) {
  static std::map<int, std::optional<spir::RobotModel>> loaded;
  auto it = loaded.find(which);
  if (it == loaded.end()) it = loaded.emplace(which, loadModel(which)).first;
  return it->second;
}

// An engine on a gentle left curve at 1 m/s: states at 50 Hz for 20 s,
// 640x480 images at 10 Hz. Null (and the benchmark skipped) without the model.
std::unique_ptr<spir::Engine> drivingEngine(benchmark::State& state, int which, bool antialias) {
  std::optional<spir::RobotModel> robot_model = model(which);
  if (!robot_model) {
    state.SkipWithError("../shared/data/husky is absent: Husky benchmark skipped");
    return nullptr;
  }
  spir::EngineSettings settings;
  settings.view.zoom.mode = spir::ZoomMode::kRobotCentred;
  settings.view.selection = spir::SelectionRule::kInView;
  settings.view.shading.antialias = antialias;
  auto engine = std::make_unique<spir::Engine>(settings, std::move(*robot_model));
  const spir::RobotDescription& robot = engine->settings().robot;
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
    engine->pushState(s);
    if (i % 5 == 0) engine->pushImage({s.stamp, jpeg, camera, robot.robot_T_camera, s.world_T_robot});
  }
  return engine;
}

void rateCounters(benchmark::State& state, double frames) {
  state.counters["fps"] = benchmark::Counter(frames, benchmark::Counter::kIsRate);
  state.counters["headroom30"] = benchmark::Counter(frames / 30.0, benchmark::Counter::kIsRate);
  state.counters["headroom60"] = benchmark::Counter(frames / 60.0, benchmark::Counter::kIsRate);
}

// Args: model (0 UGV, 1 Husky, 2 synthetic 200k), width, height, AA, threads.
void BM_EngineFrame(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(4)));
  const std::unique_ptr<spir::Engine> engine =
      drivingEngine(state, static_cast<int>(state.range(0)), state.range(3) != 0);
  if (!engine) return;
  cv::Mat out(static_cast<int>(state.range(2)), static_cast<int>(state.range(1)), CV_8UC3);
  spir::FrameInfo info = engine->renderFrame(spir::stationTime(20.0), out);  // warm-up
  for (auto _ : state) {
    info = engine->renderFrame(spir::stationTime(20.0), out);
    benchmark::DoNotOptimize(out.data);
  }
  if (!info.has_background) state.SkipWithError("no background selected");
  rateCounters(state, static_cast<double>(state.iterations()));
  state.counters["robot_px"] = info.robot_pixels;
}
BENCHMARK(BM_EngineFrame)
    ->ArgsProduct({{0, 1, 2}, {640}, {480}, {0, 1}, {1, 2}})
    ->ArgsProduct({{0, 1, 2}, {1280}, {720}, {0, 1}, {1, 2}})
    ->ArgsProduct({{0, 1, 2}, {1920}, {1080}, {0, 1}, {1, 2}})
    ->ArgNames({"model", "w", "h", "aa", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Args: model, width, height, AA, threads. 10 frames per iteration through
// the pipeline, unpaced; the display clock advances 1/30 s a frame, so every
// frame moves the robot and re-steers the wheels.
void BM_Pipeline(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(4)));
  const std::unique_ptr<spir::Engine> engine =
      drivingEngine(state, static_cast<int>(state.range(0)), state.range(3) != 0);
  if (!engine) return;
  spir::FrameSourceSettings settings;
  settings.width = static_cast<int>(state.range(1));
  settings.height = static_cast<int>(state.range(2));
  settings.paced = false;
  int tick = 0;
  settings.clock = [&tick] { return spir::stationTime(15.0 + (tick++ % 150) / 30.0); };
  std::uint64_t with_background = 0;
  spir::FrameSource source(*engine, settings,
                           [&](const cv::Mat& frame, const spir::FrameInfo& info) {
                             benchmark::DoNotOptimize(frame.data);
                             with_background += info.has_background;
                           });
  constexpr int kFrames = 10;
  // Warm up first: the first frame through each token allocates and
  // first-touches its buffers (about 60 MB a token at 1920x1080, some 400 ms
  // of page faults here for the 3), which would otherwise dominate a short run.
  source.run(settings.max_live_frames);
  const std::uint64_t warm_up = source.stats().delivered;
  for (auto _ : state) source.run(kFrames);
  if (with_background != source.stats().delivered || warm_up == 0) {
    state.SkipWithError("frames without background");
  }
  rateCounters(state, static_cast<double>(state.iterations()) * kFrames);
  state.counters["dropped"] = static_cast<double>(source.stats().dropped);
}
BENCHMARK(BM_Pipeline)
    ->ArgsProduct({{0, 1, 2}, {640}, {480}, {1}, {1, 2}})
    ->ArgsProduct({{0, 1, 2}, {1280}, {720}, {1}, {1, 2}})
    ->ArgsProduct({{0, 1, 2}, {1920}, {1080}, {1}, {1, 2}})
    ->Args({1, 640, 480, 0, 2})
    ->Args({1, 1280, 720, 0, 2})
    ->Args({1, 1920, 1080, 0, 2})
    ->ArgNames({"model", "w", "h", "aa", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
