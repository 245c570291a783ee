#pragma once
// The questionnaire form (questionnaire.h) as the study window shows it, and
// the keys that answer it: arrows or w/a/s/d move, Enter or space go on,
// Backspace goes back; a controller's stick moves (pushed past half way;
// each push one move) and any button goes on. Pure functions of the form's
// state and the input; drawing allocates the image it returns.

#include "study/questionnaire.h"

#include <opencv2/core.hpp>

#include <optional>
#include <vector>

namespace spir::study {

/// The move a key gives (cv::waitKeyEx's code, any modifier bits above
/// 0xffff ignored); nullopt for a key the form does not use.
std::optional<QuestionnaireInput> questionnaireInputForKey(int key);

/// Turns a controller's axes (x right, y down, in [-1, 1]) into moves: one
/// move each time an axis goes past +-0.5 from nearer the centre.
class StickMoves {
 public:
  std::vector<QuestionnaireInput> update(double x, double y);

 private:
  int x_ = 0;
  int y_ = 0;
};

/// The form's current page, `width` x `height` pixels (BGR), with the
/// subject, the condition and how to answer.
cv::Mat drawQuestionnaire(const QuestionnaireForm& form, int width, int height);

}  // namespace spir::study
