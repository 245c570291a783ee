#include "spir/engine/pose_history.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <random>
#include <thread>
#include <vector>

namespace spir {
namespace {

// Closed-form planar motion: constant speed v and turn rate w from the origin.
RobotState circleState(double t, double v = 1.0, double w = 0.4) {
  RobotState s;
  s.stamp = robotTime(t);
  s.world_T_robot =
      planarPose(v / w * std::sin(w * t), v / w * (1 - std::cos(w * t)), wrapAngle(w * t));
  s.speed = v;
  s.yaw_rate = w;
  s.steering = 0.1 + 0.01 * t;
  return s;
}

TEST(PoseHistory, InterpolatesClosedFormCircularMotion) {
  PoseHistory history;
  for (int i = 0; i <= 50; ++i)
    ASSERT_EQ(history.insert(circleState(i * 0.2)), StateInsert::kStored);
  // 50 Hz would be the live rate; 5 Hz samples still reproduce the arc exactly.
  double worst = 0.0;
  for (double t = 0.0; t <= 10.0; t += 0.013) {
    const StateQuery q = history.at(robotTime(t));
    ASSERT_TRUE(q.ok()) << "t=" << t;
    const RobotState truth = circleState(t);
    worst = std::max(
        worst, (q.state.world_T_robot.translation() - truth.world_T_robot.translation()).norm());
    EXPECT_NEAR(wrapAngle(yawOf(q.state.world_T_robot) - yawOf(truth.world_T_robot)), 0.0, 1e-9);
    EXPECT_NEAR(q.state.steering, truth.steering, 1e-12);
    EXPECT_DOUBLE_EQ(toSeconds(q.state.stamp), t);
  }
  EXPECT_LT(worst, 1e-9) << "position error on the arc, metres";
}

TEST(PoseHistory, YawIsUnwrappedAcrossPi) {
  PoseHistory history;
  RobotState a;
  a.stamp = robotTime(0.0);
  a.world_T_robot = planarPose(0, 0, M_PI - 0.05);
  RobotState b = a;
  b.stamp = robotTime(1.0);
  b.world_T_robot = planarPose(0, 0, -M_PI + 0.05);
  history.insert(a);
  history.insert(b);
  const double yaw = yawOf(history.at(robotTime(0.25)).state.world_T_robot);
  EXPECT_NEAR(wrapAngle(yaw - (M_PI - 0.025)), 0.0, 1e-9);
}

TEST(PoseHistory, OutOfOrderSamplesAreInsertedInPlace) {
  PoseHistory history;
  std::vector<int> order(40);
  for (int i = 0; i < 40; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), std::mt19937(5));
  for (int i : order) ASSERT_EQ(history.insert(circleState(i * 0.1)), StateInsert::kStored);
  EXPECT_EQ(history.size(), 40u);
  EXPECT_DOUBLE_EQ(toSeconds(history.oldest()->stamp), 0.0);
  EXPECT_DOUBLE_EQ(toSeconds(history.newest()->stamp), 3.9);
  // Interpolation is as good as for in-order arrival.
  const StateQuery q = history.at(robotTime(1.234));
  ASSERT_TRUE(q.ok());
  EXPECT_LT(
      (q.state.world_T_robot.translation() - circleState(1.234).world_T_robot.translation()).norm(),
      1e-9);
}

TEST(PoseHistory, DuplicatesAreDroppedAndConflictsRejected) {
  PoseHistory history;
  ASSERT_EQ(history.insert(circleState(1.0)), StateInsert::kStored);
  EXPECT_EQ(history.insert(circleState(1.0)), StateInsert::kDuplicate);
  RobotState other = circleState(1.0);
  other.speed = 3.0;
  EXPECT_EQ(history.insert(other), StateInsert::kConflict);
  EXPECT_EQ(history.size(), 1u);
  EXPECT_DOUBLE_EQ(history.newest()->speed, 1.0);  // the first one is kept
  EXPECT_EQ(history.count(StateInsert::kDuplicate), 1u);
  EXPECT_EQ(history.count(StateInsert::kConflict), 1u);
  EXPECT_EQ(history.rejected(), 2u);
}

TEST(PoseHistory, BoundedSpanDropsAndRefusesOldSamples) {
  PoseHistory history(PoseHistory::Options{Seconds(2.0)});
  for (int i = 0; i <= 100; ++i) history.insert(circleState(i * 0.05));  // 0 .. 5 s
  EXPECT_DOUBLE_EQ(toSeconds(history.oldest()->stamp), 3.0);
  EXPECT_EQ(history.size(), 41u);
  EXPECT_EQ(history.insert(circleState(2.9)), StateInsert::kTooOld);
  EXPECT_EQ(history.insert(circleState(3.01)), StateInsert::kStored);  // late but in span
  EXPECT_EQ(history.count(StateInsert::kTooOld), 1u);
}

TEST(PoseHistory, NonFiniteAndNonRigidSamplesAreRejectedWithReasons) {
  PoseHistory history;
  ASSERT_EQ(history.insert(circleState(0.0)), StateInsert::kStored);

  RobotState nan_stamp = circleState(0.5);
  nan_stamp.stamp = robotTime(std::nan(""));
  EXPECT_EQ(history.insert(nan_stamp), StateInsert::kNonFiniteStamp);
  RobotState inf_stamp = circleState(0.5);
  inf_stamp.stamp = robotTime(INFINITY);
  EXPECT_EQ(history.insert(inf_stamp), StateInsert::kNonFiniteStamp);

  RobotState nan_pose = circleState(0.5);
  nan_pose.world_T_robot.translation().y() = std::nan("");
  EXPECT_EQ(history.insert(nan_pose), StateInsert::kNonFinitePose);
  RobotState inf_pose = circleState(0.5);
  inf_pose.world_T_robot.linear()(1, 1) = -INFINITY;
  EXPECT_EQ(history.insert(inf_pose), StateInsert::kNonFinitePose);

  RobotState sheared = circleState(0.5);
  sheared.world_T_robot.linear()(0, 1) += 0.01;
  EXPECT_EQ(history.insert(sheared), StateInsert::kNonUnitRotation);

  RobotState nan_speed = circleState(0.5);
  nan_speed.speed = std::nan("");
  EXPECT_EQ(history.insert(nan_speed), StateInsert::kNonFiniteValue);
  RobotState inf_steer = circleState(0.5);
  inf_steer.steering = INFINITY;
  EXPECT_EQ(history.insert(inf_steer), StateInsert::kNonFiniteValue);

  EXPECT_EQ(history.size(), 1u);
  EXPECT_EQ(history.count(StateInsert::kNonFiniteStamp), 2u);
  EXPECT_EQ(history.count(StateInsert::kNonFinitePose), 2u);
  EXPECT_EQ(history.count(StateInsert::kNonUnitRotation), 1u);
  EXPECT_EQ(history.count(StateInsert::kNonFiniteValue), 2u);
  EXPECT_EQ(history.rejected(), 7u);
  // The last good state is intact and still answers.
  EXPECT_TRUE(history.at(robotTime(0.0)).ok());
}

TEST(PoseHistory, QueriesOutsideTheSpanAreExplicit) {
  PoseHistory history;
  EXPECT_EQ(history.at(robotTime(1.0)).status, StateLookup::kEmpty);
  history.insert(circleState(1.0));
  history.insert(circleState(2.0));
  EXPECT_EQ(history.at(robotTime(0.999)).status, StateLookup::kBeforeOldest);
  EXPECT_EQ(history.at(robotTime(2.001)).status, StateLookup::kAfterNewest);
  EXPECT_EQ(history.at(robotTime(std::nan(""))).status, StateLookup::kBeforeOldest);
  EXPECT_TRUE(history.at(robotTime(1.0)).ok());
  EXPECT_TRUE(history.at(robotTime(2.0)).ok());
  EXPECT_EQ(history.at(robotTime(2.0)).state.world_T_robot.matrix(),
            circleState(2.0).world_T_robot.matrix());
}

TEST(PoseHistory, ConcurrentInsertsAndQueriesStayConsistent) {
  PoseHistory history(PoseHistory::Options{Seconds(5.0)});
  std::atomic<bool> done{false};
  std::atomic<bool> reading{false};
  std::atomic<int> answered{0};
  // The reader keeps checking until the writers are done and it has answered
  // enough queries; the writers start only once it runs, so the two overlap.
  std::thread reader([&] {
    while (!done.load() || answered.load() < 200) {
      reading = true;
      const auto newest = history.newest();
      if (!newest) continue;
      const double t = toSeconds(newest->stamp) - 0.05;
      const StateQuery q = history.at(robotTime(t));
      if (q.ok()) {
        // Every answer lies on the true circle.
        ASSERT_LT((q.state.world_T_robot.translation() - circleState(t).world_T_robot.translation())
                      .norm(),
                  1e-9);
        answered.fetch_add(1);
      }
    }
  });
  while (!reading.load()) std::this_thread::yield();
  std::thread writer_a([&] {
    for (int i = 0; i < 2000; i += 2) history.insert(circleState(i * 0.02));
  });
  std::thread writer_b([&] {
    for (int i = 1; i < 2000; i += 2) history.insert(circleState(i * 0.02));
  });
  writer_a.join();
  writer_b.join();
  done = true;
  reader.join();
  EXPECT_GE(answered.load(), 200);
  EXPECT_EQ(history.count(StateInsert::kStored) + history.rejected(), 2000u);
  EXPECT_DOUBLE_EQ(toSeconds(history.newest()->stamp), 1999 * 0.02);
}

// 1e308 is finite, and poisoned every metric downstream.
TEST(PoseHistory, AbsurdValuesAreOutOfRange) {
  PoseHistory history;
  RobotState s;
  s.stamp = robotTime(1.0);
  s.world_T_robot = planarPose(1e308, 0.0, 0.0);
  EXPECT_EQ(history.insert(s), StateInsert::kOutOfRange);
  s.world_T_robot = planarPose(2e6, 0.0, 0.0);
  EXPECT_EQ(history.insert(s), StateInsert::kOutOfRange);
  s.world_T_robot = planarPose(10.0, 0.0, 0.0);
  s.speed = 1e308;
  EXPECT_EQ(history.insert(s), StateInsert::kOutOfRange);
  s.speed = 1.0;
  s.yaw_rate = -5e3;
  EXPECT_EQ(history.insert(s), StateInsert::kOutOfRange);
  s.yaw_rate = 0.0;
  EXPECT_EQ(history.insert(s), StateInsert::kStored);
  EXPECT_EQ(history.count(StateInsert::kOutOfRange), 4u);
  EXPECT_STRNE(toString(StateInsert::kOutOfRange), "unknown");
  EXPECT_EQ(checkPose(planarPose(0.0, 1e7, 0.0)), PoseDefect::kOutOfRange);
}

// One state stamped 1e9 s made every later valid state
// "too old", freezing the view for good.
RobotState at(double t) {
  RobotState s;
  s.stamp = robotTime(t);
  s.world_T_robot = planarPose(std::fmod(t, 100.0), 0.0, 0.0);
  s.speed = 1.0;
  return s;
}

TEST(PoseHistory, OneFarFutureStampIsRefusedAndCostsNothingElse) {
  PoseHistory history;
  for (int i = 0; i < 50; ++i) ASSERT_EQ(history.insert(at(0.02 * i)), StateInsert::kStored);
  EXPECT_EQ(history.insert(at(1e9)), StateInsert::kFarFuture);
  for (int i = 50; i < 100; ++i) EXPECT_EQ(history.insert(at(0.02 * i)), StateInsert::kStored);
  EXPECT_DOUBLE_EQ(toSeconds(history.newest()->stamp), 0.02 * 99);
  EXPECT_EQ(history.count(StateInsert::kFarFuture), 1u);
  EXPECT_EQ(history.switches(), 0u);
}

// Found by the 10 s outage scenario: the first sample after an outage longer
// than max_jump was refused as far-future, and the view waited for a clock
// jump's run to come back. The receiver's clock says the robot's moved on.
TEST(PoseHistory, AnOutageLongerThanMaxJumpIsNoJump) {
  PoseHistory blind;
  PoseHistory told;
  for (int i = 0; i < 50; ++i) {
    blind.insert(at(0.02 * i));
    told.insert(at(0.02 * i));
  }
  told.expectNow(robotTime(13.0));  // 12 s later by the station's clock
  EXPECT_EQ(blind.insert(at(12.5)), StateInsert::kFarFuture);
  EXPECT_EQ(told.insert(at(12.5)), StateInsert::kStored);
  EXPECT_DOUBLE_EQ(toSeconds(*told.aheadLimit()), 13.0 + told.options().max_jump.count());
  // The estimate widens the window; it does not let 1e9 s in.
  EXPECT_EQ(told.insert(at(1e9)), StateInsert::kFarFuture);
  told.expectNow(robotTime(std::nan("")));  // ignored
  EXPECT_DOUBLE_EQ(toSeconds(*told.aheadLimit()), 13.0 + told.options().max_jump.count());
  EXPECT_FALSE(PoseHistory{}.aheadLimit().has_value());
}

TEST(PoseHistory, AFarFutureFirstSampleIsReplacedByTheRealTimeline) {
  PoseHistory history;
  ASSERT_EQ(history.insert(at(1e9)), StateInsert::kStored);  // nothing to compare it with
  int refused = 0;
  for (int i = 0; i < 60; ++i) refused += history.insert(at(0.02 * i)) != StateInsert::kStored;
  EXPECT_EQ(refused, 24);  // switch_after = 25: the 25th consistent sample switches
  EXPECT_EQ(history.switches(), 1u);
  EXPECT_DOUBLE_EQ(toSeconds(history.oldest()->stamp), 0.0);
  EXPECT_DOUBLE_EQ(toSeconds(history.newest()->stamp), 0.02 * 59);
  EXPECT_EQ(history.size(), 60u);
}

TEST(PoseHistory, AClockJumpIsFollowedButJunkAmongGoodSamplesIsNot) {
  PoseHistory history;
  for (int i = 0; i < 50; ++i) history.insert(at(0.02 * i));
  // Junk far ahead between good samples never makes a run.
  for (int i = 50; i < 200; ++i) {
    EXPECT_EQ(history.insert(at(0.02 * i)), StateInsert::kStored);
    EXPECT_EQ(history.insert(at(5e3 + 0.02 * i)), StateInsert::kFarFuture);
  }
  EXPECT_EQ(history.switches(), 0u);
  // The robot's clock jumps 100 s ahead (a reboot, a resync): followed.
  for (int i = 0; i < 30; ++i) history.insert(at(200.0 + 0.02 * i));
  EXPECT_EQ(history.switches(), 1u);
  EXPECT_DOUBLE_EQ(toSeconds(history.oldest()->stamp), 200.0);
  EXPECT_DOUBLE_EQ(toSeconds(history.newest()->stamp), 200.0 + 0.02 * 29);
  // A flush of old samples never rewinds a held history.
  for (int i = 0; i < 500; ++i) EXPECT_EQ(history.insert(at(0.02 * i)), StateInsert::kTooOld);
  EXPECT_EQ(history.switches(), 1u);
  EXPECT_THROW(PoseHistory(PoseHistory::Options{Seconds(60.0), Seconds(10.0), 0}),
               std::invalid_argument);
}

}  // namespace
}  // namespace spir
