#include "spir/engine/hud.h"

#include <cstdio>

namespace spir {

bool isStale(const HudInfo& hud, const StaleLimits& limits) {
  return hud.pose_age > limits.pose_after || hud.newest_image_age > limits.image_after;
}

void writeHudText(const HudInfo& hud, const StaleLimits& limits, HudText& text) {
  char status[160];
  // Past the image's edge the view is padding, not a wider photograph.
  const char* padded = hud.padded ? " (padded)" : "";
  if (hud.predicted) {
    std::snprintf(status, sizeof status,
                  "background %.1f s old   pose %.2f s old, predicted +%.2f s   zoom %.2fx%s",
                  hud.background_age, hud.pose_age, hud.prediction_horizon, hud.zoom, padded);
  } else {
    std::snprintf(status, sizeof status, "background %.1f s old   pose %.2f s old   zoom %.2fx%s",
                  hud.background_age, hud.pose_age, hud.zoom, padded);
  }
  text.status.assign(status);
  text.label.assign(hud.link);
  text.alarm.assign(isStale(hud, limits) ? "STALE" : "");
  text.warning.assign(hud.fallback ? "robot may be out of view" : "");
  text.notice.assign(hud.notice);
}

}  // namespace spir
