#include "person.h"

#include "study/questionnaire_screen.h"

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace spir::study {

PersonOperator::PersonOperator(const Protocol& protocol, Joysticks* joysticks,
                               int trials_in_session)
    : protocol_(protocol), joysticks_(joysticks), trials_(trials_in_session) {
  cv::namedWindow(kStudyWindow, cv::WINDOW_NORMAL | cv::WINDOW_GUI_NORMAL);
  cv::resizeWindow(kStudyWindow, protocol.display_width, protocol.display_height);
}

void PersonOperator::readKey(int wait_ms) {
  last_key_ = cv::waitKeyEx(wait_ms);
  if (last_key_ >= 0) keys_.press(last_key_ & 0xffff);
}

void PersonOperator::showInstructions(const PlannedTrial& trial) {
  cv::Mat screen(protocol_.display_height, protocol_.display_width, CV_8UC3,
                 cv::Scalar(40, 32, 28));
  std::vector<std::string> lines;
  std::ostringstream head;
  head << subjectName(trial.subject) << ", trial " << trial.order << " of " << trials_
       << (trial.practice ? " (practice)" : "") << ": condition " << describe(trial.condition);
  lines.push_back(head.str());
  lines.push_back("");
  for (const std::string& l : explain(trial.condition)) lines.push_back(l);
  lines.push_back("");
  lines.push_back("Drive one lap of the course, counter-clockwise, keeping to the");
  lines.push_back("centre of the road, as fast as you safely can.");
  lines.push_back("The lap ends at the start line, or after " +
                  std::to_string(static_cast<int>(protocol_.time_limit)) + " s.");
  lines.push_back("");
  if (joysticks_ && joysticks_->isOpen()) {
    lines.push_back("Controls: " + joysticks_->opened().name + " (steering and speed).");
  } else {
    lines.push_back("Controls: w/s faster/slower, a/d steer, space stops.");
  }
  lines.push_back("Press SPACE, Enter or a controller button to start.  q quits the study.");
  const double scale = std::min(protocol_.display_height / 720.0, protocol_.display_width / 960.0);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    cv::putText(screen, lines[i], {int(60 * scale), int((90 + 38 * i) * scale)},
                cv::FONT_HERSHEY_SIMPLEX, 0.8 * scale,
                i == 0 ? cv::Scalar(120, 220, 255) : cv::Scalar(235, 235, 235),
                std::max(1, int(2 * scale)), cv::LINE_AA);
  }
  std::printf("instructions: %s\n", head.str().c_str());
  std::fflush(stdout);
  for (;;) {
    cv::imshow(kStudyWindow, screen);
    last_key_ = cv::waitKeyEx(30);
    const int key = last_key_ & 0xffff;
    if (joysticks_) joysticks_->update();
    if (last_key_ >= 0 && (key == 'q' || key == 27)) {
      quit_ = true;
      return;
    }
    if ((last_key_ >= 0 && (key == ' ' || key == 13 || key == 0xff0d)) ||
        (joysticks_ && joysticks_->anyButtonPressed())) {
      return;
    }
  }
}

void PersonOperator::begin(const PlannedTrial& trial, const RobotDescription& robot) {
  limits_.max_steering = robot.kinematics.max_steering;
  keys_ = KeyboardControls(limits_);
  if (quit_) return;
  showInstructions(trial);
  if (quit_) return;
  std::printf("start: %s order %d %s\n", subjectName(trial.subject).c_str(), trial.order,
              conditionName(trial.condition));
  std::fflush(stdout);
}

DriveInputs PersonOperator::act(const Display& display) {
  if (display.image) cv::imshow(kStudyWindow, *display.image);
  const DriveInputs before = keys_.inputs();
  readKey(1);
  if (last_key_ >= 0 && keys_.inputs().speed != before.speed) {
    std::printf("key: speed %.2f m/s\n", keys_.inputs().speed);
    std::fflush(stdout);
  }
  if (joysticks_ && joysticks_->isOpen()) {
    joysticks_->update();
    return inputsFromAxes(protocol_.input, joysticks_->axes(), limits_);
  }
  return keys_.inputs();
}

std::optional<QuestionnaireAnswers> askQuestionnaires(const PlannedTrial& trial,
                                                      const Protocol& protocol,
                                                      Joysticks* joysticks) {
  QuestionnaireForm form(subjectName(trial.subject), conditionName(trial.condition), trial.order);
  StickMoves stick;
  std::printf("questionnaires: %s after %s\n", subjectName(trial.subject).c_str(),
              conditionName(trial.condition));
  std::fflush(stdout);
  while (!form.done()) {
    cv::imshow(kStudyWindow,
               drawQuestionnaire(form, protocol.display_width, protocol.display_height));
    const int key = cv::waitKeyEx(30);
    if (key >= 0 && ((key & 0xffff) == 'q' || (key & 0xffff) == 27)) return std::nullopt;
    if (key >= 0) {
      if (const auto input = questionnaireInputForKey(key)) form.press(*input);
    }
    if (joysticks && joysticks->isOpen()) {
      joysticks->update();
      const std::vector<double>& axes = joysticks->axes();
      if (axes.size() >= 2) {
        for (const QuestionnaireInput move : stick.update(axes[0], axes[1])) form.press(move);
      }
      if (joysticks->anyButtonPressed()) form.press(QuestionnaireInput::kConfirm);
    }
  }
  return form.answers();
}

}  // namespace spir::study
