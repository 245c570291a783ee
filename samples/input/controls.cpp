#include "input/controls.h"

#include <algorithm>
#include <cmath>

namespace spir::study {

namespace {

// HighGUI's waitKeyEx codes for the arrow keys (GTK and X11 keysyms).
constexpr int kLeft = 0xff51, kUp = 0xff52, kRight = 0xff53, kDown = 0xff54, kEscape = 27;

double axis(const std::vector<double>& axes, int number, double deadzone) {
  if (number < 0 || number >= static_cast<int>(axes.size())) return 0.0;
  return applyDeadzone(std::clamp(axes[number], -1.0, 1.0), deadzone);
}

// A pedal's travel: released (+1) 0 .. pressed (-1) 1, dead zone at rest.
double pedal(const std::vector<double>& axes, int number, double deadzone) {
  if (number < 0 || number >= static_cast<int>(axes.size())) return 0.0;
  const double travel = (1.0 - std::clamp(axes[number], -1.0, 1.0)) / 2.0;
  return travel <= deadzone ? 0.0 : (travel - deadzone) / (1.0 - deadzone);
}

}  // namespace

double applyDeadzone(double value, double deadzone) {
  const double magnitude = std::abs(value);
  if (magnitude <= deadzone) return 0.0;
  return std::copysign((magnitude - deadzone) / (1.0 - deadzone), value);
}

DriveInputs inputsFromAxes(const AxisMapping& m, const std::vector<double>& axes,
                           const ControlLimits& limits) {
  DriveInputs u;
  const double wheel = axis(axes, m.steering_axis, m.deadzone);
  u.steering = (m.invert_steering ? wheel : -wheel) * limits.max_steering;
  if (m.pedals) {
    u.speed = limits.max_speed * pedal(axes, m.throttle_axis, m.deadzone) -
              limits.max_reverse * pedal(axes, m.brake_axis, m.deadzone);
  } else {
    const double stick = axis(axes, m.throttle_axis, m.deadzone);
    u.speed = stick <= 0.0 ? -stick * limits.max_speed : -stick * limits.max_reverse;
  }
  return u;
}

bool KeyboardControls::press(int key) {
  const double step_speed = 0.25, step_steering = 0.1;
  switch (key) {
    case 'w':
    case kUp:
      inputs_.speed = std::min(limits_.max_speed, inputs_.speed + step_speed);
      return true;
    case 's':
    case kDown:
      inputs_.speed = std::max(-limits_.max_reverse, inputs_.speed - step_speed);
      return true;
    case 'a':
    case kLeft:
      inputs_.steering = std::min(limits_.max_steering, inputs_.steering + step_steering);
      return true;
    case 'd':
    case kRight:
      inputs_.steering = std::max(-limits_.max_steering, inputs_.steering - step_steering);
      return true;
    case ' ':
      inputs_ = {};
      return true;
    case 'q':
    case kEscape:
      quit_ = true;
      return true;
    default:
      return false;
  }
}

}  // namespace spir::study
