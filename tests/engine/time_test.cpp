#include "spir/engine/time.h"

#include <gtest/gtest.h>

#include <type_traits>

namespace spir {
namespace {

// The two clocks must never mix without an explicit ClockOffset.
static_assert(!std::is_convertible_v<RobotTime, StationTime>);
static_assert(!std::is_convertible_v<StationTime, RobotTime>);
static_assert(!std::is_convertible_v<double, RobotTime>);
static_assert(!std::is_constructible_v<RobotTime, StationTime>);
static_assert(!std::is_convertible_v<RobotTime, double>);

TEST(Time, StampsCarrySecondsOnTheirClock) {
  const RobotTime t = robotTime(12.25);
  EXPECT_DOUBLE_EQ(toSeconds(t), 12.25);
  EXPECT_DOUBLE_EQ((robotTime(13.0) - t).count(), 0.75);
  EXPECT_DOUBLE_EQ(toSeconds(t + Seconds(0.5)), 12.75);
  EXPECT_TRUE(isFinite(t));
  EXPECT_FALSE(isFinite(robotTime(std::nan(""))));
  EXPECT_FALSE(isFinite(robotTime(INFINITY)));
}

TEST(Time, ClockOffsetConvertsBothWays) {
  const ClockOffset offset(Seconds(-100.5));  // robot clock 100.5 s behind the station's
  const StationTime now = stationTime(1000.0);
  EXPECT_DOUBLE_EQ(toSeconds(offset.toRobot(now)), 899.5);
  EXPECT_DOUBLE_EQ(toSeconds(offset.toStation(offset.toRobot(now))), 1000.0);
  EXPECT_DOUBLE_EQ(offset.robotMinusStation().count(), -100.5);
}

TEST(Time, StationClockIsMonotonic) {
  StationTime previous = StationClock::now();
  for (int i = 0; i < 1000; ++i) {
    const StationTime t = StationClock::now();
    ASSERT_GE(t, previous);
    previous = t;
  }
}

}  // namespace
}  // namespace spir
