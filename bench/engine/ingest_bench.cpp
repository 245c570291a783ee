// Engine benchmarks: image ingest (validation + decode + store) and pose queries.
// Target (issue "Pipeline and benchmarks"): ingest + validate a 640x480 q50
// JPEG in < 1.5 ms on the 2-core machine.

#include <spir/engine/pose_history.h>
#include <spir/engine/record_store.h>

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace {

// A camera-like frame: sky, textured ground, a few edges, seeded noise.
cv::Mat sceneLike(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  cv::RNG rng(42);
  rng.fill(image, cv::RNG::NORMAL, 110, 25);
  cv::GaussianBlur(image, image, {5, 5}, 1.5);
  cv::rectangle(image, {0, 0}, {width, height / 3}, cv::Scalar(200, 170, 140), cv::FILLED);
  for (int i = 0; i < 12; ++i) {
    cv::line(image, {width / 2, height / 3}, {i * width / 11, height}, cv::Scalar(230, 230, 230),
             3);
  }
  return image;
}

void BM_IngestJpeg(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const int height = static_cast<int>(state.range(1));
  const int quality = static_cast<int>(state.range(2));
  const std::vector<std::uint8_t> jpeg = spir::encodeJpeg(sceneLike(width, height), quality);
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(width, height, 1.0);
  spir::RecordStore::Options options;
  options.max_records = 64;
  spir::RecordStore store(options);
  double stamp = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    spir::ImageMessage message{spir::robotTime(stamp), jpeg, camera, spir::Pose3::Identity(),
                               spir::planarPose(stamp, 0, 0)};
    stamp += 0.1;
    state.ResumeTiming();
    const auto result = store.insert(std::move(message));
    if (!result.ok()) state.SkipWithError(result.detail.c_str());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(jpeg.size()));
  state.counters["jpeg_bytes"] = static_cast<double>(jpeg.size());
  // Headroom against the 1.5 ms target: > 1 means faster than the target.
  state.counters["target_headroom"] = benchmark::Counter(
      1.5e-3 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_IngestJpeg)
    ->Args({640, 480, 50})
    ->Args({640, 480, 15})
    ->Args({1280, 720, 50})
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

void BM_HeaderCheckOnly(benchmark::State& state) {
  const std::vector<std::uint8_t> jpeg = spir::encodeJpeg(sceneLike(640, 480), 50);
  for (auto _ : state) {
    benchmark::DoNotOptimize(spir::readJpegHeader(jpeg, {}));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_HeaderCheckOnly)->Unit(benchmark::kMicrosecond);

void BM_PoseHistoryQuery(benchmark::State& state) {
  spir::PoseHistory history(spir::PoseHistory::Options{spir::Seconds(60.0)});
  for (int i = 0; i < 3000; ++i) {  // 60 s at 50 Hz
    spir::RobotState s;
    s.stamp = spir::robotTime(i * 0.02);
    s.world_T_robot = spir::planarPose(i * 0.02, std::sin(i * 0.01), i * 0.001);
    history.insert(s);
  }
  double t = 0.011;
  for (auto _ : state) {
    benchmark::DoNotOptimize(history.at(spir::robotTime(t)));
    t = t > 59.0 ? 0.011 : t + 0.37;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PoseHistoryQuery);

}  // namespace

BENCHMARK_MAIN();
