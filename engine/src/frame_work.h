#pragma once
// One display frame in flight through the engine's stages (engine.h): what
// plan() decided and the scratch the later stages fill. Each FrameSource
// token owns one; renderFrame() reuses the engine's own. Private to engine/.

#include "spir/engine/engine.h"

#include <chrono>

namespace spir {

/// A view and what is made from it once, shared by the frames that use it.
struct EngineView {
  ViewSettings settings;
  std::unique_ptr<SelectionPolicy> policy;
};

struct FrameWork {
  cv::Mat* target = nullptr;  ///< the output (CV_8UC3 or CV_8UC4, sized)
  cv::Mat bgr_scratch;        ///< the BGR frame when the target is BGRA

  // plan()
  std::chrono::steady_clock::time_point started;
  FrameInfo info;
  const char* waiting = nullptr;           ///< the waiting screen's text, or null
  std::shared_ptr<const EngineView> view;  ///< the view this frame uses, throughout
  RecordPtr record;
  RecordPtr newest;   ///< the newest stored record at plan() (the HUD's, the inset's)
  RobotState latest;  ///< the newest received state
  RobotState drawn;   ///< the state the robot is drawn at (predicted, or latest)
  std::optional<OperatorCommand> command;  ///< the newest command, for the lines
  Pose3 camera_T_robot = Pose3::Identity();
  Pose3 camera_T_ghost = Pose3::Identity();
  HudInfo hud;
  HudText hud_text;  // hud worded, for the compositor
  // prepare()
  DecodedImage background;
  DecodedImage inset;  ///< the newest record's image, when the view has an inset
  RobotTime inset_stamp;
  // cast() and finish()
  RobotLayer robot_layer;
  RobotLayer ghost_layer;  ///< at 1/downscale resolution, when info.ghost_drawn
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
