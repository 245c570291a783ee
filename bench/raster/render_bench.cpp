// Raster benchmarks: ray casting the robot, drawing guide lines, composing.
//
// The robot is framed as the zoom frames it: k = 0.25 of the view height,
// seen from behind and above. Models: the built-in UGV, the Husky from
// ../shared/data (about 136k triangles; reported as an error when absent) and
// a synthetic 200k-triangle mesh. Frame-rate counters: fps and headroom
// against 30 and 60 fps (target period / measured time).

#include <spir/raster/compositor.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

namespace {

const std::filesystem::path kShared = SPIR_SHARED_DATA_DIR;

enum Model { kUgv = 0, kHusky = 1, kSynthetic = 2 };

const spir::RayCaster* caster(Model which) {
  static std::map<Model, std::unique_ptr<spir::RayCaster>> casters;
  if (auto it = casters.find(which); it != casters.end()) return it->second.get();
  std::optional<spir::RobotModel> model;
  switch (which) {
    case kUgv:
      model = spir::defaultRobotModel();
      break;
    case kHusky: {
      const auto urdf = kShared / "husky/urdf/husky.urdf";
      if (!std::filesystem::exists(urdf)) return nullptr;
      spir::UrdfOptions options;
      options.packages = {{"husky_description", kShared / "husky"}};
      model = spir::loadUrdfModel(urdf, options);
      break;
    }
    case kSynthetic: {
      // A 448-segment sphere (200,704 triangles) squashed to a robot-like box.
      spir::TriangleMesh mesh = spir::sphereMesh(0.5f, 448, {0.6f, 0.6f, 0.2f});
      for (auto& p : mesh.positions)
        p = p.cwiseProduct(Eigen::Vector3f(1.6f, 0.7f, 0.7f)) + Eigen::Vector3f(0.5f, 0, 0.35f);
      model = spir::meshRobotModel(std::move(mesh), "synthetic-200k");
      break;
    }
  }
  return casters.emplace(which, std::make_unique<spir::RayCaster>(std::move(*model)))
      .first->second.get();
}

struct View {
  spir::CameraModel camera;
  Eigen::Isometry3d robot_T_camera;
};

// A 60-degree camera behind and above the robot at the distance where the
// robot's height is a quarter of the view's.
View view(const spir::RayCaster& c, int width, int height) {
  const Eigen::AlignedBox3d box = c.model().bounds();
  const double h = box.sizes().z();
  const double distance = h / (2 * 0.25 * std::tan(M_PI / 6));
  const Eigen::Vector3d target = box.center();
  const Eigen::Vector3d eye =
      target + Eigen::Vector3d(-distance * 0.94, 0.3 * distance * 0.2, distance * 0.34);
  const Eigen::Vector3d f = (target - eye).normalized();
  const Eigen::Vector3d r = f.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << r, f.cross(r), f;
  t.translation() = eye;
  return {spir::CameraModel::fromVerticalFov(width, height, M_PI / 3), t};
}

// Frame-rate counters from the measured real time per iteration.
void frameCounters(benchmark::State& state) {
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["headroom_30"] = benchmark::Counter(static_cast<double>(state.iterations()) / 30.0,
                                                     benchmark::Counter::kIsRate);
  state.counters["headroom_60"] = benchmark::Counter(static_cast<double>(state.iterations()) / 60.0,
                                                     benchmark::Counter::kIsRate);
}

// Args: model, width, height, antialias, threads.
void BM_RenderRobot(benchmark::State& state) {
  const Model which = static_cast<Model>(state.range(0));
  const spir::RayCaster* c = caster(which);
  if (!c) {
    state.SkipWithError("../shared/data/husky is absent: Husky benchmark skipped");
    return;
  }
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(4)));
  const View v = view(*c, static_cast<int>(state.range(1)), static_cast<int>(state.range(2)));
  spir::ShadingSettings shading;
  shading.antialias = state.range(3) != 0;
  spir::RobotLayer layer;
  spir::RenderStats stats;
  for (auto _ : state) {
    stats = c->render(v.camera, v.robot_T_camera, shading, layer);
    benchmark::DoNotOptimize(layer.alpha.data);
  }
  frameCounters(state);
  state.counters["rays"] = static_cast<double>(stats.primary_rays + stats.extra_rays);
  state.counters["primary"] = static_cast<double>(stats.primary_rays);
  state.counters["outline_px"] = static_cast<double>(stats.refined_pixels - stats.interior_pixels);
  state.counters["interior_px"] = static_cast<double>(stats.interior_pixels);
  state.counters["triangles"] = static_cast<double>(c->model().triangleCount());
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(stats.primary_rays + stats.extra_rays));
}

void renderArgs(benchmark::internal::Benchmark* b) {
  for (int model : {kUgv, kHusky, kSynthetic}) {
    for (auto [w, h] : {std::pair{640, 480}, std::pair{1280, 720}, std::pair{1920, 1080}}) {
      for (int aa : {1, 0}) {
        for (int threads : {2, 1}) b->Args({model, w, h, aa, threads});
      }
    }
  }
  b->ArgNames({"model", "w", "h", "aa", "threads"});
}
BENCHMARK(BM_RenderRobot)->Apply(renderArgs)->Unit(benchmark::kMillisecond)->UseRealTime();

// The built-in UGV through a camera with real lens distortion (plumb_bob,
// k1 = -0.28), as a robot's camera_info gives it.
void BM_RenderDistorted(benchmark::State& state) {
  const spir::RayCaster* c = caster(kUgv);
  View v = view(*c, static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const spir::CameraModel& k = v.camera;
  v.camera = spir::CameraModel(k.width(), k.height(), k.fx(), k.fy(), k.cx(), k.cy(),
                               {-0.28, 0.09, 0.0012, -0.0008, -0.01});
  spir::RobotLayer layer;
  for (auto _ : state) {
    c->render(v.camera, v.robot_T_camera, {}, layer);
    benchmark::DoNotOptimize(layer.alpha.data);
  }
  frameCounters(state);
}
BENCHMARK(BM_RenderDistorted)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Guide lines: 2 axle lines and 2 dashed 6 m paths of 0.5 m segments.
void BM_Lines(benchmark::State& state) {
  const View v =
      view(*caster(kUgv), static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  std::vector<spir::Polyline3> lines;
  spir::LineStyle dashed;
  dashed.pattern = spir::LinePattern::kDashed;
  for (double side : {0.3, -0.3}) {
    lines.push_back({{{1.0, side, 0}, {0.0, 3.2, 0}}, {}});
    spir::Polyline3 arc{{}, dashed};
    for (int i = 0; i <= 24; ++i) {
      arc.points.push_back(Eigen::Vector3d(0, 3.2, 0) +
                           Eigen::AngleAxisd(0.08 * i, Eigen::Vector3d::UnitZ()) *
                               Eigen::Vector3d(1.0, side - 3.2, 0));
    }
    lines.push_back(arc);
  }
  spir::LineLayer layer;
  const Eigen::Isometry3d camera_T_robot = v.robot_T_camera.inverse();
  for (auto _ : state) {
    layer.clear(v.camera.width(), v.camera.height());
    benchmark::DoNotOptimize(spir::drawLines(v.camera, camera_T_robot, lines, layer));
  }
  frameCounters(state);
}
BENCHMARK(BM_Lines)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Args({1920, 1080})
    ->Unit(benchmark::kMicrosecond);

// What the compose benchmarks blend: the UGV's layer, empty lines, a noise
// background and a HUD, at the output size.
struct ComposeScene {
  spir::RobotLayer robot;
  spir::LineLayer lines;
  cv::Mat background;
  cv::Mat out;
  spir::HudText hud{"background 1.9 s old   pose 0.50 s old   zoom 1.60x", "paper-spir", "", "",
                    ""};
  spir::PixelRect crop;

  ComposeScene(int w, int h)
      : background(480, 640, CV_8UC3), out(h, w, CV_8UC3), crop{100.0, 80.0, 400.0, 400.0 * h / w} {
    const View v = view(*caster(kUgv), w, h);
    caster(kUgv)->render(v.camera, v.robot_T_camera, {}, robot);
    lines.clear(w, h);
    cv::randu(background, cv::Scalar::all(0), cv::Scalar::all(255));
  }
};

// Compose: resample a 640x480 background crop to the output, blend the
// robot and line layers, draw the HUD.
void BM_Compose(benchmark::State& state) {
  ComposeScene scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  spir::Compositor compositor;
  for (auto _ : state) {
    compositor.compose(scene.background, scene.crop, &scene.robot, &scene.lines, &scene.hud,
                       scene.out);
    benchmark::DoNotOptimize(scene.out.data);
  }
  frameCounters(state);
}
BENCHMARK(BM_Compose)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Args({1920, 1080})
    ->Unit(benchmark::kMicrosecond);

// The compose stages one at a time (the pipeline runs them apart). Arg 2:
// 0 resample the crop only, 1 robot and lines over it only, 2 the HUD only.
// Arg 3: threads (the resample splits its rows over them; the others are
// serial).
void BM_ComposeStage(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                              static_cast<std::size_t>(state.range(3)));
  ComposeScene scene(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  const spir::Compositor compositor;
  compositor.resample(scene.background, scene.crop, scene.out);
  for (auto _ : state) {
    switch (state.range(2)) {
      case 0:
        compositor.resample(scene.background, scene.crop, scene.out);
        break;
      case 1:
        compositor.overlay(&scene.robot, &scene.lines, nullptr, scene.out);
        break;
      default:
        compositor.overlay(nullptr, nullptr, &scene.hud, scene.out);
        break;
    }
    benchmark::DoNotOptimize(scene.out.data);
  }
  frameCounters(state);
}
BENCHMARK(BM_ComposeStage)
    ->ArgsProduct({{640}, {480}, {0, 1, 2}, {1}})
    ->ArgsProduct({{1280}, {720}, {0, 1, 2}, {1}})
    ->ArgsProduct({{1920}, {1080}, {0, 1, 2}, {1}})
    ->Args({640, 480, 0, 2})
    ->Args({1280, 720, 0, 2})
    ->Args({1920, 1080, 0, 2})
    ->ArgNames({"w", "h", "stage", "threads"})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
