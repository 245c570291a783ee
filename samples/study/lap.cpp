#include "study/lap.h"

#include <algorithm>
#include <cmath>

namespace spir::study {

LapMeter::LapMeter(const samples::Course& course, double body_half_width)
    : course_(course),
      distance_(course.centreLine()),
      threshold_(kRoadHalfWidth - body_half_width) {}

void LapMeter::add(const RobotState& state, double dt) {
  if (measures_.completed) return;
  const double t = toSeconds(state.stamp);
  const Eigen::Vector2d p = state.world_T_robot.translation().head<2>();
  const double arc = course_.projectedArcLength(p, arc_);
  double step = arc - arc_;  // wrapped to half a lap either way
  const double L = course_.length();
  if (step > L / 2) step -= L;
  if (step < -L / 2) step += L;
  const double before = progress_;
  progress_ += step;
  arc_ = arc;
  if (!start_ && progress_ > 0.0) {
    // Left the line between the last sample and this one.
    const double f = step > 0.0 ? std::clamp((0.0 - before) / step, 0.0, 1.0) : 1.0;
    start_ = last_t_ + f * (t - last_t_);
  }
  if (start_) {
    if (last_) measures_.path_length += (p - *last_).norm();
    const double e = distance_(p);
    measures_.position_error_sum += e;
    measures_.max_position_error = std::max(measures_.max_position_error, e);
    ++measures_.samples;
    const bool off = e > threshold_;
    if (off) measures_.off_road_time += dt;
    if (off && !off_) ++measures_.off_road_count;
    off_ = off;
    measures_.driving_time = t - *start_;
    // Back at the start, by distance along the line within a tolerance: the
    // progress is a sum of steps, and its rounding must not decide which
    // sample ends the lap.
    if (progress_ >= L - kLapEndTolerance) {
      const double f = step > 0.0 ? std::clamp((L - before) / step, 0.0, 1.0) : 1.0;
      measures_.completed = true;
      measures_.lap_time = last_t_ + f * (t - last_t_) - *start_;
      measures_.driving_time = measures_.lap_time;
    }
  }
  last_ = p;
  last_t_ = t;
}

LapMeasures LapMeter::measures() const {
  LapMeasures m = measures_;
  m.progress = std::min(progress_, course_.length());
  if (m.samples > 0) m.position_error_mean = m.position_error_sum / m.samples;
  if (m.driving_time > 0.0) {
    m.average_speed = m.completed ? course_.length() / m.lap_time : m.progress / m.driving_time;
    m.path_speed = m.path_length / m.driving_time;
  }
  return m;
}

}  // namespace spir::study
