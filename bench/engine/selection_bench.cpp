// Background selection among many records. Target (issue "Pipeline and
// benchmarks"): < 50 us among 100k records on the 2-core machine.
//
// The store holds laps of the samples' 253 m driving-school course recorded
// at 10 Hz and 1 m/s, so a long mission crowds the same road many times over.

#include "sim/course.h"

#include <spir/engine/config.h>
#include <spir/engine/selection.h>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <map>
#include <memory>

namespace {

const spir::samples::Course& course() {
  static const spir::samples::Course c = spir::samples::Course::drivingSchool();
  return c;
}

spir::Pose3 lapPose(double s) {
  return course().poseAt(s);
}

struct Fixture {
  std::unique_ptr<spir::RecordStore> store;
  double end = 0.0;  // distance driven when the last record was taken
};

const Fixture& fixture(std::size_t records) {
  static std::map<std::size_t, Fixture> fixtures;
  auto it = fixtures.find(records);
  if (it != fixtures.end()) return it->second;
  spir::RecordStore::Options options;
  options.max_records = records;
  options.decoded_cache_bytes = 1 << 20;
  Fixture f;
  f.store = std::make_unique<spir::RecordStore>(options);
  const spir::RobotDescription robot = spir::defaultRobotDescription();
  const spir::CameraModel camera = spir::CameraModel::fromVerticalFov(32, 24, 1.0);
  const std::vector<std::uint8_t> jpeg =
      spir::encodeJpeg(cv::Mat(24, 32, CV_8UC3, cv::Scalar(90, 120, 60)), 50);
  for (std::size_t i = 0; i < records; ++i) {
    const double s = 0.1 * static_cast<double>(i);
    f.store->insert({spir::robotTime(s), jpeg, camera, robot.robot_T_camera, lapPose(s)});
    f.end = s;
  }
  return fixtures.emplace(records, std::move(f)).first->second;
}

template <class Policy>
void runSelection(benchmark::State& state, const Policy& policy) {
  const Fixture& f = fixture(static_cast<std::size_t>(state.range(0)));
  // The robot 0.5 .. 20 m past the newest record, around the lap.
  double ahead = 0.5;
  std::optional<spir::RecordId> current;
  std::size_t fallbacks = 0;
  for (auto _ : state) {
    const double s = f.end + ahead;
    const spir::Selection sel = policy.select({*f.store, lapPose(s), spir::robotTime(s), current});
    benchmark::DoNotOptimize(sel.record);
    if (sel.fallback()) ++fallbacks;
    current = sel.record ? std::optional(sel.record->id) : std::nullopt;
    ahead = ahead > 20.0 ? 0.5 : ahead + 0.37;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["records"] = static_cast<double>(f.store->size());
  state.counters["fallback_share"] =
      static_cast<double>(fallbacks) / static_cast<double>(state.iterations());
}

void BM_SelectInView(benchmark::State& state) {
  // The records' camera is 32x24 to keep 100k JPEG inserts quick; scale the
  // default 8 px margin of a 640x480 image to it.
  spir::InViewPolicy::Options options;
  options.margin_px = 8.0 * 32.0 / 640.0;
  const spir::InViewPolicy policy(spir::defaultRobotDescription().body, options);
  runSelection(state, policy);
}
BENCHMARK(BM_SelectInView)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMicrosecond);

void BM_SelectDistanceThreshold(benchmark::State& state) {
  const spir::DistanceThresholdPolicy policy(5.0, spir::defaultRobotDescription().body);
  runSelection(state, policy);
}
BENCHMARK(BM_SelectDistanceThreshold)
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
