#include "spir/log/link_model.h"
#include "spir/log/link_scenario.h"

#include "spir/engine/pose_history.h"
#include "spir/engine/record_store.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numeric>

namespace spir {
namespace {

std::vector<RobotTime> stamps(double rate, double duration) {
  std::vector<RobotTime> out;
  for (int i = 0; i < static_cast<int>(duration * rate); ++i) out.push_back(robotTime(i / rate));
  return out;
}

TEST(LinkModel, PaperSpirPresetSendsEvery1_4sAndDelays1_9s) {
  LinkModel link(linkPreset("paper-spir"), 1);
  LinkChannel& images = link.channel(Stream::kImages);
  std::vector<Delivery> got;
  for (RobotTime t : stamps(10.0, 100.0)) {  // a 10 Hz camera for 100 s
    for (const Delivery& d : images.offer(t, 25000)) got.push_back(d);
  }
  ASSERT_EQ(got.size(), 72u);  // 0, 1.4, ..., 99.4
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(toSeconds(got[i].sent), 1.4 * i, 1e-9);
    EXPECT_NEAR(toSeconds(got[i].arrival) - toSeconds(got[i].sent), 1.9, 1e-9);
  }
  EXPECT_EQ(link.settings().jpeg_quality, 50);
  LinkChannel& poses = link.channel(Stream::kPoses);
  std::size_t delivered = 0;
  for (RobotTime t : stamps(50.0, 10.0)) {
    for (const Delivery& d : poses.offer(t, 64)) {
      EXPECT_NEAR(toSeconds(d.arrival) - toSeconds(d.sent), 0.5, 1e-12);
      ++delivered;
    }
  }
  EXPECT_EQ(delivered, 500u);
}

TEST(LinkModel, PresetsMatchThePapersTable) {
  const LinkSettings front = linkPreset("paper-front");
  EXPECT_DOUBLE_EQ(front.images.interval.count(), 0.7);
  EXPECT_DOUBLE_EQ(front.images.latency.count(), 1.2);
  EXPECT_EQ(front.jpeg_quality, 15);
  EXPECT_DOUBLE_EQ(front.poses.interval.count(), 0.02);
  EXPECT_DOUBLE_EQ(front.poses.latency.count(), 0.5);
  const LinkSettings ideal = linkPreset("ideal");
  EXPECT_DOUBLE_EQ(ideal.images.latency.count(), 0.0);
  try {
    linkPreset("carrier-pigeon");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("paper-spir, paper-front, ideal"), std::string::npos);
  }
}

TEST(LinkModel, LossJitterAndDuplicationRatesForAFixedSeed) {
  StreamSettings s;
  s.latency = Seconds(0.5);
  s.jitter = Seconds(0.2);
  s.loss = 0.1;
  s.duplicate = 0.05;
  LinkChannel channel(s, 42);
  double delay_sum = 0.0;
  std::size_t firsts = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    for (const Delivery& d : channel.offer(robotTime(i * 0.02), 64)) {
      if (d.duplicate) continue;
      delay_sum += toSeconds(d.arrival) - toSeconds(d.sent);
      ++firsts;
    }
  }
  const ChannelStats& stats = channel.stats();
  // 3-sigma bounds for n = 20000: loss +-0.0064, duplicates +-0.0048.
  EXPECT_NEAR(static_cast<double>(stats.lost) / n, 0.1, 0.0064);
  EXPECT_NEAR(static_cast<double>(stats.duplicated) / (n - stats.lost), 0.05, 0.0048);
  EXPECT_NEAR(delay_sum / firsts, 0.5 + 0.1, 0.003);  // uniform jitter: mean 0.1 s
  EXPECT_GT(stats.reordered, 0u);                     // 0.2 s of jitter on a 0.02 s stream reorders
  EXPECT_EQ(stats.delivered, firsts + stats.duplicated);
}

TEST(LinkModel, BurstLossHasTheGilbertMeanBurstLength) {
  StreamSettings s;
  s.burst = {0.02, 0.25};  // mean burst 4 messages, 7.4 % lost in the long run
  LinkChannel channel(s, 7);
  int bursts = 0;
  int lost_in_bursts = 0;
  bool in_burst = false;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const bool lost = channel.offer(robotTime(i * 0.02), 64).empty();
    if (lost) {
      ++lost_in_bursts;
      if (!in_burst) ++bursts;
    }
    in_burst = lost;
  }
  EXPECT_NEAR(static_cast<double>(lost_in_bursts) / bursts, 4.0, 0.25);
  EXPECT_NEAR(static_cast<double>(channel.stats().lost) / n, 0.02 / 0.27, 0.006);
}

TEST(LinkModel, OutagesDropEverythingInTheirWindow) {
  StreamSettings s;
  s.latency = Seconds(0.1);
  s.outages = {{robotTime(2.0), robotTime(3.0)}};
  LinkChannel channel(s, 3);
  for (RobotTime t : stamps(50.0, 5.0)) {
    const bool in_window = t >= robotTime(2.0) && t < robotTime(3.0);
    EXPECT_EQ(channel.offer(t, 64).empty(), in_window) << toSeconds(t);
  }
  EXPECT_EQ(channel.stats().lost, 50u);
}

TEST(LinkModel, BitRateSerialisesImagesBackToBack) {
  StreamSettings s;
  s.latency = Seconds(0.2);
  s.bit_rate = 200000.0;  // 200 kbit/s: a 25 kB image takes 1 s to send
  LinkChannel channel(s, 5);
  const auto a = channel.offer(robotTime(0.0), 25000);
  const auto b = channel.offer(robotTime(0.5), 25000);  // waits for the first
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_NEAR(toSeconds(a[0].arrival), 1.2, 1e-12);
  EXPECT_NEAR(toSeconds(b[0].arrival), 2.2, 1e-12);
}

TEST(LinkModel, SameSeedSameDeliveriesOtherSeedOthers) {
  LinkSettings settings = linkPreset("paper-spir");
  settings.poses.jitter = Seconds(0.1);
  settings.poses.loss = 0.2;
  const auto run = [&](std::uint64_t seed) {
    LinkModel link(settings, seed);
    std::vector<double> out;
    for (RobotTime t : stamps(50, 20)) {
      for (const Delivery& d : link.channel(Stream::kPoses).offer(t, 64)) {
        out.push_back(toSeconds(d.arrival));
      }
    }
    return out;
  };
  EXPECT_EQ(run(11), run(11));
  EXPECT_NE(run(11), run(12));
}

TEST(LinkModel, ClockOffsetShiftsArrivalsOntoTheStationClock) {
  LinkSettings settings = linkPreset("paper-spir");
  settings.clock = ClockOffset(Seconds(100.0));  // robot clock 100 s ahead
  LinkModel link(settings, 1);
  const auto d = link.channel(Stream::kPoses).offer(robotTime(150.0), 64);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_DOUBLE_EQ(toSeconds(d[0].arrival), 50.5);
}

TEST(LinkModel, RejectsImpossibleSettings) {
  StreamSettings s;
  s.loss = 1.5;
  EXPECT_THROW(LinkChannel(s, 1), std::invalid_argument);
  StreamSettings t;
  t.latency = Seconds(-1);
  EXPECT_THROW(LinkChannel(t, 1), std::invalid_argument);
  LinkSettings q = linkPreset("ideal");
  q.jpeg_quality = 0;
  EXPECT_THROW(LinkModel(q, 1), std::invalid_argument);
}

// A hostile link (jitter, reordering, duplicates, loss) feeding the engine:
// the pose history and the record store end up sorted, deduplicated and true
// to the source, with every duplicate counted.
TEST(LinkModel, ReorderedAndDuplicatedStreamsDoNotCorruptTheEngine) {
  LinkSettings settings = linkPreset("paper-spir");
  settings.images.interval = Seconds(0.2);
  settings.images.jitter = Seconds(0.8);
  settings.images.duplicate = 0.3;
  settings.images.reorder = 0.3;
  settings.poses.jitter = Seconds(0.1);
  settings.poses.duplicate = 0.2;
  settings.poses.reorder = 0.1;
  settings.poses.loss = 0.05;
  LinkModel link(settings, 2026);

  const auto truth = [](double t) { return planarPose(t, std::sin(t), 0.3 * t); };
  const std::vector<RobotTime> pose_stamps = stamps(50.0, 30.0);
  const std::vector<RobotTime> image_stamps = stamps(10.0, 30.0);
  const CameraModel camera = CameraModel::fromVerticalFov(64, 48, 1.0);
  const std::vector<std::uint8_t> jpeg = link.encodeImage(test::testCard(64, 48));
  const std::vector<std::size_t> sizes(image_stamps.size(), jpeg.size());
  const std::vector<Arrival> arrivals = simulateLink(link, pose_stamps, image_stamps, sizes);
  for (std::size_t i = 1; i < arrivals.size(); ++i) ASSERT_LE(arrivals[i - 1].at, arrivals[i].at);

  PoseHistory history;
  RecordStore store;
  std::size_t pose_duplicates = 0;
  std::size_t image_duplicates = 0;
  for (const Arrival& a : arrivals) {
    if (a.stream == Stream::kPoses) {
      RobotState s;
      s.stamp = pose_stamps[a.index];
      s.world_T_robot = truth(toSeconds(s.stamp));
      history.insert(s);
      pose_duplicates += a.duplicate;
    } else {
      // Images carry their capture pose, as the robot sends it.
      const RobotTime t = image_stamps[a.index];
      store.insert({t, jpeg, camera, Pose3::Identity(), truth(toSeconds(t))});
      image_duplicates += a.duplicate;
    }
  }
  EXPECT_GT(link.channel(Stream::kPoses).stats().reordered, 0u);
  EXPECT_GT(link.channel(Stream::kImages).stats().reordered, 0u);
  EXPECT_EQ(history.count(StateInsert::kDuplicate), pose_duplicates);
  EXPECT_EQ(store.count(RecordInsert::kDuplicate), image_duplicates);
  EXPECT_EQ(history.size(),
            link.channel(Stream::kPoses).stats().sent - link.channel(Stream::kPoses).stats().lost);
  EXPECT_EQ(store.size(), link.channel(Stream::kImages).stats().sent);
  // Interpolated poses agree with the source wherever the history has data.
  for (double t = 1.0; t < 29.0; t += 0.37) {
    const StateQuery q = history.at(robotTime(t));
    ASSERT_TRUE(q.ok());
    EXPECT_LT((q.state.world_T_robot.translation() - truth(t).translation()).norm(), 2e-3) << t;
  }
  const std::vector<RecordPtr> records = store.snapshot();
  for (std::size_t i = 1; i < records.size(); ++i)
    ASSERT_LT(records[i - 1]->stamp, records[i]->stamp);
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(LinkScenario, StartsFromItsBaseAndNamesBadKeys) {
  const LinkScenario s = parseLinkScenario(
      "name: lossy\nbase: paper-spir\nimages: {loss: 0.3, outages: [[15, 25]]}\n"
      "poses: {duplicate: 0.2}\nclock_jump: {at: 20, by: 3600}\n",
      "s.yaml");
  EXPECT_EQ(s.link.name, "lossy");
  EXPECT_DOUBLE_EQ(s.link.images.interval.count(), 1.4);  // from paper-spir
  EXPECT_DOUBLE_EQ(s.link.images.loss, 0.3);
  ASSERT_EQ(s.link.images.outages.size(), 1u);
  EXPECT_DOUBLE_EQ(toSeconds(s.link.images.outages[0].end), 25.0);
  EXPECT_DOUBLE_EQ(s.link.poses.duplicate, 0.2);
  ASSERT_TRUE(s.clock_jump.has_value());
  EXPECT_DOUBLE_EQ(toSeconds(s.clock_jump->apply(robotTime(21.0))), 3621.0);
  EXPECT_DOUBLE_EQ(toSeconds(s.clock_jump->apply(robotTime(19.0))), 19.0);
  EXPECT_EQ(parseLinkScenario("{}", "s").link.name, "ideal");
  const auto error = [](const std::string& yaml) {
    return errorOf([&] { parseLinkScenario(yaml, "s.yaml"); });
  };
  EXPECT_EQ(error("images: {los: 0.3}"), "s.yaml: images.los: unknown key");
  EXPECT_EQ(error("images: {loss: 1.5}"), "s.yaml: images.loss: must lie in [0, 1]");
  EXPECT_EQ(error("poses: {latency: .nan}"), "s.yaml: poses.latency: must be finite");
  EXPECT_EQ(error("images: {outages: [[25, 15]]}"), "s.yaml: images.outages[0]: needs begin < end");
  EXPECT_EQ(error("clock_jump: {at: 1, by: 1e300}"),
            "s.yaml: clock_jump.by: must lie within 1e9 s");
  EXPECT_NE(error("base: paper-xyz").find("s.yaml: base: unknown link preset 'paper-xyz'"),
            std::string::npos);
  EXPECT_EQ(error("jpeg_quality: 101"), "s.yaml: jpeg_quality: must lie in 1..100");
  // The name is drawn on every frame: a 900 KB one cost 54 ms a frame.
  const std::string bounded =
      "s.yaml: name: must be 1 to 64 bytes of UTF-8 text without control characters";
  EXPECT_EQ(error("name: " + std::string(900'000, 'x')), bounded);
  EXPECT_EQ(error("name: \"\""), bounded);
  EXPECT_EQ(error("name: \"a\\nb\""),
            "s.yaml: name: expected UTF-8 text without control characters");
  EXPECT_EQ(parseLinkScenario("name: " + std::string(64, 'x'), "s").link.name.size(), 64u);
}

}  // namespace
}  // namespace spir
