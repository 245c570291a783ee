#pragma once
// The study's measures of one lap (docs/spec.md §10), from the robot's true states
// at the state rate (50 Hz):
//
//   lap time        from leaving the start line (progress along the centre
//                   line first above 0) to crossing it again (progress
//                   reaching the lap's length), interpolated within a tick
//   average speed   course length / lap time (the definition);
//                   path speed: the length of the robot's own path / lap time
//   position error  the distance from the robot's true position (R's origin,
//                   the rear-axle centre) to the centre line, at every state
//                   sample of the lap: their sum (the paper's) and their mean
//   off road        a sample is off the road when that distance exceeds the
//                   road's half width minus the body's half width (a wheel
//                   is on the grass); time off road and the number of
//                   excursions
//
// Progress is the arc length of the nearest centre-line point, unwrapped, so
// driving backwards undoes it and a short cut is not a lap. Not thread-safe.

#include "replay/replay.h"
#include "sim/course.h"

#include <spir/engine/pose_history.h>

#include <optional>

namespace spir::study {

/// m: a lap ends when its progress (the robot's foot on the centre line,
/// followed continuously) comes within this of the course length.
inline constexpr double kLapEndTolerance = 1e-6;
inline constexpr double kRoadHalfWidth = 2.0;  ///< m, the driving-school road (world.h)

struct LapMeasures {
  bool completed = false;
  double lap_time = 0.0;      ///< s (0 when not completed)
  double driving_time = 0.0;  ///< s from leaving the line to the lap's end or the time limit
  double progress = 0.0;      ///< m along the centre line
  double path_length = 0.0;   ///< m driven by the robot (ground plane)
  double average_speed =
      0.0;                  ///< m/s, course length / lap time (progress / time when not completed)
  double path_speed = 0.0;  ///< m/s, path length / driving time
  double position_error_sum = 0.0;   ///< m, over the samples
  double position_error_mean = 0.0;  ///< m
  double max_position_error = 0.0;   ///< m
  int samples = 0;
  double off_road_time = 0.0;  ///< s
  int off_road_count = 0;      ///< excursions
};

class LapMeter {
 public:
  /// `body_half_width`: m, the robot's half width (off-road threshold).
  LapMeter(const samples::Course& course, double body_half_width);
  /// One true state sample; samples come at a fixed period `dt`.
  void add(const RobotState& state, double dt);
  bool done() const { return measures_.completed; }
  double progress() const { return progress_; }
  /// The measures so far (final once done()).
  LapMeasures measures() const;

 private:
  const samples::Course& course_;
  samples::PolylineDistance distance_;
  double threshold_;
  double arc_ = 0.0;             // wrapped arc length of the last sample
  double progress_ = 0.0;        // unwrapped
  std::optional<double> start_;  // robot time the robot left the line
  std::optional<Eigen::Vector2d> last_;
  double last_t_ = 0.0;
  bool off_ = false;
  LapMeasures measures_;
};

}  // namespace spir::study
