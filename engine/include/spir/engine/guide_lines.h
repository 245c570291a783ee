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
  /// The start of a wheel path the robot drives before a command sent now
  /// can reach it: |speed| x committed_seconds metres of R's origin travel.
  kCommitted,
  /// A mark across a wheel path where the wheel will be after each
  /// mark_every seconds of travel at the current speed (or metres).
  kMark,
};

/// How the wheel paths are marked.
enum class MarkSpacing {
  kNone,
  kSeconds,  ///< every mark_every s at the current speed (none at rest)
  kMetres,   ///< every mark_every m of R's origin travel
};

enum class Wheel { kFrontLeft, kFrontRight, kRearLeft, kRearRight };

struct GuideLine {
  GuideKind kind;
  Wheel wheel;
  std::vector<Eigen::Vector3d> points_R;  ///< polyline on the ground, frame R
  /// m R's origin travels along its path to this line's end (kCommitted) or
  /// to this mark (kMark, whose centre is where the wheel then is); 0 else.
  double travel = 0.0;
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
  MarkSpacing marks = MarkSpacing::kSeconds;
  double mark_every = 1.0;     ///< s or m between marks, > 0
  double mark_length = 0.3;    ///< m, a mark's length across its path, > 0
  std::size_t max_marks = 32;  ///< per path; marks stop at the horizon or here
  /// s, the command delay (the engine sets its EngineSettings::uplink_delay
  /// here): what the robot drives before a command sent now arrives is drawn
  /// as kCommitted; 0: none.
  double committed_seconds = 0.0;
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

/// Both front-axle extensions and the front (optionally rear) wheel paths;
/// then, per path, its kCommitted start (when committed_seconds x |speed| >
/// 0) and its kMarks. Lines come in that order: axles, paths, committed,
/// marks. The robot is taken to hold its speed and steering (or yaw rate):
/// a wheel after travel s is its rest position turned about the centre of
/// rotation by the angle R's origin turns over s.
/// Throws std::invalid_argument for inconsistent settings.
GuideLines computeGuideLines(const Kinematics& kinematics, const RobotState& state,
                             const GuideLineSettings& settings);
/// The same into `out`, reusing its lines' storage (no allocation once sized).
void computeGuideLines(const Kinematics& kinematics, const RobotState& state,
                       const GuideLineSettings& settings, GuideLines& out);

}  // namespace spir
