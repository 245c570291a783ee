#pragma once
// One display frame in flight through the engine's stages (engine.h): what
// plan() decided and the scratch the later stages fill. Each FrameSource
// token owns one; renderFrame() reuses the engine's own. Private to engine/.

#include "spir/engine/engine.h"

#include <chrono>

namespace spir {

struct FrameWork {
  cv::Mat* target = nullptr;  ///< the output (CV_8UC3 or CV_8UC4, sized)
  cv::Mat bgr_scratch;        ///< the BGR frame when the target is BGRA

  // plan()
  std::chrono::steady_clock::time_point started;
  FrameInfo info;
  const char* waiting = nullptr;  ///< the waiting screen's text, or null
  RecordPtr record;
  RobotState latest;
  Pose3 camera_T_robot = Pose3::Identity();
  HudInfo hud;
  // prepare()
  DecodedImage background;
  // cast() and finish()
  RobotLayer robot_layer;
  LineLayer line_layer;
  GuideLines guide_lines;
  std::vector<Polyline3> polylines;

  int width() const { return target->cols; }
  int height() const { return target->rows; }
  /// Where the stages draw: the target itself when it is BGR.
  cv::Mat& bgr() {
    if (target->type() == CV_8UC3) return *target;
    bgr_scratch.create(target->size(), CV_8UC3);
    return bgr_scratch;
  }
};

}  // namespace spir
