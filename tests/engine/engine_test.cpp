#include "spir/engine/engine.h"

#include "engine_inputs.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>

namespace spir {
namespace {

using test::frameJpeg;
using test::kCamera;

// Straight along +x at 1 m/s.
RobotState stateAt(double t, double steering = 0.0) {
  RobotState s;
  s.stamp = robotTime(t);
  s.world_T_robot = planarPose(t, 0.0, 0.0);
  s.speed = 1.0;
  s.steering = steering;
  return s;
}

EngineSettings settings(ZoomMode zoom) {
  EngineSettings s;
  s.view.zoom.mode = zoom;
  s.view.zoom.s_max = 6.0;
  s.view.distance_threshold = 100.0;  // keep the first background
  return s;
}

TEST(Engine, SaysWhatItIsWaitingFor) {
  Engine engine(settings(ZoomMode::kPaper), defaultRobotModel());
  cv::Mat out(480, 640, CV_8UC3);
  FrameInfo info = engine.renderFrame(stationTime(0.0), out);
  EXPECT_FALSE(info.has_background);
  EXPECT_TRUE(info.stale);
  EXPECT_GT(cv::countNonZero(out.reshape(1) > 100), 100);  // the message is drawn
  engine.pushState(stateAt(0.0));
  info = engine.renderFrame(stationTime(0.1), out);
  EXPECT_FALSE(info.has_background);
}

TEST(Engine, DrawsTheRobotWhereThePastCameraSeesIt) {
  Engine engine(settings(ZoomMode::kPaper), defaultRobotModel());
  for (int i = 0; i <= 300; ++i) engine.pushState(stateAt(i * 0.02));  // 0 .. 6 s
  const RobotDescription& robot = engine.settings().robot;
  ASSERT_TRUE(
      engine.pushImage({robotTime(1.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt})
          .ok());
  cv::Mat out(480, 640, CV_8UC3);
  const FrameInfo info = engine.renderFrame(stationTime(6.0), out);
  ASSERT_TRUE(info.has_background);
  EXPECT_DOUBLE_EQ(toSeconds(info.record_stamp), 1.0);
  EXPECT_DOUBLE_EQ(toSeconds(info.pose_stamp), 6.0);
  EXPECT_NEAR(info.world_T_robot.translation().x(), 6.0, 1e-12);

  // Independently: R's origin through the background camera, then the crop.
  const Pose3 world_T_camera = planarPose(1.0, 0.0, 0.0) * robot.robot_T_camera;
  const Eigen::Vector3d origin_C = world_T_camera.inverse() * Eigen::Vector3d(6.0, 0.0, 0.0);
  const Eigen::Vector2d in_background = *kCamera.project(origin_C);
  ASSERT_TRUE(info.zoom);
  const PixelRect& crop = info.zoom->crop;
  const Eigen::Vector2d expected((in_background.x() - crop.x) * 640 / crop.width - 0.5,
                                 (in_background.y() - crop.y) * 480 / crop.height - 0.5);
  ASSERT_TRUE(info.origin_px);
  EXPECT_LT((*info.origin_px - expected).norm(), 1e-6);
  EXPECT_GT(info.robot_pixels, 500);
  EXPECT_TRUE(info.robot_bbox.contains(
      cv::Point(static_cast<int>(expected.x()), static_cast<int>(expected.y()) - 2)));
  EXPECT_GT(info.zoom->s, 1.0);
  // A 5 s old background is SPIR working; the newest image being 5 s old
  // is within the 6 s limit, and the pose is current: not stale.
  EXPECT_FALSE(info.stale);
  EXPECT_TRUE(engine.renderFrame(stationTime(7.6), out).stale);  // pose 1.6 s old
}

// The paper's zoom through the whole engine: as the robot drives away from a
// fixed background, its drawn height stays put with zoom and shrinks without.
// Picture-in-picture: the newest image, not the background, framed in the
// bottom-right corner; off, the frame has no inset.
TEST(Engine, InsetShowsTheNewestImage) {
  EngineSettings s = settings(ZoomMode::kPaper);
  s.view.inset = true;
  Engine engine(s, defaultRobotModel());
  for (int i = 0; i <= 300; ++i) engine.pushState(stateAt(i * 0.02));
  const RobotDescription& robot = engine.settings().robot;
  cv::Mat newest(480, 640, CV_8UC3, cv::Scalar(10, 200, 30));
  ASSERT_TRUE(
      engine.pushImage({robotTime(1.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt})
          .ok());
  cv::Mat out(720, 1280, CV_8UC3);
  engine.renderFrame(stationTime(5.0), out);  // the first image becomes the background
  ASSERT_TRUE(engine
                  .pushImage({robotTime(5.5), encodeJpeg(newest, 95), kCamera, robot.robot_T_camera,
                              std::nullopt})
                  .ok());
  FrameInfo info = engine.renderFrame(stationTime(6.0), out);
  ASSERT_TRUE(info.has_background);
  EXPECT_DOUBLE_EQ(toSeconds(info.record_stamp), 1.0);  // the background stays the first
  ASSERT_FALSE(info.inset.empty());
  EXPECT_NEAR(info.inset.width, 0.3 * 1280, 1.0);
  EXPECT_NEAR(info.inset.height, info.inset.width * 480.0 / 640.0, 1.0);
  EXPECT_GT(info.inset.x + info.inset.width, 1200);
  EXPECT_GT(info.inset.y + info.inset.height, 540);
  const cv::Vec3b middle =
      out.at<cv::Vec3b>(info.inset.y + info.inset.height / 3, info.inset.x + info.inset.width / 2);
  EXPECT_NEAR(middle[1], 200, 4);
  EXPECT_NEAR(middle[0], 10, 4);
  ViewSettings off = engine.view();
  off.inset = false;
  engine.setView(off);
  info = engine.renderFrame(stationTime(6.0), out);
  EXPECT_TRUE(info.inset.empty());
  off.inset_width = 0.0;
  EXPECT_THROW(engine.setView(off), std::invalid_argument);
}

TEST(Engine, ZoomKeepsTheDrawnRobotHeight) {
  for (ZoomMode mode : {ZoomMode::kPaper, ZoomMode::kOff}) {
    EngineSettings s = settings(mode);
    s.view.zoom.k = 0.2;
    Engine engine(s, defaultRobotModel());
    const RobotDescription& robot = engine.settings().robot;
    engine.pushState(stateAt(0.0));
    ASSERT_TRUE(engine
                    .pushImage({robotTime(0.0), frameJpeg(), kCamera, robot.robot_T_camera,
                                planarPose(0.0, 0.0, 0.0)})
                    .ok());
    cv::Mat out(480, 640, CV_8UC3);
    std::vector<int> heights;
    for (double x : {5.0, 8.0, 12.0}) {
      engine.pushState(stateAt(x));
      const FrameInfo info = engine.renderFrame(stationTime(x), out);
      ASSERT_TRUE(info.has_background);
      ASSERT_FALSE(info.zoom->clamped) << "x = " << x;
      heights.push_back(info.robot_bbox.height);
    }
    const double change = std::abs(heights.back() - heights.front()) / double(heights.front());
    std::printf("%s: drawn robot height %d, %d, %d px\n", toString(mode), heights[0], heights[1],
                heights[2]);
    // The zoom holds the body box's projected height at k exactly (zoom
    // tests); the built-in model does not fill its box (the cabin covers the
    // rear half), so its drawn silhouette still drifts with the viewing angle:
    // measured 81, 85, 89 px with zoom against 75, 43, 27 px without.
    if (mode == ZoomMode::kPaper) {
      EXPECT_LT(change, 0.12);
      EXPECT_NEAR(heights[1], 0.2 * 480, 0.15 * 0.2 * 480);
    } else {
      EXPECT_GT(change, 0.4);
    }
  }
}

TEST(Engine, BadInputIsRefusedAndTheLastGoodStateKept) {
  Engine engine(settings(ZoomMode::kPaper), defaultRobotModel());
  const RobotDescription& robot = engine.settings().robot;
  for (int i = 0; i <= 100; ++i) engine.pushState(stateAt(i * 0.05));
  ASSERT_TRUE(
      engine.pushImage({robotTime(1.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt})
          .ok());
  cv::Mat out(480, 640, CV_8UC3);
  const FrameInfo before = engine.renderFrame(stationTime(5.0), out);
  std::vector<std::uint8_t> truncated(frameJpeg().begin(), frameJpeg().begin() + 2000);
  EXPECT_EQ(
      engine.pushImage({robotTime(2.0), truncated, kCamera, robot.robot_T_camera, std::nullopt})
          .outcome,
      RecordInsert::kCorruptData);
  RobotState nan_state = stateAt(5.1);
  nan_state.world_T_robot.translation().y() = std::nan("");
  EXPECT_EQ(engine.pushState(nan_state), StateInsert::kNonFinitePose);
  RobotState old = stateAt(-100.0);
  EXPECT_EQ(engine.pushState(old), StateInsert::kTooOld);
  const FrameInfo after = engine.renderFrame(stationTime(5.2), out);
  EXPECT_EQ(after.record_id, before.record_id);
  EXPECT_EQ(after.world_T_robot.matrix(), before.world_T_robot.matrix());
  EXPECT_EQ(engine.records().rejected(), 1u);
  EXPECT_EQ(engine.poses().rejected(), 2u);
}

// One state and one image stamped 1e9 s froze the view
// (every later state "too old", the image the background for good).
TEST(Engine, OneFarFutureStampDoesNotFreezeTheView) {
  Engine engine(settings(ZoomMode::kPaper), defaultRobotModel());
  const RobotDescription& robot = engine.settings().robot;
  for (int i = 0; i <= 100; ++i) engine.pushState(stateAt(i * 0.02));
  ASSERT_TRUE(
      engine.pushImage({robotTime(1.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt})
          .ok());
  RobotState far = stateAt(2.0);
  far.stamp = robotTime(1e9);
  EXPECT_EQ(engine.pushState(far), StateInsert::kFarFuture);
  EXPECT_EQ(engine
                .pushImage({robotTime(1e9), frameJpeg(), kCamera, robot.robot_T_camera,
                            planarPose(1.5, 0.0, 0.0)})
                .outcome,
            RecordInsert::kFarFuture);
  for (int i = 101; i <= 300; ++i)
    EXPECT_EQ(engine.pushState(stateAt(i * 0.02)), StateInsert::kStored);
  ASSERT_TRUE(
      engine.pushImage({robotTime(5.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt})
          .ok());
  cv::Mat out(240, 320, CV_8UC3);
  const FrameInfo info = engine.renderFrame(stationTime(6.0), out);
  EXPECT_DOUBLE_EQ(toSeconds(info.pose_stamp), 6.0);
  EXPECT_FALSE(info.stale);
  EXPECT_EQ(engine.records().newest()->stamp, robotTime(5.0));
  EXPECT_EQ(engine.poses().count(StateInsert::kFarFuture), 1u);
  EXPECT_EQ(engine.records().count(RecordInsert::kFarFuture), 1u);
  // Said on screen: the HUD's notice line (orange text near the bottom).
  const auto orange = [](const cv::Mat& image) {
    cv::Mat mask;
    cv::inRange(image, cv::Scalar(0, 150, 200), cv::Scalar(80, 230, 255), mask);
    return cv::countNonZero(mask);
  };
  Engine clean(settings(ZoomMode::kPaper), defaultRobotModel());
  for (int i = 0; i <= 300; ++i) clean.pushState(stateAt(i * 0.02));
  clean.pushImage({robotTime(1.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt});
  clean.pushImage({robotTime(5.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt});
  cv::Mat reference(240, 320, CV_8UC3);
  clean.renderFrame(stationTime(6.0), reference);
  cv::Mat band_a = out(cv::Rect(0, 150, 320, 90)), band_b = reference(cv::Rect(0, 150, 320, 90));
  EXPECT_GT(orange(band_a), orange(band_b) + 20);
}

// Producers push from their own threads while the render thread draws. Run
// under the TSan build too.
TEST(Engine, ProducersAndTheRenderThreadRunTogether) {
  EngineSettings s = settings(ZoomMode::kRobotCentred);
  s.view.selection = SelectionRule::kInView;
  Engine engine(s, defaultRobotModel());
  const RobotDescription& robot = engine.settings().robot;
  std::atomic<int> producers_done{0};
  std::thread poses([&] {
    for (int i = 0; i <= 500; ++i) engine.pushState(stateAt(i * 0.02));
    ++producers_done;
  });
  std::thread images([&] {
    for (int i = 0; i <= 50; ++i) {
      engine.pushImage({robotTime(i * 0.2), frameJpeg(), kCamera, robot.robot_T_camera,
                        planarPose(i * 0.2, 0, 0)});
    }
    ++producers_done;
  });
  // Render until both producers are done and a few frames had a background.
  cv::Mat out(240, 320, CV_8UC3);
  int drawn = 0;
  for (int f = 0; (producers_done.load() < 2 || drawn < 5) && f < 200000; ++f) {
    drawn += engine.renderFrame(stationTime(f * 0.033), out).has_background;
  }
  poses.join();
  images.join();
  const FrameInfo last = engine.renderFrame(stationTime(20.0), out);
  EXPECT_TRUE(last.has_background);
  EXPECT_GE(drawn, 5);
  EXPECT_EQ(engine.poses().size(), 501u);
  EXPECT_EQ(engine.records().count(RecordInsert::kStored), 51u);
}

TEST(Engine, AckermannWheelAnglesMeetAtTheCentre) {
  const Kinematics k{DriveType::kAckermann, 1.0, 0.6, 0.6};
  const auto [left, right] = ackermannWheelAngles(k, 0.3);
  EXPECT_GT(left, 0.3);  // the inner wheel turns more
  EXPECT_LT(right, 0.3);
  // Ackermann: cot(outer) - cot(inner) = track / wheelbase.
  EXPECT_NEAR(1 / std::tan(right) - 1 / std::tan(left), 0.6, 1e-12);
  EXPECT_EQ(ackermannWheelAngles(k, 0.0), std::make_pair(0.0, 0.0));
  EXPECT_EQ(ackermannWheelAngles({DriveType::kSkidSteer, 0.5, 0.57, 0}, 0.3),
            std::make_pair(0.0, 0.0));
}

// An engine fed states 0..6 s straight along +x at 1 m/s and one
// background taken at 1 s, behind the robot.
std::unique_ptr<Engine> fedEngine(EngineSettings s) {
  auto engine = std::make_unique<Engine>(std::move(s), defaultRobotModel());
  for (int i = 0; i <= 300; ++i) engine->pushState(stateAt(i * 0.02));
  const RobotDescription& robot = engine->settings().robot;
  EXPECT_TRUE(
      engine->pushImage({robotTime(1.0), frameJpeg(), kCamera, robot.robot_T_camera, std::nullopt})
          .ok());
  return engine;
}

TEST(Engine, PredictsTheDrawnPoseToTheDisplayTime) {
  EngineSettings s = settings(ZoomMode::kPaper);
  s.view.prediction.mode = PredictionMode::kDeadReckoning;
  const std::unique_ptr<Engine> engine = fedEngine(s);
  cv::Mat out(240, 320, CV_8UC3);
  const FrameInfo info = engine->renderFrame(stationTime(6.5), out);
  ASSERT_TRUE(info.has_background);
  EXPECT_EQ(info.prediction, PredictionMode::kDeadReckoning);
  EXPECT_NEAR(info.horizon.count(), 0.5, 1e-12);
  EXPECT_NEAR(info.received_world_T_robot.translation().x(), 6.0, 1e-12);
  EXPECT_NEAR(info.world_T_robot.translation().x(), 6.5, 1e-12);
  // The drawn origin is where the background camera sees x = 6.5.
  EXPECT_LT((*info.origin_px - *info.project({6.5, 0.0, 0.0})).norm(), 1e-9);
}

TEST(Engine, AClockOffsetSetWhileRunningMovesTheDisplayTimeOnTheRobotClock) {
  EngineSettings s = settings(ZoomMode::kPaper);
  s.view.prediction.mode = PredictionMode::kDeadReckoning;
  s.clock = ClockOffset(Seconds(-100.0));  // robot = station - 100 s
  const std::unique_ptr<Engine> engine = fedEngine(s);
  EXPECT_DOUBLE_EQ(engine->clockOffset().robotMinusStation().count(), -100.0);
  cv::Mat out(240, 320, CV_8UC3);
  EXPECT_NEAR(engine->renderFrame(stationTime(106.5), out).horizon.count(), 0.5, 1e-9);
  // A better estimate arrives: the same station time is now 0.3 s later on the robot.
  engine->setClockOffset(ClockOffset(Seconds(-99.7)));
  EXPECT_DOUBLE_EQ(engine->clockOffset().robotMinusStation().count(), -99.7);
  const FrameInfo info = engine->renderFrame(stationTime(106.5), out);
  EXPECT_NEAR(info.horizon.count(), 0.8, 1e-9);
  EXPECT_NEAR(info.world_T_robot.translation().x(), 6.8, 1e-9);
  EXPECT_THROW(engine->setClockOffset(ClockOffset(Seconds(std::nan("")))), std::invalid_argument);
  EXPECT_DOUBLE_EQ(engine->clockOffset().robotMinusStation().count(), -99.7);
}

TEST(Engine, CommandsSteerThePredictionAfterTheUplinkDelay) {
  EngineSettings s = settings(ZoomMode::kPaper);
  s.view.prediction.mode = PredictionMode::kCommands;
  s.uplink_delay = Seconds(0.25);
  s.robot.dynamics.max_steering_rate = 100.0;
  const std::unique_ptr<Engine> engine = fedEngine(s);
  // The operator turned hard left at station time 5.9: it reached the robot
  // at 6.15, after the newest state (6.0), so no received state shows it.
  ASSERT_EQ(engine->pushCommand({stationTime(5.0), 1.0, 0.0}), CommandInsert::kStored);
  ASSERT_EQ(engine->pushCommand({stationTime(5.9), 1.0, 0.5}), CommandInsert::kStored);
  EXPECT_EQ(engine->pushCommand({stationTime(5.5), 1.0, 0.5}), CommandInsert::kNotNewer);
  EXPECT_EQ(engine->pushCommand({stationTime(6.0), std::nan(""), 0.5}),
            CommandInsert::kNonFiniteValue);
  EXPECT_EQ(engine->commands().rejected(), 2u);
  cv::Mat out(240, 320, CV_8UC3);
  const FrameInfo early = engine->renderFrame(stationTime(6.14), out);
  EXPECT_NEAR(early.world_T_robot.translation().y(), 0.0, 1e-12);
  const FrameInfo late = engine->renderFrame(stationTime(6.6), out);
  EXPECT_GT(late.world_T_robot.translation().y(), 0.02);
  EXPECT_GT(yawOf(late.world_T_robot), 0.2);
  // Off again (a view change), the received pose is drawn.
  ViewSettings view = engine->view();
  view.prediction.mode = PredictionMode::kOff;
  engine->setView(view);
  const FrameInfo off = engine->renderFrame(stationTime(6.6), out);
  EXPECT_EQ(off.horizon.count(), 0.0);
  EXPECT_NEAR(off.world_T_robot.translation().x(), 6.0, 1e-12);
}

// With prediction from commands the guide lines show the operator's newest
// command, not the drawn state's steering: two engines whose commands differ
// only in steering, not yet arrived (a 5 s uplink), draw the same robot and
// different lines.
TEST(Engine, GuideLinesFollowTheNewestCommand) {
  const auto frame = [](double steering, bool lines) {
    EngineSettings s = settings(ZoomMode::kPaper);
    s.view.prediction.mode = PredictionMode::kCommands;
    s.view.guide_lines = lines;
    s.view.hud = false;
    s.uplink_delay = Seconds(5.0);
    const std::unique_ptr<Engine> engine = fedEngine(s);
    engine->pushCommand({stationTime(5.9), 1.0, steering});
    cv::Mat out(240, 320, CV_8UC3);
    const FrameInfo info = engine->renderFrame(stationTime(6.2), out);
    EXPECT_NEAR(info.world_T_robot.translation().y(), 0.0, 1e-12);  // straight on
    return out;
  };
  const auto differing = [](const cv::Mat& a, const cv::Mat& b) {
    cv::Mat diff;
    cv::absdiff(a, b, diff);
    return cv::countNonZero(diff.reshape(1) > 10);
  };
  EXPECT_GT(differing(frame(0.0, true), frame(0.5, true)), 200);
  EXPECT_EQ(differing(frame(0.0, false), frame(0.5, false)), 0);
}

TEST(Engine, RefusesAnInconsistentViewAndKeepsTheOldOne) {
  const std::unique_ptr<Engine> engine = fedEngine(settings(ZoomMode::kPaper));
  ViewSettings bad = engine->view();
  bad.ghost.downscale = 3;
  EXPECT_THROW(engine->setView(bad), std::invalid_argument);
  bad = engine->view();
  bad.distance_threshold = -1.0;
  EXPECT_THROW(engine->setView(bad), std::invalid_argument);
  EXPECT_EQ(engine->view().distance_threshold, 100.0);
  // Found by the state-ingest fuzz target: a view whose zoom, lines, styles
  // or shading a frame would refuse was taken, and every later frame threw.
  const std::vector<std::function<void(ViewSettings&)>> breaks = {
      [](ViewSettings& v) { v.zoom.k = 1.5; },
      [](ViewSettings& v) { v.zoom.s_max = std::nan(""); },
      [](ViewSettings& v) { v.lines.max_points = 1; },
      [](ViewSettings& v) { v.path_style.gap_m = 0.0f; },
      [](ViewSettings& v) { v.axle_style.width_px = 0.0f; },
      [](ViewSettings& v) { v.shading.light_R.setZero(); },
      [](ViewSettings& v) { v.shading.ambient = 2.0f; },
  };
  cv::Mat out(48, 64, CV_8UC3);
  for (std::size_t i = 0; i < breaks.size(); ++i) {
    bad = engine->view();
    breaks[i](bad);
    EXPECT_THROW(engine->setView(bad), std::invalid_argument) << "break " << i;
    EXPECT_NO_THROW(engine->renderFrame(stationTime(6.0), out)) << "break " << i;
  }
  EXPECT_EQ(engine->view().zoom.k, ViewSettings{}.zoom.k);
  cv::Mat tiny(15, 320, CV_8UC3);
  EXPECT_THROW(engine->renderFrame(stationTime(6.0), tiny), std::invalid_argument);
}

TEST(Engine, RendersAnyOutputSizeFrameByFrame) {
  const std::unique_ptr<Engine> engine = fedEngine(settings(ZoomMode::kPaper));
  for (const cv::Size size : {cv::Size(320, 240), cv::Size(640, 360), cv::Size(16, 16),
                              cv::Size(200, 500), cv::Size(320, 240)}) {
    cv::Mat out(size, CV_8UC3);
    const FrameInfo info = engine->renderFrame(stationTime(6.0), out);
    ASSERT_TRUE(info.has_background) << size;
    EXPECT_EQ(info.zoom->output.width(), size.width);
    EXPECT_EQ(info.zoom->output.height(), size.height);
    if (size.area() > 1000) {
      EXPECT_GT(info.robot_pixels, 0) << size;
    }
  }
}

// The ghost (the received pose) behind and in front of the drawn (predicted)
// robot: the nearer one covers the other where they overlap.
struct GhostCount {
  int ghost_over_robot = 0;  // robot pixels the ghost covers (it is nearer there)
  int ghost_only = 0;        // ghost pixels where no robot is
  bool depths_ordered = true;
};

GhostCount countGhost(double direction) {
  EngineSettings s = settings(ZoomMode::kOff);
  s.view.guide_lines = false;
  s.view.hud = false;
  s.view.ghost.downscale = 1;
  s.view.prediction.mode = PredictionMode::kDeadReckoning;
  Engine engine(s, defaultRobotModel());
  // Away from (+1) or towards (-1) a camera that looks along +x from x = 1.
  for (int i = 0; i <= 300; ++i) {
    RobotState st = stateAt(i * 0.02);
    st.world_T_robot = planarPose(direction > 0 ? 3.0 + i * 0.02 : 12.0 - i * 0.02, 0.0, 0.0);
    st.speed = direction;
    engine.pushState(st);
  }
  EXPECT_TRUE(engine
                  .pushImage({robotTime(1.0), frameJpeg(), kCamera,
                              engine.settings().robot.robot_T_camera, planarPose(0.0, 0.0, 0.0)})
                  .ok());
  cv::Mat out(480, 640, CV_8UC3);
  // Predicted 2 s on: 2 m apart, more than a body length, overlapping on screen.
  EXPECT_FALSE(engine.renderFrame(stationTime(8.0), out).ghost_drawn);
  const RobotLayer alone = [&] {
    RobotLayer l = engine.robotLayer();
    l.alpha = l.alpha.clone();
    l.depth = l.depth.clone();
    return l;
  }();
  ViewSettings view = engine.view();
  view.ghost.enabled = true;
  engine.setView(view);
  EXPECT_TRUE(engine.renderFrame(stationTime(8.0), out).ghost_drawn);
  const RobotLayer& merged = engine.robotLayer();
  GhostCount c;
  for (int y = 0; y < out.rows; ++y) {
    for (int x = 0; x < out.cols; ++x) {
      const bool robot = alone.alpha.at<float>(y, x) > 0.5f;
      // mergeGhost changed the pixel: the ghost lies there, nearest.
      const bool ghost = merged.alpha.at<float>(y, x) != alone.alpha.at<float>(y, x) ||
                         merged.depth.at<float>(y, x) != alone.depth.at<float>(y, x);
      if (robot && ghost) {
        ++c.ghost_over_robot;
        c.depths_ordered &= merged.depth.at<float>(y, x) < alone.depth.at<float>(y, x);
      }
      if (!robot && ghost) ++c.ghost_only;
    }
  }
  return c;
}

TEST(Engine, GhostAndPredictedRobotAreOrderedByDepth) {
  // Driving away: the received pose is nearer the camera and covers the
  // drawn robot's rear where they overlap.
  const GhostCount away = countGhost(+1.0);
  EXPECT_GT(away.ghost_over_robot, 50);
  EXPECT_GT(away.ghost_only, 50);
  EXPECT_TRUE(away.depths_ordered);
  // Reversing towards the camera: the received pose is behind; the drawn
  // robot hides it where they overlap, and it shows beside.
  const GhostCount back = countGhost(-1.0);
  EXPECT_EQ(back.ghost_over_robot, 0);
  EXPECT_GT(back.ghost_only, 50);
}

// A GUI thread changes the view while a frame source renders and producers
// push: every frame uses one whole view. Run under the TSan build too.
TEST(Engine, ViewChangesFromAnotherThreadTakeEffect) {
  EngineSettings s = settings(ZoomMode::kPaper);
  s.view.selection = SelectionRule::kInView;
  const std::unique_ptr<Engine> engine = fedEngine(s);
  std::atomic<bool> done{false};
  std::thread gui([&] {
    for (int i = 0; !done.load(); ++i) {
      ViewSettings v = engine->view();
      v.zoom.mode = i % 2 ? ZoomMode::kOff : ZoomMode::kPaper;
      v.guide_lines = i % 3 != 0;
      v.ghost.enabled = i % 5 == 0;
      v.prediction.mode = static_cast<PredictionMode>(i % 3);
      v.link_label = "view " + std::to_string(i);
      engine->setView(v);
      engine->pushCommand({stationTime(5.0 + 1e-3 * i), 1.0, 0.01 * (i % 7)});
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  cv::Mat out(120, 160, CV_8UC3);
  int off = 0, zoomed = 0;
  for (int f = 0; f < 200; ++f) {
    const FrameInfo info = engine->renderFrame(stationTime(6.0 + 0.01 * f), out);
    ASSERT_TRUE(info.has_background);
    (info.zoom->s == 1.0 ? off : zoomed)++;
  }
  done = true;
  gui.join();
  EXPECT_GT(off, 0);
  EXPECT_GT(zoomed, 0);
  // The last view set is the one the next frame uses.
  ViewSettings last = engine->view();
  last.zoom.mode = ZoomMode::kOff;
  engine->setView(last);
  EXPECT_EQ(engine->renderFrame(stationTime(6.0), out).zoom->s, 1.0);
}

}  // namespace
}  // namespace spir
