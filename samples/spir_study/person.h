#pragma once
// A person at the controls of a study trial: the view in an OpenCV window,
// a joystick (game controller, wheel and pedals: joystick.h) or the keyboard,
// and an instruction screen before each trial. Runs on the main thread (the
// window's); not thread-safe.

#include "input/controls.h"
#include "input/joystick.h"
#include "study/protocol.h"
#include "study/questionnaire.h"
#include "study/trial.h"

#include <optional>

#include <string>

namespace spir::study {

class PersonOperator : public Operator {
 public:
  /// `joysticks` may be null or hold no open device: then the keys drive.
  PersonOperator(const Protocol& protocol, Joysticks* joysticks, int trials_in_session);
  /// Shows the trial's instructions and waits for space, Enter or a button
  /// (q or Esc quits the study).
  void begin(const PlannedTrial& trial, const RobotDescription& robot) override;
  DriveInputs act(const Display& display) override;
  bool wantsPixels() const override { return true; }
  bool quit() const override { return quit_ || keys_.quit(); }

 private:
  void showInstructions(const PlannedTrial& trial);
  void readKey(int wait_ms);

  Protocol protocol_;
  Joysticks* joysticks_;
  int trials_;
  ControlLimits limits_;
  KeyboardControls keys_{limits_};
  bool quit_ = false;
  int last_key_ = -1;
};

/// Asks the questionnaires after `trial` (the subject's last of its
/// condition) in the study window: keys or the controller's stick and
/// buttons (questionnaire_screen.h). nullopt when q or Esc quits the study.
std::optional<QuestionnaireAnswers> askQuestionnaires(const PlannedTrial& trial,
                                                      const Protocol& protocol,
                                                      Joysticks* joysticks);

/// The window's title.
inline constexpr const char* kStudyWindow = "spir_study";

}  // namespace spir::study
