#include "study/operator_model.h"

#include <spir/engine/guide_lines.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spir::study {

OperatorModelParams sampleSubject(const OperatorModelParams& m, double spread, std::uint64_t seed,
                                  int subject) {
  if (!(spread >= 0.0 && spread <= 0.9)) {
    throw std::invalid_argument("operator model: spread outside [0, 0.9]");
  }
  std::mt19937_64 rng(seed * 7919ull + static_cast<std::uint64_t>(subject) + 1);
  const auto factor = [&] {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;  // [0, 1)
    return 1.0 + spread * (2.0 * u - 1.0);
  };
  OperatorModelParams p = m;
  p.reaction_delay *= factor();
  p.pixel_noise *= factor();
  p.base_noise *= factor();
  p.front_noise *= factor();
  p.front_heading_noise *= factor();
  p.noise_time *= factor();
  p.lookahead *= factor();
  p.lag_compensation = std::clamp(p.lag_compensation * factor(), 0.0, 1.0);
  p.lag_uncertainty *= factor();
  p.tolerance *= factor();
  p.blind_speed *= factor();
  p.switch_penalty *= factor();
  return p;
}

ModelledOperator::ModelledOperator(const samples::Course& course, OperatorModelParams params,
                                   std::uint64_t seed)
    : course_(course), params_(params), seed_(seed), rng_(seed) {}

void ModelledOperator::begin(const PlannedTrial& trial, const RobotDescription& robot) {
  robot_ = robot;
  rng_.seed(seed_ ^ (trial.seed * 0x9E3779B97F4A7C15ull));
  percepts_.clear();
  sent_.clear();
  current_ = {};
  noise_x_ = noise_y_ = noise_heading_ = 0.0;
  last_seen_.reset();
  last_record_.reset();
  last_metres_per_pixel_ = 0.0;
  switch_shock_ = 0.0;
  last_t_ = 0.0;
  arc_hint_ = 0.0;
}

double ModelledOperator::gaussMarkov(double& state, double sigma, double dt) {
  const double a = std::exp(-dt / params_.noise_time);
  std::normal_distribution<double> normal;
  state = a * state + std::sqrt(1.0 - a * a) * normal(rng_);
  return sigma * state;
}

// Its own commands, sent at [t0, t1], on the engine's arcs of the bicycle model.
Pose3 ModelledOperator::deadReckon(Pose3 pose, double t0, double t1) const {
  constexpr int kSteps = 10;
  const double h = (t1 - t0) / kSteps;
  for (int i = 0; i < kSteps && h > 0.0; ++i) {
    const double at = t0 + (i + 0.5) * h;
    DriveInputs u;
    for (const auto& [when, inputs] : sent_) {
      if (when <= at) u = inputs;
    }
    pose = advanceArc(pose, u.speed * h, turnRate(robot_.kinematics, u) * h);
  }
  return pose;
}

ModelledOperator::Percept ModelledOperator::perceive(const Display& d) {
  Percept p;
  p.t = d.t;
  const double dt = std::max(1e-3, d.t - last_t_);
  last_t_ = d.t;
  Pose3 shown;
  double lag = 0.0, sigma_position = 0.0, sigma_heading = 0.0;
  if (d.condition == Condition::kFrontCamera) {
    if (!d.front_stamp || d.stale) return p;
    shown = d.front_world_T_robot;
    lag = d.t - toSeconds(*d.front_stamp);
    sigma_position = params_.front_noise;
    sigma_heading = params_.front_heading_noise;
  } else {
    if (!d.info || !d.info->has_background || d.stale) return p;
    if (d.info->robot_pixels == 0 || !d.metres_per_pixel) {  // a picture without the robot
      p.kind = Percept::kBlind;
      return p;
    }
    shown = d.info->world_T_robot;
    lag = std::max(0.0, d.t - toSeconds(d.info->pose_stamp) - d.info->horizon.count());
    const double mpp = *d.metres_per_pixel;
    noticeSwitch(d.info->record_id, mpp, dt);
    const double body = robot_.body.max().x() - robot_.body.min().x();
    // An angle read off the guide lines (the views' 6 m) is read better than
    // off the body.
    const double baseline = d.guide_lines ? GuideLineSettings{}.horizon_metres : body;
    sigma_position = params_.base_noise + params_.pixel_noise * mpp;
    sigma_heading = std::sqrt(2.0) * params_.pixel_noise * mpp / baseline;
  }
  const PlanarPose planar = toPlanar(shown);
  const double span = params_.lag_compensation * lag;  // the share of the lag it extrapolates
  const Pose3 guess =
      deadReckon(planarPose(planar.x + gaussMarkov(noise_x_, sigma_position, dt),
                            planar.y + gaussMarkov(noise_y_, sigma_position, dt),
                            planar.yaw + gaussMarkov(noise_heading_, sigma_heading, dt)),
                 d.t - lag, d.t - lag + span);
  p.pose = toPlanar(guess);
  const double v = std::abs(current_.speed);
  const double drift = params_.lag_uncertainty * (lag - span + 0.5 * span) * v;
  p.uncertainty =
      std::sqrt(sigma_position * sigma_position + std::pow(params_.lookahead * sigma_heading, 2) +
                drift * drift + switch_shock_ * switch_shock_);
  p.kind = Percept::kSeen;
  return p;
}

// A new background that redraws the robot at another size disorients: the
// shock adds switch_penalty per e-fold of size change, and fades with the
// noise's correlation time.
void ModelledOperator::noticeSwitch(RecordId record, double metres_per_pixel, double dt) {
  switch_shock_ *= std::exp(-dt / params_.noise_time);
  if (last_record_ && *last_record_ != record && last_metres_per_pixel_ > 0.0) {
    switch_shock_ +=
        params_.switch_penalty * std::abs(std::log(metres_per_pixel / last_metres_per_pixel_));
  }
  last_record_ = record;
  last_metres_per_pixel_ = metres_per_pixel;
}

double ModelledOperator::speedFor(double uncertainty) const {
  const double ratio = uncertainty / params_.tolerance;
  return params_.max_speed / (1.0 + ratio * ratio);
}

double ModelledOperator::steerFor(const PlanarPose& pose) {
  arc_hint_ = course_.nearestArcLength({pose.x, pose.y}, arc_hint_);
  const Eigen::Vector2d target =
      course_.poseAt(arc_hint_ + params_.lookahead).translation().head<2>();
  return samples::purePursuitSteering(pose, target, params_.lookahead, robot_.kinematics);
}

DriveInputs ModelledOperator::decide(const Percept& p) {
  switch (p.kind) {
    case Percept::kNothing:
      return {0.0, current_.steering};
    case Percept::kSeen:
      last_seen_ = p;
      return {speedFor(p.uncertainty), steerFor(p.pose)};
    case Percept::kBlind:
      break;
  }
  // Out of view: where it last saw the robot, moved on by its own commands
  // since, less certain with every metre; it keeps the robot moving (at no
  // less than blind_speed) to bring it back into view.
  if (!last_seen_) return {params_.blind_speed, 0.0};
  const PlanarPose guess =
      toPlanar(deadReckon(planarPose(last_seen_->pose.x, last_seen_->pose.y, last_seen_->pose.yaw),
                          last_seen_->t, p.t));
  const double blind_metres =
      std::hypot(guess.x - last_seen_->pose.x, guess.y - last_seen_->pose.y);
  const double u = last_seen_->uncertainty + params_.blind_drift * blind_metres;
  return {std::max(params_.blind_speed, speedFor(u)), steerFor(guess)};
}

DriveInputs ModelledOperator::act(const Display& display) {
  percepts_.push_back(perceive(display));
  // The newest percept at least a reaction time old is what it acts on.
  const double horizon = display.t - params_.reaction_delay;
  std::optional<Percept> acted;
  while (!percepts_.empty() && percepts_.front().t <= horizon) {
    acted = percepts_.front();
    percepts_.pop_front();
  }
  if (acted) {
    current_ = decide(*acted);
    sent_.emplace_back(display.t, current_);
  }
  while (sent_.size() > 2 && sent_[1].first < display.t - 10.0) sent_.pop_front();
  return current_;
}

}  // namespace spir::study
