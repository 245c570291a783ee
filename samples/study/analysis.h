#pragma once
// The study's analysis as the paper reports it, from trials.csv rows: per
// measure, each subject's mean over its completed, non-practice trials of
// each condition; the within-subjects ANOVA with sphericity and effect sizes,
// and the pairs compared three ways (stats.h): paired t-tests with Holm's
// correction (the default), Tukey's HSD, and Fisher's LSD (the paper's); Markdown and JSON for
// spir_stats and the report. A subject missing a condition (no completed trial of it) is left out
// of that measure's analysis, and listed.

#include "study/questionnaire.h"
#include "study/stats.h"
#include "study/study.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace spir::study {

struct MeasureAnalysis {
  std::string name;                     ///< the trials.csv column
  std::string title;                    ///< "Average speed"
  std::string unit;                     ///< "m/s"
  std::vector<std::string> conditions;  ///< letters, A..D, those present
  std::vector<std::string> subjects;    ///< included, in order
  std::vector<std::string> dropped;     ///< subjects missing a condition
  Eigen::MatrixXd data;                 ///< subjects x conditions
  std::vector<ConditionSummary> summary;
  bool analysed = false;  ///< at least 2 subjects and 2 conditions
  WithinSubjectsAnova anova;
  Lsd lsd;
  std::vector<PairedTest> paired;  ///< Holm's: the default multiple comparison
  TukeyHsd tukey;                  ///< on the pooled error, per pair of `lsd.pairs`
  Sphericity sphericity;           ///< Mauchly, GG and HF (trivial with two conditions)
  EffectSize effect;               ///< partial eta^2 with its 95 % interval, generalized eta^2
  /// Per condition, the half width of a 95 % within-subject interval
  /// (Cousineau-Morey), for error bars that suit the design.
  std::vector<double> within_half_95;
  /// Subjects a study would need for 80 % and 90 % power at 5 %, were the
  /// population's effect this study's partial eta squared (0: none found).
  int subjects_for_80 = 0;
  int subjects_for_90 = 0;
  /// The pairs (indices into `paired`) where Fisher's LSD at 5 % and the
  /// Holm-adjusted paired t-test at 5 % disagree.
  std::vector<std::size_t> disagreements;
};

/// One SUS item's answers, subjects x conditions, tested with Friedman's
/// rank test (the answers are ordinal).
struct ItemRankTest {
  std::string name;       ///< "sus_3"
  std::string statement;  ///< as the form showed it
  std::vector<std::string> conditions;
  std::vector<double> medians;  ///< per condition
  bool analysed = false;        ///< at least 2 subjects with every condition
  FriedmanTest friedman;
};

/// The questionnaires (questionnaire.h), per subject and condition: the
/// scores by the lap measures' analysis, and every SUS item by Friedman's.
/// A subject without an answer for every condition is left out, as for the
/// lap measures.
struct QuestionnaireAnalysis {
  int rows = 0;
  std::vector<MeasureAnalysis> scores;  ///< tlx_raw, tlx_weighted, sus_score
  std::vector<ItemRankTest> sus_items;  ///< sus_1 .. sus_10
};

struct StudyAnalysis {
  int trials = 0;         ///< rows read
  int practice = 0;       ///< practice rows (not analysed)
  int incomplete = 0;     ///< measured rows without a completed lap (not analysed)
  bool modelled = false;  ///< any row by a modelled operator
  std::vector<MeasureAnalysis>
      measures;  ///< average_speed, position_error_mean, position_error_sum
  /// From questionnaires.csv, when the study has one (people's studies).
  std::optional<QuestionnaireAnalysis> questionnaires;
};

/// One measure's planning figures as a sentence: the subjects a study would
/// need for 80 % and 90 % power were the effect this study's (modelled
/// operators' effects plan nothing about people; the report says so).
std::string powerSentence(const MeasureAnalysis& analysis);

StudyAnalysis analyse(const std::vector<TrialRow>& rows);
StudyAnalysis analyse(const std::vector<TrialRow>& rows,
                      const std::vector<QuestionnaireAnswers>& questionnaires);
/// A study's trials.csv rows, with `folder`'s questionnaires.csv when it has
/// one (readQuestionnaires' errors pass through).
StudyAnalysis analyseStudy(const std::vector<TrialRow>& rows, const std::filesystem::path& folder);
std::string toMarkdown(const StudyAnalysis& analysis);
nlohmann::json toJson(const StudyAnalysis& analysis);

/// The tables print numbers with spir::formatFixed (spir/util/format.h);
/// p values to 4 places or "< 0.0001"; " **" below 0.01, " *" below 0.05.
std::string formatP(double p);
const char* significanceMarks(double p);

/// The sentence every output of modelled operators carries.
extern const char* const kModelDisclaimer;
/// What a modelled study says in place of questionnaires.
extern const char* const kNoQuestionnairesForModels;

/// Where Fisher's LSD at 5 % and Holm's p at 5 % disagree on a pair (an
/// index into `paired`), the sentence that says so.
std::string disagreementSentence(const MeasureAnalysis& analysis, std::size_t pair);

}  // namespace spir::study
