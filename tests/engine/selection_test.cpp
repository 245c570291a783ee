#include "spir/engine/selection.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace spir {
namespace {

// A 1.6 x 0.7 x 0.7 m robot; camera 1.1 m up on the mast, 0.2 rad down, 60 deg.
const Eigen::AlignedBox3d kBody(Eigen::Vector3d(-0.3, -0.35, 0.0), Eigen::Vector3d(1.3, 0.35, 0.7));

CameraModel camera() {
  return CameraModel::fromVerticalFov(64, 48, 60.0 * M_PI / 180.0);
}

Pose3 mount() {
  return poseFromXyzRpy({1.0, 0.0, 1.1}, {0.0, 0.2, 0.0}) * bodyToOptical();
}

const std::vector<std::uint8_t>& jpeg() {
  static const std::vector<std::uint8_t> bytes = encodeJpeg(test::testCard(64, 48), 50);
  return bytes;
}

RecordId add(RecordStore& store, double stamp, const Pose3& world_T_robot) {
  const auto r = store.insert({robotTime(stamp), jpeg(), camera(), mount(), world_T_robot});
  EXPECT_TRUE(r.ok()) << r.detail;
  return r.id;
}

// A drive along +x at 1 m/s with a record every `spacing` metres.
void straightDrive(RecordStore& store, double length, double spacing) {
  for (double x = 0.0; x <= length + 1e-9; x += spacing) add(store, x, planarPose(x, 0.0, 0.0));
}

TEST(Selection, EmptyStoreAnswersNone) {
  RecordStore store;
  const SelectionRequest request{store, planarPose(0, 0, 0), robotTime(0), std::nullopt};
  const DistanceThresholdPolicy distance(5.0, kBody);
  const InViewPolicy in_view(kBody);
  for (const SelectionPolicy* policy : {static_cast<const SelectionPolicy*>(&distance),
                                        static_cast<const SelectionPolicy*>(&in_view)}) {
    const Selection s = policy->select(request);
    EXPECT_EQ(s.kind, SelectionKind::kNone) << policy->name();
    EXPECT_FALSE(s.record);
  }
}

TEST(Selection, DistanceThresholdKeepsThenSwitchesToNewest) {
  RecordStore store;
  straightDrive(store, 20.0, 1.0);
  const DistanceThresholdPolicy policy(5.0, kBody);
  // Records up to x = 20 have arrived; the background was captured at x = 17.
  const RecordId at_17 = store.snapshot()[17]->id;
  // 4 m past the background's capture position: kept.
  Selection s = policy.select({store, planarPose(21.0, 0, 0), robotTime(21), at_17});
  EXPECT_EQ(s.kind, SelectionKind::kKept);
  EXPECT_EQ(s.record->id, at_17);
  // 5.5 m past: switch to the newest record.
  s = policy.select({store, planarPose(22.5, 0, 0), robotTime(22), at_17});
  EXPECT_EQ(s.kind, SelectionKind::kSwitched);
  EXPECT_EQ(s.record, store.newest());
  // No background yet: the newest.
  s = policy.select({store, planarPose(23.0, 0, 0), robotTime(23), std::nullopt});
  EXPECT_EQ(s.kind, SelectionKind::kSwitched);
  EXPECT_EQ(s.record, store.newest());
}

TEST(Selection, NeverARecordWithTheRobotBehindTheCamera) {
  RecordStore store;
  straightDrive(store, 20.0, 1.0);
  // The robot reversed to x = 12: it is behind the cameras of every record
  // captured beyond x = 12 - 1.6 (the mast is 1 m ahead of the rear axle).
  const Pose3 robot = planarPose(12.0, 0, 0);
  const RecordId at_5 = store.snapshot()[5]->id;
  const DistanceThresholdPolicy distance(3.0, kBody);
  const Selection s = distance.select({store, robot, robotTime(25), at_5});
  // The current one (7 m back) is beyond D but the newest does not qualify: keep.
  EXPECT_EQ(s.kind, SelectionKind::kKept);
  EXPECT_EQ(s.record->id, at_5);
  EXPECT_TRUE(robotInView(*s.record, robot, kBody, 0).in_front);

  const InViewPolicy in_view(kBody);
  const Selection v = in_view.select({store, robot, robotTime(25), std::nullopt});
  ASSERT_TRUE(v.record);
  EXPECT_FALSE(v.fallback());
  EXPECT_TRUE(robotInView(*v.record, robot, kBody, 8.0).inside);
  EXPECT_LT(v.record->world_T_robot.translation().x(), 12.0 - 1.0);
}

TEST(Selection, FallbackIsFlaggedWhenNothingQualifies) {
  RecordStore store;
  straightDrive(store, 10.0, 1.0);
  // The robot is far away sideways: behind or outside every camera.
  const Pose3 robot = planarPose(5.0, 40.0, M_PI / 2);
  const InViewPolicy in_view(kBody);
  const Selection v = in_view.select({store, robot, robotTime(10), std::nullopt});
  EXPECT_EQ(v.kind, SelectionKind::kFallback);
  EXPECT_EQ(v.record, store.newest());
  const DistanceThresholdPolicy distance(5.0, kBody);
  const Selection d = distance.select({store, planarPose(-20, 0, 0), robotTime(10), std::nullopt});
  EXPECT_EQ(d.kind, SelectionKind::kFallback);
  EXPECT_TRUE(d.fallback());
}

TEST(Selection, InViewPrefersTheTargetDistanceBehindTheRobot) {
  RecordStore store;
  straightDrive(store, 30.0, 0.5);
  InViewPolicy::Options options;
  options.target_distance = 6.0;
  options.age_weight = 0.0;
  const InViewPolicy policy(kBody, options);
  const Pose3 robot = planarPose(25.0, 0, 0);
  const Selection s = policy.select({store, robot, robotTime(30), std::nullopt});
  ASSERT_TRUE(s.record);
  EXPECT_EQ(s.kind, SelectionKind::kSwitched);
  // The camera sits 1 m ahead of the rear axle: 6 m behind the robot means
  // capture at x = 25 - 6 - 1 = 18.
  EXPECT_NEAR(s.record->world_T_robot.translation().x(), 18.0, 0.25 + 1e-9);
}

// Drives from x = 15 to 28 in 5 cm steps, feeding each selection back as the
// current background, and counts the switches.
int countSwitches(const SelectionPolicy& policy, const RecordStore& store) {
  std::optional<RecordId> current;
  int switches = 0;
  for (double x = 15.0; x <= 28.0; x += 0.05) {
    const Selection s = policy.select({store, planarPose(x, 0, 0), robotTime(30), current});
    EXPECT_TRUE(s.record);
    if (!s.record) return switches;
    if (s.kind == SelectionKind::kSwitched) ++switches;
    current = s.record->id;
  }
  return switches;
}

TEST(Selection, InViewHysteresisAvoidsFlicker) {
  RecordStore store;
  straightDrive(store, 30.0, 0.5);
  InViewPolicy::Options options;
  options.age_weight = 0.0;
  options.hysteresis = 0.2;
  // 13 m of travel with a 0.2 relative-cost band (1.2 m at 6 m): about 13 / 1.2
  // switches. Without hysteresis every 0.5 m record would take over.
  const int switches = countSwitches(InViewPolicy(kBody, options), store);
  EXPECT_LE(switches, 13);
  EXPECT_GE(switches, 5);
  options.hysteresis = 0.0;
  EXPECT_GT(countSwitches(InViewPolicy(kBody, options), store), 2 * switches);
}

// Cameras up to max_distance qualify even when they lie outside the first,
// narrower search around the ideal viewpoint.
TEST(Selection, FarCamerasQualifyWhenNothingNearerDoes) {
  RecordStore store;
  add(store, 1.0, planarPose(0.0, 0, 0));      // camera at x = 1
  const Pose3 robot = planarPose(20.0, 0, 0);  // 19 m ahead of that camera
  const InViewPolicy policy(kBody);            // target 6 m, max 20 m
  const Selection s = policy.select({store, robot, robotTime(20), std::nullopt});
  EXPECT_EQ(s.kind, SelectionKind::kSwitched);
  ASSERT_TRUE(s.record);
  EXPECT_NEAR(robotInView(*s.record, robot, kBody, 0).ground_distance, 19.0, 1e-9);
  // Beyond max_distance it does not qualify: fallback.
  const Selection far = policy.select({store, planarPose(22.5, 0, 0), robotTime(22), std::nullopt});
  EXPECT_EQ(far.kind, SelectionKind::kFallback);
}

TEST(Selection, TiesGoToTheNewerRecordDeterministically) {
  RecordStore store;
  // Two laps over the same spot: identical geometry, different stamps.
  const RecordId old_id = add(store, 1.0, planarPose(10.0, 0, 0));
  const RecordId new_id = add(store, 100.0, planarPose(10.0, 0, 0));
  InViewPolicy::Options options;
  options.age_weight = 0.0;
  const InViewPolicy policy(kBody, options);
  for (int i = 0; i < 5; ++i) {
    const Selection s =
        policy.select({store, planarPose(17.0, 0, 0), robotTime(101), std::nullopt});
    ASSERT_TRUE(s.record);
    EXPECT_EQ(s.record->id, new_id);
  }
  EXPECT_NE(old_id, new_id);
  // With freshness weighted, the newer one wins by cost as well.
  const InViewPolicy fresh(kBody);
  EXPECT_LT(*fresh.cost(*store.find(new_id), planarPose(17, 0, 0), robotTime(101)),
            *fresh.cost(*store.find(old_id), planarPose(17, 0, 0), robotTime(101)));
}

TEST(RecordStoreIndex, NearFindsExactlyTheRecordsInTheDisc) {
  RecordStore::Options store_options;
  store_options.max_records = 5000;
  RecordStore store(store_options);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-60.0, 60.0);
  for (int i = 0; i < 3000; ++i) add(store, i, planarPose(u(rng), u(rng), u(rng)));
  const Eigen::Vector2d centre(7.5, -3.0);
  const double radius = 9.0;
  std::vector<RecordId> expected;
  for (const RecordPtr& r : store.snapshot()) {
    if ((r->world_T_camera().translation().head<2>() - centre).norm() <= radius) {
      expected.push_back(r->id);
    }
  }
  std::vector<RecordId> found;
  for (const RecordPtr& r : store.near(centre, radius, 100000)) found.push_back(r->id);
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, expected);
  EXPECT_GT(expected.size(), 20u);
  // A disc larger than the data takes the other path and still agrees.
  EXPECT_EQ(store.near(centre, 1e9, 100000).size(), store.size());
  // Per-cell limits keep the newest.
  for (const RecordPtr& r : store.near(centre, radius, 1)) {
    EXPECT_NE(std::find(expected.begin(), expected.end(), r->id), expected.end());
  }
  EXPECT_TRUE(store.near({std::nan(""), 0.0}, 5.0, 10).empty());
}

TEST(RecordStoreIndex, EvictedRecordsLeaveTheIndex) {
  RecordStore::Options options;
  options.max_records = 10;
  RecordStore store(options);
  for (int i = 0; i < 50; ++i) add(store, i, planarPose(0.1 * i, 0, 0));
  const auto found = store.near({2.5, 0.0}, 100.0, 1000);
  EXPECT_EQ(found.size(), 10u);
  for (const RecordPtr& r : found) EXPECT_GE(toSeconds(r->stamp), 40.0);
}

}  // namespace
}  // namespace spir
