#include "replay/conditions.h"

#include <spir/log/link_model.h>

#include <gtest/gtest.h>

namespace spir::samples {
namespace {

TEST(Conditions, EachHasOneNameItsLetter) {
  for (Condition c : kConditions) {
    EXPECT_EQ(conditionNamed(conditionName(c)), c);
    EXPECT_EQ(std::string(describe(c)).substr(0, 1), conditionName(c));
  }
  EXPECT_EQ(conditionNamed("D"), Condition::kSpirPredict);
  for (const char* other : {"a", "E", "", "paper-spir", "existing-spir", "AB"}) {
    EXPECT_EQ(conditionNamed(other), std::nullopt) << other;
  }
  try {
    conditionFromName("paper-spir", "--condition");
    ADD_FAILURE() << "a link preset's name was taken for a condition";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "--condition: unknown condition 'paper-spir' (known: A, B, C, D)");
  }
}

TEST(Conditions, NoConditionIsNamedLikeALinkPreset) {
  for (const std::string& link : linkPresetNames()) EXPECT_EQ(conditionNamed(link), std::nullopt);
  EXPECT_STREQ(paperLink(Condition::kFrontCamera), "paper-front");
  for (Condition c : {Condition::kExistingSpir, Condition::kSpir, Condition::kSpirPredict}) {
    EXPECT_STREQ(paperLink(c), "paper-spir");
  }
}

TEST(Conditions, TheOldPresetNamesStillGiveTheirConditionAndLink) {
  const auto is = [](const char* name, Condition c, const char* link) {
    const std::optional<LegacyPreset> p = legacyPreset(name);
    ASSERT_TRUE(p.has_value()) << name;
    EXPECT_EQ(p->condition, c) << name;
    EXPECT_EQ(p->link, link) << name;
  };
  is("paper-front", Condition::kFrontCamera, "paper-front");
  is("existing-spir", Condition::kExistingSpir, "paper-spir");
  is("paper-spir", Condition::kSpir, "paper-spir");
  is("spir-predict", Condition::kSpirPredict, "paper-spir");
  is("ideal", Condition::kSpir, "ideal");
  EXPECT_EQ(legacyPreset("C"), std::nullopt);
}

TEST(PaperViews, BIsExistingSpirCAddsZoomAndLinesDAddsPrediction) {
  const ViewSettings b = conditionView(Condition::kExistingSpir);
  EXPECT_EQ(b.selection, SelectionRule::kDistanceThreshold);
  EXPECT_EQ(b.zoom.mode, ZoomMode::kOff);
  EXPECT_FALSE(b.guide_lines);
  EXPECT_EQ(b.prediction.mode, PredictionMode::kOff);
  EXPECT_FALSE(b.ghost.enabled);

  const ViewSettings c = conditionView(Condition::kSpir);
  EXPECT_EQ(c.selection, SelectionRule::kInView);
  EXPECT_EQ(c.zoom.mode, ZoomMode::kRobotCentred);
  EXPECT_TRUE(c.guide_lines);
  EXPECT_EQ(c.prediction.mode, PredictionMode::kOff);
  EXPECT_FALSE(c.ghost.enabled);

  const ViewSettings d = conditionView(Condition::kSpirPredict);
  EXPECT_EQ(d.selection, c.selection);
  EXPECT_EQ(d.zoom.mode, c.zoom.mode);
  EXPECT_TRUE(d.guide_lines);
  EXPECT_EQ(d.prediction.mode, PredictionMode::kCommands);
  EXPECT_TRUE(d.ghost.enabled);
  EXPECT_TRUE(d.link_label.empty());
  EXPECT_THROW(conditionView(Condition::kFrontCamera), std::invalid_argument);
}

}  // namespace
}  // namespace spir::samples
