#pragma once
// A whole study: the protocol's trials run by a person or by modelled
// operators, one session log and one trials.csv row per trial.
//
// Output folder:
//   protocol.yaml      the protocol as run (parseProtocol reads it back)
//   order.csv          subject,square_row,order,condition,repetition,practice
//   trials.csv         one row per trial (kTrialsCsvColumns; lap.h defines
//                      the measures; `operator` says "model" or "person")
//   operators.csv      modelled operators only: each subject's parameters
//   questionnaires.csv a person's NASA-TLX and SUS per condition (questionnaire.h)
//   stills/A.png ...   what each condition showed 20 s into the study's first
//                      measured trial of it (at the frames' render size)
//   logs/S1_03_C/      each trial's session log (log.h: the images that
//                      arrived, the robot's true states, the commands)
//
// Thread safety: runStudy() runs modelled trials on `threads` threads, each
// trial on one; a person's trials run one after another.

#include "study/csv_table.h"
#include "study/operator_model.h"
#include "study/protocol.h"
#include "study/questionnaire.h"
#include "study/trial.h"

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace spir::study {

/// trials.csv's columns, in order.
extern const std::vector<std::string> kTrialsCsvColumns;

/// One row of trials.csv.
struct TrialRow {
  std::string subject;
  std::string condition;  ///< "A".."D"
  int order = 0;
  int repetition = 0;
  bool practice = false;
  std::string operator_kind;  ///< "model" or "person"
  TrialOutcome outcome;
  std::string log;  ///< relative to the study folder
};

/// What readTrials() accepts: a regular file of at most 64 MiB whose numbers
/// are finite and within +-1e12 (so that sums over a study stay finite).
inline constexpr std::uintmax_t kMaxTrialsCsvBytes = 64ull << 20;
inline constexpr double kMaxTrialsCsvValue = kMaxCsvValue;  // csv_table.h
/// And at most this many conditions and subjects (the analysis holds a
/// subjects x conditions table per measure, and the report draws a figure
/// per condition): 3000 conditions made spir_stats abort at 6.6 GB, 200 000
/// subjects kept spir_report busy past 120 s.
inline constexpr std::size_t kMaxTrialsCsvConditions = 64;
inline constexpr std::size_t kMaxTrialsCsvSubjects = 10000;

/// The subjects and conditions a study's CSV file names (trials.csv,
/// questionnaires.csv), counted as its rows are read: add() refuses, with an
/// InputError at the row and keyed by the column, the row that names one
/// condition or subject beyond the bounds above.
class StudyNames {
 public:
  void add(const CsvTable& table, const std::string& subject, const std::string& condition);

 private:
  std::set<std::string> subjects_, conditions_;
};

/// Reads trials.csv by column name (extra columns ignored). Throws
/// std::runtime_error naming the file, line and column of a problem.
std::vector<TrialRow> readTrials(const std::filesystem::path& file);
void writeTrials(const std::filesystem::path& file, const std::vector<TrialRow>& rows);

struct StudyOptions {
  /// The study folder: new, or empty; an earlier study only with `force`
  /// (claimOutput: never a folder of other files).
  std::filesystem::path out;
  bool force = false;
  int threads = 2;                ///< modelled trials at once
  int model_render_width = 320;   ///< modelled operators' frames (pixels never read;
  int model_render_height = 180;  ///< sizes on screen refer to the protocol's display)
  OperatorModelParams model_means;
  double model_spread = 0.3;
  /// A person's operator for a subject (spir_study's SDL/keyboard input);
  /// required when the protocol says operators: person.
  std::function<std::unique_ptr<Operator>(int subject)> person;
  /// A person's questionnaires (questionnaire.h), asked after the subject's
  /// last measured trial of each condition unless that trial was quit;
  /// nullopt when the person quit instead of answering (the study ends).
  /// Each answer is appended to questionnaires.csv at once. Unset, or
  /// modelled operators: none are asked.
  std::function<std::optional<QuestionnaireAnswers>(const PlannedTrial&)> questionnaire;
  /// Called after each trial (from the thread that ran it, serialised).
  std::function<void(const PlannedTrial&, const TrialRow&)> on_trial;
};

/// Runs every trial of the protocol and writes the output folder; returns
/// the rows in plan order. Throws std::invalid_argument for bad options and
/// std::runtime_error for an output that cannot be written.
std::vector<TrialRow> runStudy(const Protocol& protocol, const StudyOptions& options);

/// The folder name of a trial's log ("S1_03_C").
std::string trialLogName(const PlannedTrial& trial);

}  // namespace spir::study
