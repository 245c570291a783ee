#pragma once
// Joysticks through SDL2 (Debian's libsdl2): game controllers, joysticks and
// steering wheels with pedals, all read as a joystick's raw axes and buttons,
// which the protocol's AxisMapping turns into drive inputs (controls.h).
// SDL is started for its joystick subsystem only (no SDL window: the view is
// OpenCV's). Not thread-safe: use from one thread.

#include <memory>
#include <string>
#include <vector>

namespace spir::study {

struct JoystickInfo {
  int index = 0;
  std::string name;
  int axes = 0;
  int buttons = 0;
};

class Joysticks {
 public:
  /// Starts SDL's joystick subsystem; throws std::runtime_error when SDL
  /// cannot (the message is SDL's).
  Joysticks();
  ~Joysticks();
  Joysticks(const Joysticks&) = delete;
  Joysticks& operator=(const Joysticks&) = delete;

  /// The devices attached now.
  std::vector<JoystickInfo> list() const;
  /// Opens device `index` (closing any other); false when it cannot.
  bool open(int index);
  bool isOpen() const;
  const JoystickInfo& opened() const { return opened_; }
  /// Reads the device's state: axes as [-1, 1], buttons pressed.
  void update();
  const std::vector<double>& axes() const { return axes_; }
  /// True when any button went down since the last update.
  bool anyButtonPressed() const { return pressed_; }

 private:
  struct Device;
  std::unique_ptr<Device> device_;
  JoystickInfo opened_;
  std::vector<double> axes_;
  std::vector<bool> buttons_;
  bool pressed_ = false;
};

}  // namespace spir::study
