#include <spir/log/log_player.h>

#include <spir/engine/jpeg.h>

#include "test_support.h"

#include <gtest/gtest.h>

namespace spir {
namespace {

namespace fs = std::filesystem;

// 4 s of drive: states at 50 Hz, images at 10 Hz, a command every 0.2 s
// (sent 0.01 s before the state of the same time).
const Log& drive() {
  static const Log log = [] {
    const fs::path dir = test::scratchPath("spir_log_player_drive");
    fs::remove_all(dir);
    const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 0.8);
    LogWriter writer(dir, defaultRobotDescription(), camera, "log player test");
    const std::vector<std::uint8_t> jpeg = encodeJpeg(test::testCard(64, 48), 80);
    for (int i = 0; i <= 200; ++i) {
      RobotState s;
      s.stamp = robotTime(0.02 * i);
      s.world_T_robot = planarPose(0.02 * i, 0.0, 0.0);
      s.speed = 1.0;
      writer.addPose(s);
      if (i % 5 == 0) writer.addImage(s.stamp, jpeg, s.world_T_robot);
      if (i % 10 == 0) writer.addCommand({stationTime(0.02 * i - 0.01), 1.0, 0.0});
    }
    writer.close();
    return readLog(dir);
  }();
  return log;
}

struct Played {
  std::vector<PlaybackEvent> events;
  std::vector<double> at;  // the display time each was yielded at
};

// Steps a player at 100 Hz from 0 to `end` s.
Played play(LogPlayer& player, double end) {
  Played p;
  for (int k = 0; k <= static_cast<int>(end * 100 + 0.5); ++k) {
    while (std::optional<PlaybackEvent> e = player.next(stationTime(0.01 * k))) {
      p.events.push_back(std::move(*e));
      p.at.push_back(0.01 * k);
    }
  }
  return p;
}

TEST(LogPlayer, AnIdealLinkDeliversEverythingAtItsStampCommandsFirst) {
  const Log& log = drive();
  LogPlayer player(log, LinkModel(linkPreset("ideal"), 1));
  const Played p = play(player, 4.0);
  std::size_t states = 0, images = 0, commands = 0;
  for (std::size_t i = 0; i < p.events.size(); ++i) {
    const PlaybackEvent& e = p.events[i];
    switch (e.kind) {
      case PlaybackEvent::Kind::kState:
        EXPECT_NEAR(toSeconds(e.state.stamp), p.at[i], 0.0100001) << i;
        ++states;
        break;
      case PlaybackEvent::Kind::kImage:
        ASSERT_NE(e.image, nullptr);
        EXPECT_FALSE(e.jpeg.empty());
        EXPECT_EQ(e.image_stamp, e.image->stamp);
        EXPECT_NEAR(toSeconds(e.image_stamp), p.at[i], 0.0100001) << i;
        ++images;
        break;
      case PlaybackEvent::Kind::kCommand:
        EXPECT_LE(toSeconds(e.command.stamp), p.at[i] + 1e-9);
        // Yielded before anything else that had arrived by the same time.
        if (i > 0) {
          EXPECT_TRUE(p.at[i - 1] < p.at[i] ||
                      p.events[i - 1].kind == PlaybackEvent::Kind::kCommand)
              << i;
        }
        ++commands;
        break;
    }
  }
  EXPECT_EQ(states, log.poses.size());
  EXPECT_EQ(images, log.images.size());
  EXPECT_EQ(commands, log.commands.size());
  EXPECT_EQ(player.pending(Stream::kImages), 0u);
  EXPECT_EQ(player.pending(Stream::kPoses), 0u);
}

// The paper's SPIR link (docs/spec.md §8): an image every 1.4 s, 1.9 s late; states
// 0.5 s late.
TEST(LogPlayer, ThePapersLinkDelaysAndThinsWhatArrives) {
  const Log& log = drive();
  LogPlayer player(log, LinkModel(linkPreset("paper-spir"), 1));
  const Played p = play(player, 4.0);
  std::vector<double> image_stamps;
  for (std::size_t i = 0; i < p.events.size(); ++i) {
    const PlaybackEvent& e = p.events[i];
    if (e.kind == PlaybackEvent::Kind::kImage) {
      EXPECT_NEAR(p.at[i] - toSeconds(e.image_stamp), 1.9, 0.0100001);
      image_stamps.push_back(toSeconds(e.image_stamp));
    } else if (e.kind == PlaybackEvent::Kind::kState) {
      EXPECT_NEAR(p.at[i] - toSeconds(e.state.stamp), 0.5, 0.0100001);
    }
  }
  // Stamps 0, 1.4 (and 2.8 arrives at 4.7, after the end).
  ASSERT_EQ(image_stamps.size(), 2u);
  EXPECT_NEAR(image_stamps[1] - image_stamps[0], 1.4, 1e-9);
  EXPECT_EQ(player.pending(Stream::kImages), 1u);
  EXPECT_GT(player.pending(Stream::kPoses), 0u);
  EXPECT_GT(player.linkModel().channel(Stream::kImages).stats().offered, 30u);
}

TEST(LogPlayer, PushesIntoAnEngineAndCountsWhatItRefused) {
  const Log& log = drive();
  LogPlayer player(log, LinkModel(linkPreset("ideal"), 1));
  Engine engine(EngineSettings{}, defaultRobotModel());
  PlaybackCounts counts;
  player.pushArrived(engine, stationTime(2.0), log.robot.robot_T_camera, counts);
  EXPECT_EQ(counts.states, 101u);  // 0 .. 2.0 s at 50 Hz
  EXPECT_EQ(counts.images, 21u);
  EXPECT_EQ(counts.commands, 11u);
  EXPECT_EQ(counts.commands_rejected, 0u);
  EXPECT_TRUE(counts.states_rejected.empty());
  EXPECT_TRUE(counts.images_rejected.empty());
  EXPECT_EQ(engine.records().size(), 21u);
  cv::Mat frame(48, 64, CV_8UC3);
  EXPECT_TRUE(engine.renderFrame(stationTime(2.0), frame).has_background);

  // Pushed again at the same time: nothing new.
  player.pushArrived(engine, stationTime(2.0), log.robot.robot_T_camera, counts);
  EXPECT_EQ(counts.states, 101u);
}

TEST(LogPlayer, AnImageTheLogCannotSupplyIsCountedNotPushed) {
  const Log& log = drive();
  Log damaged = log;
  // The first image's file replaced by bytes that are no JPEG.
  const fs::path bad = test::scratchPath("spir_log_player_bad.jpg");
  std::ofstream(bad) << "not a jpeg";
  damaged.images[0].file = bad;
  LogPlayer player(damaged, LinkModel(linkPreset("ideal"), 1));
  Engine engine(EngineSettings{}, defaultRobotModel());
  PlaybackCounts counts;
  player.pushArrived(engine, stationTime(0.5), damaged.robot.robot_T_camera, counts);
  EXPECT_EQ(counts.images, 6u);
  EXPECT_EQ(engine.records().size(), 5u);
  std::uint64_t refused = 0;
  for (const auto& [reason, n] : player.refusedFromLog()) refused += n;
  EXPECT_EQ(refused, 1u);
}

// A clock jump in the scenario moves the stamps of what is yielded after it.
TEST(LogPlayer, AppliesTheScenariosClockJump) {
  const Log& log = drive();
  LogPlayer player(log, LinkModel(linkPreset("ideal"), 1),
                   ClockJump{robotTime(1.0), Seconds(3600.0)});
  const Played p = play(player, 2.0);
  for (const PlaybackEvent& e : p.events) {
    if (e.kind != PlaybackEvent::Kind::kState) continue;
    const double original = toSeconds(e.state.stamp) >= 3600.0 ? toSeconds(e.state.stamp) - 3600.0
                                                               : toSeconds(e.state.stamp);
    EXPECT_EQ(toSeconds(e.state.stamp) >= 3600.0, original >= 1.0 - 1e-9) << original;
  }
  ASSERT_TRUE(player.clockJump().has_value());
}

}  // namespace
}  // namespace spir
