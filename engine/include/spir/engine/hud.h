#pragma once
// What the operator is told about a frame: the HUD's facts (ages, zoom,
// prediction, the condition's label, warnings) and the STALE rule, worded
// as the plain text raster paints (spir/raster/compositor.h, HudText).
//
// STALE means the data stopped coming, not that the background is old: SPIR
// shows old backgrounds on purpose (over the paper's link they are 2-3 s old
// on arrival and kept for metres). The robot's pose and the newest image are
// what must keep arriving. Ages are seconds of robot time at the display
// time. Plain values and pure functions; thread-safe.

#include "spir/raster/compositor.h"

#include <string>

namespace spir {

struct HudInfo {
  double background_age = 0.0;    ///< display time minus the background's capture stamp
  double pose_age = 0.0;          ///< display time minus the drawn pose's stamp
  double newest_image_age = 0.0;  ///< display time minus the newest received image's stamp
  double zoom = 1.0;              ///< the zoom factor s
  std::string link;               ///< e.g. "C SPIR | link paper-spir"
  bool fallback = false;          ///< the selection found no record with the robot in view
  /// s the drawn pose was predicted past the newest received state; shown
  /// when `predicted`.
  double prediction_horizon = 0.0;
  bool predicted = false;
  std::string notice = {};  ///< a warning line above the bottom (e.g. refused stamps); empty: none
  bool padded = false;      ///< the view runs past the image (Zoom::padded): "(padded)"
};

/// When the data counts as stopped.
struct StaleLimits {
  double pose_after = 1.5;   ///< s; the paper's poses come every 0.02 s, 0.5 s late
  double image_after = 6.0;  ///< s; the paper's images come every 1.4 s, 1.9 s late
};

/// STALE: the newest pose or the newest image older than its limit.
bool isStale(const HudInfo& hud, const StaleLimits& limits);

/// The HUD's text for `hud`, into `text` (whose strings keep their buffers
/// from frame to frame): the ages and zoom (and the prediction horizon when
/// predicted), the label, STALE, "robot may be out of view", the notice.
void writeHudText(const HudInfo& hud, const StaleLimits& limits, HudText& text);

}  // namespace spir
