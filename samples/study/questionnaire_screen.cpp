#include "study/questionnaire_screen.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <string>

namespace spir::study {

std::optional<QuestionnaireInput> questionnaireInputForKey(int key) {
  using In = QuestionnaireInput;
  switch (key & 0xffff) {
    case 0xff52:  // up arrow
    case 'w':
      return In::kUp;
    case 0xff54:  // down arrow
    case 's':
      return In::kDown;
    case 0xff51:  // left arrow
    case 'a':
      return In::kLeft;
    case 0xff53:  // right arrow
    case 'd':
      return In::kRight;
    case 13:
    case 0xff0d:  // Enter
    case ' ':
      return In::kConfirm;
    case 8:
    case 0xff08:  // Backspace
      return In::kBack;
    default:
      return std::nullopt;
  }
}

std::vector<QuestionnaireInput> StickMoves::update(double x, double y) {
  std::vector<QuestionnaireInput> moves;
  const auto side = [](double v) { return v > 0.5 ? 1 : v < -0.5 ? -1 : 0; };
  const int sx = side(x), sy = side(y);
  if (sx != x_ && sx != 0)
    moves.push_back(sx > 0 ? QuestionnaireInput::kRight : QuestionnaireInput::kLeft);
  if (sy != y_ && sy != 0)
    moves.push_back(sy > 0 ? QuestionnaireInput::kDown : QuestionnaireInput::kUp);
  x_ = sx;
  y_ = sy;
  return moves;
}

namespace {

const cv::Scalar kText(235, 235, 235), kTitle(120, 220, 255), kChosen(90, 200, 90),
    kDim(150, 150, 150);

struct Pen {
  cv::Mat& image;
  double scale;
  void text(const std::string& s, double x, double y, const cv::Scalar& colour,
            double size = 0.7) const {
    cv::putText(image, s, {int(x * scale), int(y * scale)}, cv::FONT_HERSHEY_SIMPLEX, size * scale,
                colour, std::max(1, int(1.6 * scale)), cv::LINE_AA);
  }
  void box(double x, double y, double w, double h, const cv::Scalar& colour, bool fill) const {
    cv::rectangle(image, cv::Rect(int(x * scale), int(y * scale), int(w * scale), int(h * scale)),
                  colour, fill ? cv::FILLED : std::max(1, int(2 * scale)), cv::LINE_AA);
  }
};

void drawRatings(const Pen& pen, const QuestionnaireAnswers& a, int row) {
  pen.text("NASA-TLX: how much did each contribute to this condition's workload?", 40, 110, kText);
  for (int i = 0; i < kTlxScales; ++i) {
    const double y = 170 + 62 * i;
    pen.text(kTlxScaleTitles[i], 60, y, i == row ? kChosen : kText);
    pen.box(330, y - 20, 500, 24, kDim, false);
    pen.box(330, y - 20, 5.0 * a.tlx[i], 24, i == row ? kChosen : kDim, true);
    pen.text(std::to_string(a.tlx[i]), 850, y, i == row ? kChosen : kText);
  }
  pen.text("0 low (Performance: good)", 330, 560, kDim, 0.55);
  pen.text("100 high (poor)", 700, 560, kDim, 0.55);
}

void drawComparison(const Pen& pen, int comparison, int choice) {
  const auto pair = tlxPairs()[comparison];
  pen.text("NASA-TLX weights, " + std::to_string(comparison + 1) + " of 15:", 40, 110, kText);
  pen.text("Which contributed more to this condition's workload?", 40, 160, kText);
  const char* sides[2] = {kTlxScaleTitles[pair.first], kTlxScaleTitles[pair.second]};
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 120 : 520;
    pen.box(x, 240, 320, 90, side == choice ? kChosen : kDim, side == choice);
    pen.text(sides[side], x + 24, 295, side == choice ? cv::Scalar(20, 20, 20) : kText, 0.8);
  }
}

void drawUsability(const Pen& pen, const QuestionnaireAnswers& a, int row) {
  pen.text("SUS: 1 strongly disagree ... 5 strongly agree", 40, 100, kText);
  for (int i = 0; i < kSusItems; ++i) {
    const double y = 145 + 44 * i;
    const cv::Scalar colour = i == row ? kChosen : kText;
    pen.text(std::to_string(i + 1) + ". " + kSusStatements[i], 40, y, colour, 0.5);
    for (int v = 1; v <= 5; ++v) {
      pen.box(760 + 34 * (v - 1), y - 16, 26, 22, v == a.sus[i] ? colour : kDim, v == a.sus[i]);
    }
  }
}

}  // namespace

cv::Mat drawQuestionnaire(const QuestionnaireForm& form, int width, int height) {
  cv::Mat screen(height, width, CV_8UC3, cv::Scalar(40, 32, 28));
  const Pen pen{screen, std::min(height / 720.0, width / 960.0)};
  const QuestionnaireAnswers a = form.answers();
  pen.text(a.subject + ", after condition " + a.condition, 40, 50, kTitle, 0.8);
  using Page = QuestionnaireForm::Page;
  switch (form.page()) {
    case Page::kRatings:
      drawRatings(pen, a, form.row());
      break;
    case Page::kComparison:
      drawComparison(pen, form.comparison(), form.choice(form.comparison()));
      break;
    case Page::kUsability:
      drawUsability(pen, a, form.row());
      break;
    case Page::kDone:
      pen.text("Thank you.", 40, 160, kText);
      break;
  }
  pen.text("arrows or stick: choose and change   Enter, space or a button: go on   Backspace: back",
           40, 690, kDim, 0.5);
  return screen;
}

}  // namespace spir::study
