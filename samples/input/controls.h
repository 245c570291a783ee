#pragma once
// A person's controls, as drive inputs: a joystick's axes mapped as the
// protocol says (a game controller's stick, or a steering wheel with pedals,
// which SDL presents as a joystick with axes), or keys as a fallback.
// Plain values and pure functions; not thread-safe.
//
// Axes are read as [-1, 1] (SDL's -32768..32767 scaled). A dead zone around
// rest is ignored and the rest of the travel rescaled to [0, 1].
//   steering  full left (-1) .. full right (+1) -> +max_steering .. -max_steering
//             (left positive, the bicycle-model angle; invert_steering flips)
//   stick     throttle axis forward (-1) is full speed, back (+1) full reverse
//   pedals    each pedal is released at +1 and pressed at -1; speed =
//             max_speed * throttle - max_reverse * brake (the brake pedal
//             slows, and held alone backs up)

#include "study/protocol.h"

#include <spir/engine/prediction.h>

#include <vector>

namespace spir::study {

struct ControlLimits {
  double max_speed = 1.0;     ///< m/s (the paper's robot)
  double max_reverse = 0.5;   ///< m/s
  double max_steering = 0.6;  ///< rad
};

/// An axis value with the dead zone removed, in [-1, 1].
double applyDeadzone(double value, double deadzone);

/// The inputs a joystick's axes ask for. A missing axis (number -1 or beyond
/// `axes`) reads as rest.
DriveInputs inputsFromAxes(const AxisMapping& mapping, const std::vector<double>& axes,
                           const ControlLimits& limits);

/// Keys (spir_view's layout): w / up faster, s / down slower (0.25 m/s a
/// press), a / left and d / right steer (0.1 rad a press), space stops and
/// straightens, q / Esc quits. Codes are OpenCV's waitKeyEx codes.
class KeyboardControls {
 public:
  explicit KeyboardControls(ControlLimits limits) : limits_(limits) {}
  /// Returns true when the key meant something.
  bool press(int key);
  DriveInputs inputs() const { return inputs_; }
  bool quit() const { return quit_; }
  void reset() { inputs_ = {}; }

 private:
  ControlLimits limits_;
  DriveInputs inputs_;
  bool quit_ = false;
};

}  // namespace spir::study
