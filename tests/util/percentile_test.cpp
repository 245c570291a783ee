#include "spir/util/percentile.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace spir {
namespace {

// Worked by hand from the definition in percentile.h: r = max(1, ceil(p n)).
TEST(Percentile, MatchesTheNearestRankDefinitionOnAHandWorkedSet) {
  const std::vector<double> v{40, 15, 50, 35, 20};  // sorted: 15 20 35 40 50
  EXPECT_EQ(percentile(v, 0.0), 15);                // r = max(1, 0) = 1
  EXPECT_EQ(percentile(v, 0.05), 15);               // ceil(0.25) = 1
  EXPECT_EQ(percentile(v, 0.30), 20);               // ceil(1.5) = 2
  EXPECT_EQ(percentile(v, 0.40), 20);               // 2.0 exactly: r = 2
  EXPECT_EQ(percentile(v, 0.50), 35);               // ceil(2.5) = 3
  EXPECT_EQ(percentile(v, 0.95), 50);               // ceil(4.75) = 5
  EXPECT_EQ(percentile(v, 1.0), 50);
}

TEST(Percentile, OfAnEvenCountTheMedianIsTheLowerMiddle) {
  EXPECT_EQ(percentile({4, 1, 3, 2}, 0.5), 2);  // r = 2 of 1 2 3 4
  EXPECT_EQ(percentile({7}, 0.5), 7);
}

TEST(Percentile, ARankWithinRoundingOfAnIntegerIsThatInteger) {
  // 0.95 * 100 and 0.99 * 100 in double lie a hair off 95 and 99.
  std::vector<double> hundred;
  for (int i = 1; i <= 100; ++i) hundred.push_back(i);
  EXPECT_EQ(percentile(hundred, 0.95), 95);
  EXPECT_EQ(percentile(hundred, 0.99), 99);
  EXPECT_EQ(percentile(hundred, 0.07), 7);  // 0.07 * 100 = 7.000000000000001
  EXPECT_EQ(nearestRank(10, 0.7), 7u);      // 0.7 * 10 = 7.000000000000001
  EXPECT_EQ(nearestRank(3, 0.1), 1u);
  EXPECT_EQ(nearestRank(1000, 0.999), 999u);
}

TEST(Percentile, RefusesNoValuesAndAPOutsideZeroToOne) {
  EXPECT_THROW(percentile({}, 0.5), std::invalid_argument);
  EXPECT_THROW(percentile({1.0}, -0.1), std::invalid_argument);
  EXPECT_THROW(percentile({1.0}, 1.5), std::invalid_argument);
  EXPECT_THROW(nearestRank(0, 0.5), std::invalid_argument);
}

}  // namespace
}  // namespace spir
