// The robot description parser (config.h layout, the dynamics block
// included). Properties: a refusal is a std::runtime_error or
// std::invalid_argument, and a description it accepts writes out as YAML
// that parses back to the same values (to 1e-12, as config.h promises).
#include "fuzz_support.h"

#include <spir/engine/config.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir;
  const std::string text = fuzz::asText({data, size});
  // camera_info files named by the input are read relative to this folder;
  // it is empty, so they are missing (or absolute paths, read as any would be).
  const std::filesystem::path base = fuzz::scratchDir();
  std::optional<RobotDescription> robot;
  try {
    robot = parseRobotDescription(text, "fuzz", base);
  } catch (const std::runtime_error&) {
    return 0;
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string yaml = toRobotDescriptionYaml(*robot);
  RobotDescription again;
  try {
    again = parseRobotDescription(yaml, "round trip", base);
  } catch (const std::exception& error) {
    fuzz::fail(std::string("an accepted description does not read back: ") + error.what() + "\n" +
               yaml);
  }
  // 15 significant digits, and roll-pitch-yaw to a rotation and back: the
  // values agree to 1e-12 relative (config.h), not bit for bit.
  const auto near = [](double a, double b) {
    return std::abs(a - b) <= 1e-12 * std::max({1.0, std::abs(a), std::abs(b)});
  };
  const auto allNear = [&](const auto& a, const auto& b) {
    for (Eigen::Index i = 0; i < a.size(); ++i) {
      if (!near(a.data()[i], b.data()[i])) return false;
    }
    return true;
  };
  const Kinematics& k = robot->kinematics;
  const Kinematics& k2 = again.kinematics;
  const Dynamics& d = robot->dynamics;
  const Dynamics& d2 = again.dynamics;
  const bool same = again.name == robot->name && allNear(again.body.min(), robot->body.min()) &&
                    allNear(again.body.max(), robot->body.max()) && k2.type == k.type &&
                    near(k2.wheelbase, k.wheelbase) && near(k2.track, k.track) &&
                    (k.type != DriveType::kAckermann || near(k2.max_steering, k.max_steering)) &&
                    near(again.wheel_radius, robot->wheel_radius) &&
                    near(d2.speed_time_constant, d.speed_time_constant) &&
                    near(d2.max_acceleration, d.max_acceleration) &&
                    near(d2.max_steering_rate, d.max_steering_rate) &&
                    near(d2.control_period, d.control_period) &&
                    allNear(again.robot_T_camera.matrix(), robot->robot_T_camera.matrix()) &&
                    again.mesh == robot->mesh && again.urdf == robot->urdf;
  if (!same) fuzz::fail("robot description round trip changed a value\n" + yaml);
  return 0;
}
