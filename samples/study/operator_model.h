#pragma once
// A modelled operator: a model of a person driving through the display, for
// testing the study harness and comparing displays under stated
// assumptions. It is not evidence about people.
//
// It sees only what the display gives (trial.h Display):
//   B, C, D  the robot where it is drawn (FrameInfo::world_T_robot: the
//            received pose, or in D the predicted one), the metres per pixel
//            at that place on the screen, whether guide lines are shown, and
//            the pose's age as the HUD shows it;
//   A        the front image's own capture pose and its age (the road is read
//            from the picture, so no robot is measured on the screen).
// Each display frame it forms a percept:
//   position   the drawn position plus noise of sigma
//                base_noise + pixel_noise * metres_per_pixel   (B, C, D)
//                front_noise                                    (A)
//   heading    the drawn heading plus noise of sigma
//                sqrt(2) * pixel_noise * metres_per_pixel / baseline
//              where the baseline is the body's length, or the guide lines'
//              6 m horizon when they are shown (an angle read off a longer
//              segment is read better); front_heading_noise in A
//   lag        the age of what is shown (display time minus the pose stamp,
//              less the prediction horizon in D); it extrapolates a share
//              `lag_compensation` of it with its own recent commands.
// The noise is Gauss-Markov with correlation time noise_time (a misreading
// persists), seeded. It acts on the percept it formed reaction_delay ago:
//   steering  pure pursuit on the course's centre line as perceived:
//             delta = atan(2 L sin(alpha) / lookahead), clamped
//   speed     from its own uncertainty about where the robot is now,
//               u^2 = sigma_pos^2 + (lookahead * sigma_heading)^2
//                     + (lag_uncertainty * (lag - compensated / 2) * v)^2
//                     + shock^2
//             where the shock is the paper's explanation of B's lower speed
//             built in as an assumption: a new background that redraws the
//             robot at another size disorients, adding switch_penalty per
//             e-fold of size change, fading with noise_time
//             v = max_speed / (1 + (u / tolerance)^2); it stops while the
//             view is STALE or shows nothing.
//   out of view  when a background shows but no robot is drawn in it (at the
//             start the robot stands where the images were taken, behind
//             their camera; B's newest background after a switch often has
//             the robot below its picture), it steers from where it last saw
//             the robot moved on by its own commands since, its uncertainty
//             growing by blind_drift a metre, at no less than blind_speed
//             (to bring the robot back into view).
// Parameters are drawn per subject from the population below (seeded by the
// study seed and the subject); docs/study.md lists them.

#include "sim/course.h"
#include "study/trial.h"

#include <cstdint>
#include <deque>
#include <optional>
#include <random>

namespace spir::study {

struct OperatorModelParams {
  double reaction_delay = 0.45;       ///< s
  double pixel_noise = 3.0;           ///< px (on the protocol's display), reading the robot
  double base_noise = 0.05;           ///< m
  double front_noise = 0.25;          ///< m, reading the lateral place from a front image
  double front_heading_noise = 0.06;  ///< rad
  double noise_time = 1.5;            ///< s, correlation time of the misreading
  double lookahead = 3.5;             ///< m, pure pursuit
  double lag_compensation = 0.5;      ///< [0, 1], share of the shown age it extrapolates
  double lag_uncertainty = 0.3;  ///< share of the distance driven during the lag it is unsure of
  double tolerance = 0.3;        ///< m, the uncertainty at which it halves its speed
  double max_speed = 1.0;        ///< m/s, the robot's top speed
  double blind_speed = 0.5;      ///< m/s, the least it drives while the robot is out of view
  double blind_drift = 0.1;      ///< m of uncertainty per metre driven out of view
  double switch_penalty = 0.3;   ///< m of uncertainty per e-fold jump of the drawn size
};

/// The population's means and spreads: subject i's parameters are the means
/// scaled by independent uniform factors in [1 - spread, 1 + spread]
/// (lag_compensation clamped to [0, 1]), from a generator seeded with
/// (seed, i). Throws std::invalid_argument for spread outside [0, 0.9].
OperatorModelParams sampleSubject(const OperatorModelParams& means, double spread,
                                  std::uint64_t seed, int subject);

class ModelledOperator : public Operator {
 public:
  ModelledOperator(const samples::Course& course, OperatorModelParams params, std::uint64_t seed);
  void begin(const PlannedTrial& trial, const RobotDescription& robot) override;
  DriveInputs act(const Display& display) override;
  bool wantsPixels() const override { return false; }

  const OperatorModelParams& params() const { return params_; }

 private:
  struct Percept {
    enum Kind { kNothing, kBlind, kSeen };
    double t = 0.0;
    Kind kind = kNothing;      // nothing shown; a picture without the robot; the robot
    PlanarPose pose;           // as perceived (kSeen)
    double uncertainty = 0.0;  // m, u above
  };
  Percept perceive(const Display& display);
  DriveInputs decide(const Percept& p);
  Pose3 deadReckon(Pose3 pose, double t0, double t1) const;
  double speedFor(double uncertainty) const;
  double steerFor(const PlanarPose& pose);
  double gaussMarkov(double& state, double sigma, double dt);
  void noticeSwitch(RecordId record, double metres_per_pixel, double dt);

  const samples::Course& course_;
  OperatorModelParams params_;
  std::uint64_t seed_;
  std::mt19937_64 rng_;
  RobotDescription robot_;
  std::deque<Percept> percepts_;
  std::optional<Percept> last_seen_;
  std::optional<RecordId> last_record_;
  double last_metres_per_pixel_ = 0.0;
  double switch_shock_ = 0.0;                        // m
  std::deque<std::pair<double, DriveInputs>> sent_;  // its own recent commands
  DriveInputs current_;
  double noise_x_ = 0.0, noise_y_ = 0.0, noise_heading_ = 0.0;  // unit Gauss-Markov states
  double last_t_ = 0.0;
  double arc_hint_ = 0.0;
};

}  // namespace spir::study
