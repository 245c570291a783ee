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
#include <tbb/global_control.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <memory>
#include <thread>
#include <vector>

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
std::unique_ptr<spir::Engine> drivingEngine(
    benchmark::State& state, int which, bool antialias,
    spir::PredictionMode prediction = spir::PredictionMode::kOff, bool ghost = false,
    double uplink_delay = 0.5) {
  std::optional<spir::RobotModel> robot_model = model(which);
  if (!robot_model) {
    state.SkipWithError("../shared/data/husky is absent: Husky benchmark skipped");
    return nullptr;
  }
  spir::EngineSettings settings;
  settings.view.zoom.mode = spir::ZoomMode::kRobotCentred;
  settings.view.selection = spir::SelectionRule::kInView;
  settings.view.shading.antialias = antialias;
  settings.view.prediction.mode = prediction;
  settings.view.ghost.enabled = ghost;
  settings.uplink_delay = spir::Seconds(uplink_delay);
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
    // The operator's commands at 25 Hz, a slow weave (what prediction reads).
    if (i % 2 == 0)
      engine->pushCommand({spir::stationTime(0.02 * i), 1.0, 0.1 + 0.1 * std::sin(0.02 * i)});
    if (i % 5 == 0)
      engine->pushImage({s.stamp, jpeg, camera, robot.robot_T_camera, s.world_T_robot});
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

// 1280x720 frames 0.6 s past the newest state (its pose 0.6 s old, as on
// the paper's link), one after another; the last frame's info.
spir::FrameInfo timeViewFrames(benchmark::State& state, spir::Engine& engine) {
  cv::Mat out(720, 1280, CV_8UC3);
  spir::FrameInfo info = engine.renderFrame(spir::stationTime(20.6), out);  // warm-up
  for (auto _ : state) {
    info = engine.renderFrame(spir::stationTime(20.6), out);
    benchmark::DoNotOptimize(out.data);
  }
  if (!info.has_background) state.SkipWithError("no background selected");
  return info;
}

// What prediction and the ghost add to a frame, side by side in one run.
// Args: model, prediction (0 off, 1 dead reckoning, 2 commands), ghost. At
// 1280x720 with AA on 2 threads, 0.6 s past the newest state (its pose is
// 0.6 s old, as on the paper's link).
void BM_EngineFrameView(benchmark::State& state) {
  const auto mode = static_cast<spir::PredictionMode>(state.range(1));
  const std::unique_ptr<spir::Engine> engine =
      drivingEngine(state, static_cast<int>(state.range(0)), true, mode, state.range(2) != 0);
  if (!engine) return;
  const spir::FrameInfo info = timeViewFrames(state, *engine);
  if (state.range(2) != 0 && !info.ghost_drawn) state.SkipWithError("no ghost drawn");
  rateCounters(state, static_cast<double>(state.iterations()));
  state.counters["horizon_s"] = info.horizon.count();
}
BENCHMARK(BM_EngineFrameView)
    ->ArgsProduct({{0, 1}, {0, 1, 2}, {0}})
    ->ArgsProduct({{0, 1}, {2}, {1}})
    ->ArgNames({"model", "prediction", "ghost"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// What each element of "the view keeps its promise" costs a frame, side by
// side in one run: 1280x720, AA, 2 threads, 0.6 s past the newest state
// with an uplink delay of 0.5 s (0 where the committed start is not
// drawn). Args: model (0 UGV, 1 Husky), element:
// 0 none of them, 1 the contact shadow, 2 the time marks and the committed
// path start, 3 the inset, 4 all three.
void BM_EngineFrameElements(benchmark::State& state) {
  const int element = static_cast<int>(state.range(1));
  const bool lines = element == 2 || element == 4;  // the committed start needs a delay
  const std::unique_ptr<spir::Engine> engine =
      drivingEngine(state, static_cast<int>(state.range(0)), true, spir::PredictionMode::kOff,
                    false, lines ? 0.5 : 0.0);
  if (!engine) return;
  spir::ViewSettings view = engine->view();
  view.shadow = element == 1 || element == 4 ? 0.8f : 0.0f;
  view.lines.marks = lines ? spir::MarkSpacing::kSeconds : spir::MarkSpacing::kNone;
  view.inset = element == 3 || element == 4;
  engine->setView(view);
  timeViewFrames(state, *engine);
  rateCounters(state, static_cast<double>(state.iterations()));
}
BENCHMARK(BM_EngineFrameElements)
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3, 4}})
    ->ArgNames({"model", "element"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The engine's added latency: from pushState() of a sample to the first
// frame a paced 60 Hz FrameSource hands its sink that shows it (UGV,
// 1280x720, AA). A producer pushes a new state every 20 ms for 3 s. Target:
// p99 at most one display period plus one frame's render time.
void BM_StateToSinkLatency(benchmark::State& state) {
  const std::unique_ptr<spir::Engine> engine = drivingEngine(state, 0, true);
  if (!engine) return;
  using Clock = std::chrono::steady_clock;
  constexpr int kSamples = 150;
  std::vector<Clock::time_point> pushed(kSamples);
  std::vector<double> latency_ms;
  double render_ms = 0.0;
  std::uint64_t rendered = 0;
  for (auto _ : state) {
    int shown = -1;
    spir::FrameSourceSettings settings;
    settings.rate = 60.0;
    // Display time runs in real time from 20 s, as the states arrive.
    const Clock::time_point start = Clock::now();
    settings.clock = [start] {
      return spir::stationTime(20.0 + std::chrono::duration<double>(Clock::now() - start).count());
    };
    spir::FrameSource source(*engine, settings, [&](const cv::Mat&, const spir::FrameInfo& info) {
      render_ms += info.render_ms;
      ++rendered;
      const int sample =
          static_cast<int>(std::lround((toSeconds(info.pose_stamp) - 20.0) / 0.02)) - 1;
      if (sample > shown && sample < kSamples) {
        latency_ms.push_back(
            std::chrono::duration<double, std::milli>(Clock::now() - pushed[sample]).count());
        shown = sample;
      }
    });
    source.start();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (int i = 0; i < kSamples; ++i) {
      spir::RobotState s = *engine->poses().newest();
      s.stamp = spir::robotTime(20.0 + 0.02 * (i + 1));
      pushed[i] = Clock::now();
      engine->pushState(s);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    source.stop();
  }
  if (latency_ms.empty()) {
    state.SkipWithError("no pushed state reached the sink");
    return;
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  const auto at = [&](double p) {
    return latency_ms[std::min(
        latency_ms.size() - 1,
        static_cast<std::size_t>(p * static_cast<double>(latency_ms.size())))];
  };
  const double mean_render = render_ms / static_cast<double>(std::max<std::uint64_t>(rendered, 1));
  state.counters["p50_ms"] = at(0.50);
  state.counters["p99_ms"] = at(0.99);
  state.counters["max_ms"] = latency_ms.back();
  state.counters["target_ms"] = 1000.0 / 60.0 + mean_render;
  state.counters["samples"] = static_cast<double>(latency_ms.size());
}
BENCHMARK(BM_StateToSinkLatency)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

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
