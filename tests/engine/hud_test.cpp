#include "spir/engine/hud.h"

#include <gtest/gtest.h>

namespace spir {
namespace {

TEST(Hud, StaleMeansTheDataStoppedNotThatTheBackgroundIsOld) {
  HudInfo fresh{5.5, 0.4, 2.0, 1.8, "paper-spir", false};  // an old background is normal
  HudInfo old = fresh;
  old.newest_image_age = 7.5;  // but no image for 7.5 s is not
  HudInfo frozen = fresh;
  frozen.pose_age = 2.0;
  const StaleLimits limits;
  EXPECT_FALSE(isStale(fresh, limits));
  EXPECT_TRUE(isStale(old, limits));
  EXPECT_TRUE(isStale(frozen, limits));
  EXPECT_FALSE(isStale(frozen, StaleLimits{2.5, 6.0}));  // limits are the caller's
}

TEST(Hud, TextSaysTheAgesZoomPredictionAndWarnings) {
  HudInfo hud{5.5, 0.4, 2.0, 1.8, "C SPIR | link paper-spir", false};
  HudText text;
  writeHudText(hud, {}, text);
  EXPECT_EQ(text.status, "background 5.5 s old   pose 0.40 s old   zoom 1.80x");
  EXPECT_EQ(text.label, "C SPIR | link paper-spir");
  EXPECT_EQ(text.alarm, "");
  EXPECT_EQ(text.warning, "");
  hud.predicted = true;
  hud.prediction_horizon = 0.52;
  hud.fallback = true;
  hud.pose_age = 3.0;
  hud.notice = "2 stamps refused";
  writeHudText(hud, {}, text);
  EXPECT_EQ(text.status, "background 5.5 s old   pose 3.00 s old, predicted +0.52 s   zoom 1.80x");
  EXPECT_EQ(text.alarm, "STALE");
  EXPECT_EQ(text.warning, "robot may be out of view");
  EXPECT_EQ(text.notice, "2 stamps refused");
  // A view widened past the image says so.
  hud.zoom = 0.4;
  hud.padded = true;
  writeHudText(hud, {}, text);
  EXPECT_EQ(text.status,
            "background 5.5 s old   pose 3.00 s old, predicted +0.52 s   zoom 0.40x (padded)");
  hud.predicted = false;
  writeHudText(hud, {}, text);
  EXPECT_EQ(text.status, "background 5.5 s old   pose 3.00 s old   zoom 0.40x (padded)");
}

}  // namespace
}  // namespace spir
