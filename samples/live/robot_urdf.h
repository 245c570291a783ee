#pragma once
// spir_robot's /robot_description: a URDF of the robot it simulates, as
// robot_state_publisher would publish a real robot's. Each part of the
// drawn model becomes a link with a primitive visual of the part's size:
// a cylinder (axis along y) for a wheel, a box for anything else, in the
// part's first material colour. Front wheels of an Ackermann robot hang
// from revolute joints about z (steering knuckles), so that a reader tells
// the drive type from the joints; the others are fixed or continuous.
// Frame: the root link `base_link` is R (docs/spec.md §2). Pure function;
// thread-safe.
#include <spir/engine/robot_description.h>
#include <spir/raster/robot_model.h>

#include <string>

namespace spir::live {

std::string urdfFor(const RobotModel& model, DriveType drive);

}  // namespace spir::live
