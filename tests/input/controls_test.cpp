// A person's controls: axis mapping for a stick and for a wheel with pedals,
// the keyboard, and SDL's joystick path end to end through a virtual
// joystick (SDL_JoystickAttachVirtual), as a wheel set would present itself.

#include "input/controls.h"
#include "input/joystick.h"

#include <SDL.h>
#include <gtest/gtest.h>

namespace {

using namespace spir::study;
using spir::DriveInputs;

TEST(Controls, DeadzoneIsRemovedAndTheTravelRescaled) {
  EXPECT_EQ(applyDeadzone(0.05, 0.1), 0.0);
  EXPECT_EQ(applyDeadzone(-0.1, 0.1), 0.0);
  EXPECT_NEAR(applyDeadzone(0.55, 0.1), 0.5, 1e-12);
  EXPECT_NEAR(applyDeadzone(-1.0, 0.1), -1.0, 1e-12);
}

TEST(Controls, AStickSteersLeftPositiveAndPushesForwardForSpeed) {
  AxisMapping m;  // steering axis 0, throttle axis 1, stick
  m.deadzone = 0.0;
  const ControlLimits limits{1.0, 0.5, 0.6};
  DriveInputs u = inputsFromAxes(m, {-1.0, -1.0}, limits);  // full left, full forward
  EXPECT_NEAR(u.steering, 0.6, 1e-12);
  EXPECT_NEAR(u.speed, 1.0, 1e-12);
  u = inputsFromAxes(m, {0.5, 1.0}, limits);  // half right, full back
  EXPECT_NEAR(u.steering, -0.3, 1e-12);
  EXPECT_NEAR(u.speed, -0.5, 1e-12);
  m.invert_steering = true;
  EXPECT_NEAR(inputsFromAxes(m, {0.5, 0.0}, limits).steering, 0.3, 1e-12);
  // Missing axes read as rest.
  EXPECT_EQ(inputsFromAxes(m, {}, limits).speed, 0.0);
}

TEST(Controls, PedalsAddThrottleAndSubtractBrake) {
  AxisMapping m;
  m.pedals = true;
  m.throttle_axis = 1;
  m.brake_axis = 2;
  m.deadzone = 0.0;
  const ControlLimits limits{1.0, 0.5, 0.6};
  EXPECT_EQ(inputsFromAxes(m, {0.0, 1.0, 1.0}, limits).speed, 0.0);  // both released
  EXPECT_NEAR(inputsFromAxes(m, {0.0, -1.0, 1.0}, limits).speed, 1.0, 1e-12);
  EXPECT_NEAR(inputsFromAxes(m, {0.0, 0.0, 1.0}, limits).speed, 0.5, 1e-12);    // half throttle
  EXPECT_NEAR(inputsFromAxes(m, {0.0, 1.0, -1.0}, limits).speed, -0.5, 1e-12);  // brake alone
}

TEST(Controls, KeysStepSpeedAndSteeringWithinLimits) {
  KeyboardControls keys({1.0, 0.5, 0.6});
  for (int i = 0; i < 10; ++i) keys.press('w');
  EXPECT_NEAR(keys.inputs().speed, 1.0, 1e-12);
  keys.press(0xff51);  // left arrow
  EXPECT_NEAR(keys.inputs().steering, 0.1, 1e-12);
  for (int i = 0; i < 10; ++i) keys.press('d');
  EXPECT_NEAR(keys.inputs().steering, -0.6, 1e-12);
  EXPECT_FALSE(keys.press('x'));
  keys.press(' ');
  EXPECT_EQ(keys.inputs().speed, 0.0);
  EXPECT_EQ(keys.inputs().steering, 0.0);
  EXPECT_FALSE(keys.quit());
  keys.press(27);
  EXPECT_TRUE(keys.quit());
}

TEST(Controls, AVirtualWheelDrivesThroughSdl) {
  Joysticks joysticks;
  const int index = SDL_JoystickAttachVirtual(SDL_JOYSTICK_TYPE_WHEEL, 3, 2, 0);
  ASSERT_GE(index, 0) << SDL_GetError();
  ASSERT_TRUE(joysticks.open(index));
  EXPECT_EQ(joysticks.opened().axes, 3);
  SDL_Joystick* wheel = SDL_JoystickFromInstanceID(SDL_JoystickGetDeviceInstanceID(index));
  ASSERT_NE(wheel, nullptr);
  // Wheel a quarter right, throttle pressed fully, brake released.
  SDL_JoystickSetVirtualAxis(wheel, 0, 8192);
  SDL_JoystickSetVirtualAxis(wheel, 1, -32768);
  SDL_JoystickSetVirtualAxis(wheel, 2, 32767);
  SDL_JoystickSetVirtualButton(wheel, 1, 1);
  joysticks.update();
  ASSERT_EQ(joysticks.axes().size(), 3u);
  EXPECT_NEAR(joysticks.axes()[0], 0.25, 1e-4);
  EXPECT_TRUE(joysticks.anyButtonPressed());
  AxisMapping m;
  m.pedals = true;
  m.throttle_axis = 1;
  m.brake_axis = 2;
  m.deadzone = 0.0;
  const DriveInputs u = inputsFromAxes(m, joysticks.axes(), {1.0, 0.5, 0.6});
  EXPECT_NEAR(u.steering, -0.15, 1e-4);
  EXPECT_NEAR(u.speed, 1.0, 1e-4);
  joysticks.update();
  EXPECT_FALSE(joysticks.anyButtonPressed()) << "a held button counts once";
  const auto devices = joysticks.list();
  ASSERT_FALSE(devices.empty());
  SDL_JoystickDetachVirtual(index);
}

}  // namespace
