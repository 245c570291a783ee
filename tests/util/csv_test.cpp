#include "spir/util/csv.h"

#include <gtest/gtest.h>

namespace spir {
namespace {

using Fields = std::vector<std::string>;

TEST(Csv, NCommasGiveNPlusOneFields) {
  EXPECT_EQ(splitCsvLine("a,b,c"), (Fields{"a", "b", "c"}));
  EXPECT_EQ(splitCsvLine("a,,c"), (Fields{"a", "", "c"}));
  EXPECT_EQ(splitCsvLine("a,"), (Fields{"a", ""}));
  EXPECT_EQ(splitCsvLine(",a"), (Fields{"", "a"}));
  EXPECT_EQ(splitCsvLine(","), (Fields{"", ""}));
}

TEST(Csv, AnEmptyLineIsOneEmptyField) {
  EXPECT_EQ(splitCsvLine(""), (Fields{""}));
}

TEST(Csv, ACarriageReturnEndsTheLineNotTheField) {
  EXPECT_EQ(splitCsvLine("a,log\r"), (Fields{"a", "log"}));
  EXPECT_EQ(splitCsvLine("\r"), (Fields{""}));
  // Only a final one: one inside a field is the field's.
  EXPECT_EQ(splitCsvLine("a\rb,c"), (Fields{"a\rb", "c"}));
}

TEST(Csv, JoinIsSplitsInverse) {
  for (const Fields& fields : {Fields{"a"}, Fields{""}, Fields{"", ""}, Fields{"x", "", "1.5"}}) {
    EXPECT_EQ(splitCsvLine(joinCsvLine(fields)), fields);
  }
  EXPECT_EQ(joinCsvLine({"a", "b"}), "a,b");
}

}  // namespace
}  // namespace spir
