#pragma once
// Guide lines for a delayed robot (docs/spec.md §6): the front-axle extensions through
// the centre of rotation, and the predicted paths of the wheels.
//
// All geometry is on the ground plane (z = 0) in the robot frame R at the
// robot's current pose: origin at the rear-axle centre (Ackermann) or at the
// centre of rotation of a skid-steer base (e.g. Husky's base_footprint), x
// forward, y left; metres and radians. Map to the world with world_T_robot.
// Curves are sampled finely enough that no chord strays more than `tolerance`
// from the true curve, with a bounded point count.
//
// All functions are pure and thread-safe.

#include "spir/engine/kinematics.h"
#include "spir/engine/pose_history.h"
#include "spir/engine/robot_description.h"

#include <Eigen/Core>

#include <cstddef>
#include <vector>

namespace spir {

enum class GuideKind {
  kAxleExtension,  ///< (a) through the wheel centre along its axle, to the centre
  kWheelPath,      ///< (b) the predicted path of a wheel's contact point
};

enum class Wheel { kFrontLeft, kFrontRight, kRearLeft, kRearRight };

struct GuideLine {
  GuideKind kind;
  Wheel wheel;
  std::vector<Eigen::Vector3d> points_R;  ///< polyline on the ground, frame R
};

struct GuideLineSettings {
  /// The path horizon: `horizon_seconds` at the current speed when > 0, else
  /// `horizon_metres`; never shorter than `min_length` (so a robot at rest
  /// still shows where its steering points).
  double horizon_metres = 6.0;
  double horizon_seconds = 0.0;
  double min_length = 1.5;
  bool rear_wheel_paths = false;      ///< also predict the rear wheels' paths
  double straight_axle_length = 3.0;  ///< m, axle lines when driving straight
  double max_axle_length = 30.0;      ///< m, an axle line stops here short of a far centre
  double axle_overhang = 0.4;         ///< m, the axle line starts this far outside the wheel
  double tolerance = 0.005;           ///< m, largest chord-to-curve deviation
  double max_segment = 0.5;           ///< m, longest segment (for clipping and distortion)
  std::size_t max_points = 256;       ///< per line, >= 2
};

struct GuideLines {
  CentreOfRotation centre;
  bool reversing = false;  ///< the paths run backwards (speed < 0)
  std::vector<GuideLine> lines;
};

/// Wheel contact points in R for a drive type: Ackermann rear wheels at x = 0,
/// front at x = wheelbase; skid-steer at x = +-wheelbase / 2; y = +-track / 2.
Eigen::Vector2d wheelPosition(const Kinematics& kinematics, Wheel wheel);

/// Throws std::invalid_argument for inconsistent settings (max_points < 2,
/// tolerances and lengths not positive, or negative minimums).
void validate(const GuideLineSettings& settings);

/// Both front-axle extensions and the front (optionally rear) wheel paths.
/// Throws std::invalid_argument for inconsistent settings.
GuideLines computeGuideLines(const Kinematics& kinematics, const RobotState& state,
                             const GuideLineSettings& settings);
/// The same into `out`, reusing its lines' storage (no allocation once sized).
void computeGuideLines(const Kinematics& kinematics, const RobotState& state,
                       const GuideLineSettings& settings, GuideLines& out);

}  // namespace spir
