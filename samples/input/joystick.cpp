#include "input/joystick.h"

#include <SDL.h>

#include <algorithm>
#include <stdexcept>

namespace spir::study {

struct Joysticks::Device {
  SDL_Joystick* joystick = nullptr;
  ~Device() {
    if (joystick) SDL_JoystickClose(joystick);
  }
};

Joysticks::Joysticks() {
  // Joysticks are read in the background too (a window need not have focus).
  SDL_SetHint(SDL_HINT_JOYSTICK_ALLOW_BACKGROUND_EVENTS, "1");
  if (SDL_InitSubSystem(SDL_INIT_JOYSTICK) != 0) {
    throw std::runtime_error(std::string("SDL joystick subsystem: ") + SDL_GetError());
  }
}

Joysticks::~Joysticks() {
  device_.reset();
  SDL_QuitSubSystem(SDL_INIT_JOYSTICK);
}

std::vector<JoystickInfo> Joysticks::list() const {
  SDL_JoystickUpdate();
  std::vector<JoystickInfo> out;
  for (int i = 0; i < SDL_NumJoysticks(); ++i) {
    JoystickInfo info;
    info.index = i;
    const char* name = SDL_JoystickNameForIndex(i);
    info.name = name ? name : "(unnamed)";
    if (SDL_Joystick* j = SDL_JoystickOpen(i)) {
      info.axes = SDL_JoystickNumAxes(j);
      info.buttons = SDL_JoystickNumButtons(j);
      SDL_JoystickClose(j);
    }
    out.push_back(info);
  }
  return out;
}

bool Joysticks::open(int index) {
  device_.reset();
  SDL_Joystick* j = SDL_JoystickOpen(index);
  if (!j) return false;
  device_ = std::make_unique<Device>();
  device_->joystick = j;
  opened_.index = index;
  const char* name = SDL_JoystickName(j);
  opened_.name = name ? name : "(unnamed)";
  opened_.axes = SDL_JoystickNumAxes(j);
  opened_.buttons = SDL_JoystickNumButtons(j);
  axes_.assign(static_cast<std::size_t>(std::max(0, opened_.axes)), 0.0);
  buttons_.assign(static_cast<std::size_t>(std::max(0, opened_.buttons)), false);
  update();
  pressed_ = false;  // buttons held when opened do not count
  return true;
}

bool Joysticks::isOpen() const {
  return device_ != nullptr;
}

void Joysticks::update() {
  pressed_ = false;
  if (!device_) return;
  SDL_JoystickUpdate();
  for (std::size_t i = 0; i < axes_.size(); ++i) {
    const Sint16 raw = SDL_JoystickGetAxis(device_->joystick, static_cast<int>(i));
    axes_[i] = raw < 0 ? raw / 32768.0 : raw / 32767.0;
  }
  for (std::size_t i = 0; i < buttons_.size(); ++i) {
    const bool down = SDL_JoystickGetButton(device_->joystick, static_cast<int>(i)) != 0;
    pressed_ = pressed_ || (down && !buttons_[i]);
    buttons_[i] = down;
  }
}

}  // namespace spir::study
