#include "replay/paper_views.h"

namespace spir::samples {

ViewSettings paperView(PaperView view) {
  ViewSettings v;
  if (view == PaperView::kExistingSpir) {
    v.selection = SelectionRule::kDistanceThreshold;
    v.zoom.mode = ZoomMode::kOff;
    v.guide_lines = false;
    return v;
  }
  v.selection = SelectionRule::kInView;
  v.zoom.mode = ZoomMode::kRobotCentred;
  v.guide_lines = true;
  if (view == PaperView::kSpirPredict) {
    v.prediction.mode = PredictionMode::kCommands;
    v.ghost.enabled = true;
  }
  return v;
}

std::optional<PaperView> paperViewNamed(const std::string& preset) {
  if (preset == "existing-spir") return PaperView::kExistingSpir;
  if (preset == "paper-spir") return PaperView::kSpir;
  if (preset == "spir-predict") return PaperView::kSpirPredict;
  return std::nullopt;
}

}  // namespace spir::samples
