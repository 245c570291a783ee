#include "person.h"

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdio>
#include <sstream>

namespace spir::study {

namespace {

// What the condition shows, in a person's words.
std::vector<std::string> whatYouSee(Condition c) {
  switch (c) {
    case Condition::kFrontCamera:
      return {"You see the robot's front camera as it arrives over the link:",
              "late (about 1.2 s), and a new picture only every 0.7 s."};
    case Condition::kExistingSpir:
      return {"You see the robot drawn into a picture its camera took earlier,",
              "at its latest known position. The picture changes when the robot",
              "is 8 m from where it was taken; the robot shrinks until then."};
    case Condition::kSpir:
      return {"You see the robot drawn into a picture its camera took earlier.",
              "The view zooms to keep the robot the same size, and guide lines",
              "show the front axle's line and the wheels' coming paths."};
    case Condition::kSpirPredict:
      return {"As in C (zoom and guide lines), but the robot is drawn where it",
              "is predicted to be now, from your commands; its last known",
              "position shows as a faint ghost."};
  }
  return {};
}

}  // namespace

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
  for (const std::string& l : whatYouSee(trial.condition)) lines.push_back(l);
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

}  // namespace spir::study
