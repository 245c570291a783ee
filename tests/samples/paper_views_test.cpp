#include "replay/paper_views.h"

#include <gtest/gtest.h>

namespace spir::samples {
namespace {

TEST(PaperViews, ThePresetsNameTheThreeViewsTheEngineDraws) {
  EXPECT_EQ(paperViewNamed("existing-spir"), PaperView::kExistingSpir);
  EXPECT_EQ(paperViewNamed("paper-spir"), PaperView::kSpir);
  EXPECT_EQ(paperViewNamed("spir-predict"), PaperView::kSpirPredict);
  for (const char* other : {"paper-front", "ideal", "", "Paper-Spir"}) {
    EXPECT_EQ(paperViewNamed(other), std::nullopt) << other;
  }
}

TEST(PaperViews, BIsExistingSpirCAddsZoomAndLinesDAddsPrediction) {
  const ViewSettings b = paperView(PaperView::kExistingSpir);
  EXPECT_EQ(b.selection, SelectionRule::kDistanceThreshold);
  EXPECT_EQ(b.zoom.mode, ZoomMode::kOff);
  EXPECT_FALSE(b.guide_lines);
  EXPECT_EQ(b.prediction.mode, PredictionMode::kOff);
  EXPECT_FALSE(b.ghost.enabled);

  const ViewSettings c = paperView(PaperView::kSpir);
  EXPECT_EQ(c.selection, SelectionRule::kInView);
  EXPECT_EQ(c.zoom.mode, ZoomMode::kRobotCentred);
  EXPECT_TRUE(c.guide_lines);
  EXPECT_EQ(c.prediction.mode, PredictionMode::kOff);
  EXPECT_FALSE(c.ghost.enabled);

  const ViewSettings d = paperView(PaperView::kSpirPredict);
  EXPECT_EQ(d.selection, c.selection);
  EXPECT_EQ(d.zoom.mode, c.zoom.mode);
  EXPECT_TRUE(d.guide_lines);
  EXPECT_EQ(d.prediction.mode, PredictionMode::kCommands);
  EXPECT_TRUE(d.ghost.enabled);
  EXPECT_TRUE(d.link_label.empty());
}

}  // namespace
}  // namespace spir::samples
