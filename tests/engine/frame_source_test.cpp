#include "spir/engine/frame_source.h"

#include "engine_inputs.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace spir {
namespace {

using test::frameJpeg;
using test::kCamera;

// Turning gently along a curve at 1 m/s, so every frame differs.
RobotState stateAt(double t) {
  RobotState s;
  s.stamp = robotTime(t);
  s.world_T_robot = planarPose(t, 0.02 * t * t, 0.04 * t);
  s.speed = 1.0;
  s.steering = 0.1 * std::sin(t);
  return s;
}

// An engine with states for 0..6 s and images at 0, 1, 2 s.
std::unique_ptr<Engine> fedEngine() {
  EngineSettings s;
  s.view.selection = SelectionRule::kInView;
  s.view.zoom.mode = ZoomMode::kRobotCentred;
  auto engine = std::make_unique<Engine>(s, defaultRobotModel());
  for (int i = 0; i <= 300; ++i) engine->pushState(stateAt(i * 0.02));
  for (double t : {0.0, 1.0, 2.0}) {
    engine->pushImage({robotTime(t), frameJpeg(), kCamera, s.robot.robot_T_camera, std::nullopt});
  }
  return engine;
}

FrameSourceSettings small(double rate, bool paced) {
  FrameSourceSettings s;
  s.rate = rate;
  s.width = 320;
  s.height = 240;
  s.paced = paced;
  return s;
}

TEST(FrameSource, PipelinedFramesEqualRenderFrame) {
  // A display clock that steps 20 ms per frame: frame k shows t = 3 + 0.02 k,
  // and the robot's pose (hence the wheels and the lines) changes every frame.
  const std::unique_ptr<Engine> piped = fedEngine();
  const std::unique_ptr<Engine> direct = fedEngine();
  std::atomic<int> ticks{0};
  FrameSourceSettings settings = small(30.0, false);
  settings.clock = [&] { return stationTime(3.0 + 0.02 * ticks++); };
  int compared = 0;
  double worst = 0.0;
  std::vector<double> times;
  cv::Mat expected(240, 320, CV_8UC3);
  FrameSource source(*piped, settings, [&](const cv::Mat& frame, const FrameInfo& info) {
    times.push_back(toSeconds(info.t));
    ASSERT_TRUE(info.has_background);
    // Poses up to 6 s: feed the direct engine only what the piped one had.
    direct->renderFrame(info.t, expected);
    worst = std::max(worst, cv::norm(frame, expected, cv::NORM_INF));
    ++compared;
  });
  source.run(40);
  EXPECT_EQ(compared, 40);
  EXPECT_EQ(worst, 0.0) << "the pipeline must draw exactly what renderFrame draws";
  for (std::size_t i = 1; i < times.size(); ++i) EXPECT_GT(times[i], times[i - 1]) << "in order";
  const FrameSourceStats stats = source.stats();
  EXPECT_EQ(stats.started, 40u);
  EXPECT_EQ(stats.delivered, 40u);
  EXPECT_EQ(stats.dropped, 0u);
}

TEST(FrameSourceTiming, RunsAtTheTargetRateUntilStopped) {
  const std::unique_ptr<Engine> engine = fedEngine();
  std::atomic<int> frames{0};
  FrameSource source(*engine, small(50.0, true), [&](const cv::Mat& frame, const FrameInfo&) {
    EXPECT_EQ(frame.cols, 320);
    ++frames;
  });
  const auto begin = std::chrono::steady_clock::now();
  source.start();
  EXPECT_TRUE(source.running());
  std::this_thread::sleep_for(std::chrono::milliseconds(600));
  source.stop();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  EXPECT_FALSE(source.running());
  const FrameSourceStats stats = source.stats();
  EXPECT_EQ(stats.delivered, static_cast<std::uint64_t>(frames.load()));
  // 50 Hz over the run; every tick is either delivered or counted as dropped.
  EXPECT_NEAR(static_cast<double>(stats.delivered + stats.dropped), 50.0 * elapsed, 6.0);
  EXPECT_GE(stats.delivered, 10u);
}

TEST(FrameSourceTiming, SlowSinkDropsFramesInsteadOfQueueing) {
  const std::unique_ptr<Engine> engine = fedEngine();
  FrameSourceSettings settings = small(100.0, true);
  settings.max_live_frames = 2;
  std::atomic<int> in_sink{0};
  std::atomic<int> max_in_sink{0};
  FrameSource source(*engine, settings, [&](const cv::Mat&, const FrameInfo&) {
    max_in_sink = std::max(max_in_sink.load(), ++in_sink);
    std::this_thread::sleep_for(std::chrono::milliseconds(40));  // a 25 fps consumer
    --in_sink;
  });
  const auto begin = std::chrono::steady_clock::now();
  source.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  source.stop();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  const FrameSourceStats stats = source.stats();
  EXPECT_EQ(max_in_sink.load(), 1) << "the sink is serial";
  EXPECT_LE(static_cast<double>(stats.delivered), elapsed / 0.040 + 2);
  EXPECT_GT(stats.dropped, stats.delivered) << "100 Hz ticks into a 25 fps sink";
  EXPECT_LE(stats.started - stats.delivered, stats.dropped + settings.max_live_frames);
  EXPECT_NEAR(static_cast<double>(stats.delivered + stats.dropped), 100.0 * elapsed, 12.0);
}

TEST(FrameSource, ProducersAndPipelineTogether) {
  // Run under TSan: images and states arrive from two threads while frames
  // flow through the pipeline.
  EngineSettings s;
  s.view.selection = SelectionRule::kInView;
  Engine engine(s, defaultRobotModel());
  std::atomic<bool> done{false};
  std::thread poses([&] {
    for (int i = 0; i < 400 && !done; ++i) {
      engine.pushState(stateAt(i * 0.02));
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  std::thread images([&] {
    for (int i = 0; i < 8 && !done; ++i) {
      engine.pushImage(
          {robotTime(i * 0.5), frameJpeg(), kCamera, s.robot.robot_T_camera, std::nullopt});
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
    }
  });
  std::atomic<int> with_background{0};
  FrameSource source(engine, small(60.0, true), [&](const cv::Mat& frame, const FrameInfo& info) {
    EXPECT_EQ(frame.type(), CV_8UC3);
    with_background += info.has_background;
  });
  source.start();
  poses.join();
  images.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  done = true;
  source.stop();
  EXPECT_GT(source.stats().delivered, 5u);
  EXPECT_GT(with_background.load(), 0);
  EXPECT_GT(engine.records().size(), 0u);
}

// A window resized, and the view changed, from other threads while the
// pipeline runs (TSan too): later frames come at the new size and view.
TEST(FrameSource, ResizesAndChangesViewWhileRunning) {
  const std::unique_ptr<Engine> engine = fedEngine();
  std::atomic<int> ticks{0};
  FrameSourceSettings settings = small(30.0, false);
  settings.clock = [&] { return stationTime(3.0 + 0.01 * ticks++); };
  std::mutex mutex;
  std::vector<std::pair<cv::Size, double>> seen;  // frame size, zoom factor
  FrameSource source(*engine, settings, [&](const cv::Mat& frame, const FrameInfo& info) {
    std::lock_guard lock(mutex);
    seen.emplace_back(frame.size(), info.zoom ? info.zoom->s : 0.0);
  });
  source.run(5);  // before any change
  std::thread gui([&] {
    source.resize(200, 100);
    ViewSettings v = engine->view();
    v.zoom.mode = ZoomMode::kOff;
    engine->setView(v);
  });
  source.run(35);
  gui.join();
  source.run(10);  // started after both changes
  ASSERT_EQ(seen.size(), 50u);
  for (std::size_t i = 40; i < 50; ++i) {
    EXPECT_EQ(seen[i].first, cv::Size(200, 100));
    EXPECT_EQ(seen[i].second, 1.0);
  }
  for (std::size_t i = 0; i < 5; ++i) EXPECT_EQ(seen[i].first, cv::Size(320, 240));
  EXPECT_THROW(source.resize(15, 100), std::invalid_argument);
}

TEST(FrameSource, SinkErrorsReachTheCaller) {
  const std::unique_ptr<Engine> engine = fedEngine();
  FrameSource source(*engine, small(30.0, false), [](const cv::Mat&, const FrameInfo&) {
    throw std::runtime_error("display lost");
  });
  EXPECT_THROW(source.run(5), std::runtime_error);
  EXPECT_FALSE(source.running());
  source.start();
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_THROW(source.stop(), std::runtime_error);
}

TEST(FrameSource, RefusesBadSettings) {
  const std::unique_ptr<Engine> engine = fedEngine();
  const auto sink = [](const cv::Mat&, const FrameInfo&) {};
  FrameSourceSettings s = small(30.0, true);
  s.rate = 0.0;
  EXPECT_THROW(FrameSource(*engine, s, sink), std::invalid_argument);
  s = small(30.0, true);
  s.max_live_frames = 0;
  EXPECT_THROW(FrameSource(*engine, s, sink), std::invalid_argument);
  s = small(30.0, true);
  s.type = CV_32FC1;
  EXPECT_THROW(FrameSource(*engine, s, sink), std::invalid_argument);
  EXPECT_THROW(FrameSource(*engine, small(30.0, true), {}), std::invalid_argument);
}

TEST(FrameSource, BgraOutput) {
  const std::unique_ptr<Engine> engine = fedEngine();
  FrameSourceSettings s = small(30.0, false);
  s.type = CV_8UC4;
  int frames = 0;
  FrameSource source(*engine, s, [&](const cv::Mat& frame, const FrameInfo& info) {
    EXPECT_EQ(frame.type(), CV_8UC4);
    EXPECT_TRUE(info.has_background);
    std::vector<cv::Mat> channels;
    cv::split(frame, channels);
    EXPECT_EQ(cv::countNonZero(channels[3] != 255), 0) << "opaque";
    ++frames;
  });
  source.run(3);
  EXPECT_EQ(frames, 3);
}

}  // namespace
}  // namespace spir
