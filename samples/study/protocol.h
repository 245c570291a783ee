#pragma once
// A study protocol (docs/study.md): who drives, under which conditions, how
// often and in which order, over which links. Read from YAML, every key
// checked; plain values, thread-safe to share once read.
//
// Conditions are the paper's three and prediction:
//   A  front camera: the delayed live image of the onboard camera (link "front")
//   B  existing SPIR: distance-threshold backgrounds, no zoom, no lines
//   C  SPIR with zoom and guide lines (the paper's proposal)
//   D  C with the pose predicted from the operator's commands, the received
//      pose as a ghost
//
// Order (docs/spec.md §10): a balanced Latin square over the conditions (Williams
// design): row r is (c0 + r, c1 + r, ...) mod k with c = 0, 1, k-1, 2, k-2,
// ...; with an odd k the mirrored rows follow, making 2k rows. Subject i
// takes row i mod rows, and runs that row `trials_per_condition` times over;
// its `practice_laps` come first, in the same order, and are not analysed.

#include "replay/conditions.h"

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace spir::study {

/// The study's conditions are the samples' one vocabulary (replay/conditions.h):
/// A to D, by letter in protocols and trials.csv.
using samples::Condition;
using samples::conditionName;
using samples::describe;

/// How a joystick (a game controller, a wheel and pedals) drives: SDL axis
/// numbers, -1 for none. Axis values are read as [-1, 1].
struct AxisMapping {
  int steering_axis = 0;  ///< full left (-1) .. full right (+1)
  int throttle_axis = 1;  ///< a stick: forward (-1) is full speed
  int brake_axis = -1;    ///< a pedal that slows and reverses
  bool pedals = false;    ///< throttle/brake are pedals: released +1 (wheel sets) .. pressed -1
  bool invert_steering = false;
  double deadzone = 0.08;  ///< share of the axis ignored around rest
};

struct Protocol {
  std::string name = "study";
  std::uint64_t seed = 1;
  std::string operators = "model";  ///< "model" (modelled operators) or "person"
  int subjects = 8;
  std::vector<Condition> conditions{Condition::kFrontCamera, Condition::kExistingSpir,
                                    Condition::kSpir, Condition::kSpirPredict};
  int trials_per_condition = 1;
  int practice_laps = 0;
  double time_limit = 900.0;               ///< s of robot time per lap
  std::string front_link = "paper-front";  ///< link preset of condition A
  std::string spir_link = "paper-spir";    ///< link preset of B, C and D
  int display_width = 1280;                ///< the screen a person sees; modelled operators
  int display_height = 720;                ///< read pixel sizes as if on it
  double display_rate = 30.0;              ///< Hz
  bool log_images = true;                  ///< write the received images into each trial's log
  AxisMapping input;
};

inline constexpr int kMaxSubjects = 1000;
inline constexpr int kMaxTrialsPerCondition = 100;
inline constexpr double kMaxTimeLimit = 7200.0;

/// The study's budget, checked before a trial is planned: at most this many
/// trials in all, at most this much robot time were every lap to run to
/// its time_limit (a modelled lap of the course takes about 270 s), and for
/// a person, a session of at most this long.
inline constexpr long long kMaxStudyTrials = 20000;
inline constexpr double kMaxStudyRobotSeconds = 1000.0 * 3600.0;
inline constexpr double kMaxPersonSessionSeconds = 4.0 * 3600.0;

/// subjects x (practice_laps + conditions x trials_per_condition).
long long plannedTrialCount(const Protocol& protocol);
/// Empty when the protocol is within the study's budget (with its own
/// `operators`); else the refusal, naming the keys to lower and the figures.
std::string studyBudgetRefusal(const Protocol& protocol);
/// The workload in one line, for before the study starts: the trials, and
/// the robot time at most (each lap run to time_limit), in all and for one
/// subject's session.
std::string describeWorkload(const Protocol& protocol);

/// Throws std::invalid_argument naming the key (and "line N" of the text)
/// for a syntax error, an unknown key, a value out of range or a study
/// beyond its budget (studyBudgetRefusal).
Protocol parseProtocol(const std::string& yaml_text);
/// A protocol file (a regular file of at most 1 MiB). Throws InputError
/// naming the file, with parseProtocol's reason when its text is refused.
Protocol loadProtocol(const std::filesystem::path& file);
/// The protocol as YAML that parseProtocol reads back to the same values.
std::string toYaml(const Protocol& protocol);

/// The balanced Latin square's rows for k conditions (indices 0..k-1).
std::vector<std::vector<int>> balancedLatinSquare(int k);

struct PlannedTrial {
  int subject = 0;  ///< 0-based; named "S1", "S2", ...
  int order = 0;    ///< 1-based place in the subject's session
  Condition condition = Condition::kSpir;
  int repetition = 0;  ///< 1-based among the subject's trials of this condition; 0: practice
  bool practice = false;
  int square_row = 0;
  std::uint64_t seed = 0;  ///< of this trial's link, plant and operator noise
};

/// Every trial of the study, subject by subject in session order.
std::vector<PlannedTrial> planStudy(const Protocol& protocol);
std::string subjectName(int subject);

}  // namespace spir::study
