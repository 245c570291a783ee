// Prediction's cost per frame (docs/spec.md §9): the newest state integrated to the
// display time, with the window of commands the engine copies out each frame.
// Target: well under 0.1 ms a frame.

#include <spir/engine/command.h>
#include <spir/engine/config.h>
#include <spir/engine/prediction.h>

#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

namespace {

// Args: mode (1 dead reckoning, 2 commands), horizon in ms.
void BM_Predict(benchmark::State& state) {
  const spir::RobotDescription robot = spir::defaultRobotDescription();
  spir::CommandHistory history;
  for (int i = 0; i < 2500; ++i) {  // 100 s of commands at 25 Hz
    history.insert({spir::stationTime(0.04 * i), 1.0, 0.3 * std::sin(0.1 * i)});
  }
  spir::RobotState newest;
  newest.stamp = spir::robotTime(50.0);
  newest.speed = 0.8;
  newest.steering = 0.1;
  spir::PredictionSettings settings;
  settings.mode = static_cast<spir::PredictionMode>(state.range(0));
  const double horizon = static_cast<double>(state.range(1)) / 1000.0;
  const spir::CommandTiming timing{spir::ClockOffset{}, spir::Seconds(0.5)};
  std::vector<spir::OperatorCommand> window;
  for (auto _ : state) {
    // What Engine::plan does each frame.
    if (settings.mode == spir::PredictionMode::kCommands) {
      history.window(spir::stationTime(50.0 - 0.5), spir::stationTime(50.0 + horizon - 0.5),
                     window);
    }
    const spir::Prediction p =
        spir::predict(robot.kinematics, robot.dynamics, newest,
                      newest.stamp + spir::Seconds(horizon), settings, window, timing);
    benchmark::DoNotOptimize(p.state.world_T_robot.data());
  }
  state.counters["predictions"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Predict)
    ->ArgsProduct({{1, 2}, {520, 2000}})
    ->ArgNames({"mode", "horizon_ms"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
