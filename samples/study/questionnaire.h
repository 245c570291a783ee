#pragma once
// The questionnaires a person answers after each condition (docs/study.md):
// NASA-TLX (six subscales rated 0 to 100 in steps of 5, and the fifteen
// pairwise comparisons that weight them) and the System Usability Scale
// (ten items, 1 "strongly disagree" to 5 "strongly agree"). Modelled
// operators answer none.
//
//   raw TLX       the mean of the six ratings
//   weighted TLX  sum(weight_i * rating_i) / 15, weight_i the number of the
//                 fifteen comparisons in which subscale i was chosen
//   SUS score     2.5 * (sum over odd items of (x - 1) + sum over even items
//                 of (5 - x)), 0 to 100
//
// questionnaires.csv has one row per subject and condition
// (kQuestionnaireColumns). QuestionnaireForm is the study window's form as
// a state machine: keys and controller input go in as QuestionnaireInput,
// the answers come out; drawing it is the window's (spir_study). Plain
// values; a form is used from one thread.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace spir::study {

inline constexpr int kTlxScales = 6;
inline constexpr int kTlxPairs = 15;
inline constexpr int kSusItems = 10;

/// The subscales' names as columns ("mental") and as the form shows them.
extern const std::array<const char*, kTlxScales> kTlxScaleNames;
extern const std::array<const char*, kTlxScales> kTlxScaleTitles;
/// The SUS statements, in order (odd items positive, even negative).
extern const std::array<const char*, kSusItems> kSusStatements;
/// The fifteen pairs (i < j) of subscales, in the order the form asks them.
std::array<std::pair<int, int>, kTlxPairs> tlxPairs();

struct QuestionnaireAnswers {
  std::string subject;
  std::string condition;
  int after_order = 0;                ///< the trial (order.csv's order) after which it was answered
  std::array<int, kTlxScales> tlx{};  ///< ratings 0..100, multiples of 5
  std::array<int, kTlxScales> weights{};  ///< times chosen, 0..5, summing to 15
  std::array<int, kSusItems> sus{};       ///< 1..5
};

double rawTlx(const QuestionnaireAnswers& a);
double weightedTlx(const QuestionnaireAnswers& a);
double susScore(const QuestionnaireAnswers& a);

/// Empty when the answers lie in their ranges; else what is wrong, naming
/// the field ("tlx_effort must be a multiple of 5 in [0, 100], got 52").
std::string answersProblem(const QuestionnaireAnswers& a);

/// questionnaires.csv's columns, in order: subject, condition, after_order,
/// tlx_<scale> x 6, weight_<scale> x 6, sus_1..sus_10, then the derived
/// tlx_raw, tlx_weighted and sus_score (written for readers; recomputed and
/// checked on reading).
extern const std::vector<std::string> kQuestionnaireColumns;

/// At most this many bytes, and trials.csv's bounds on subjects and
/// conditions (study.h's StudyNames); with one row per subject and condition,
/// that bounds the rows too.
inline constexpr std::uintmax_t kMaxQuestionnaireBytes = 64ull << 20;

/// Writes atomically (a temporary name, then renamed). Throws
/// std::runtime_error when it cannot.
void writeQuestionnaires(const std::filesystem::path& file,
                         const std::vector<QuestionnaireAnswers>& rows);
/// Reads by column name (a UTF-8 byte-order mark and CRLF accepted, extra
/// columns ignored, a column twice refused); every value checked. Throws
/// std::runtime_error naming the file, line and column of a problem.
std::vector<QuestionnaireAnswers> readQuestionnaires(const std::filesystem::path& file);

/// What the form is given: a key or a controller's stick or button, turned
/// into moves by the window.
enum class QuestionnaireInput { kUp, kDown, kLeft, kRight, kConfirm, kBack };

/// The form's pages: the six ratings (one page, a row each), the fifteen
/// comparisons (a page each: which contributed more to the workload), the
/// ten SUS items (one page, a row each). Up/Down choose a row, Left/Right
/// change its value (a rating by 5, a SUS item by 1) or choose the left or
/// right subscale, Confirm goes on (a comparison page only once one side is
/// chosen), Back goes to the page before.
class QuestionnaireForm {
 public:
  enum class Page { kRatings, kComparison, kUsability, kDone };

  QuestionnaireForm(std::string subject, std::string condition, int after_order);

  void press(QuestionnaireInput input);

  Page page() const { return page_; }
  bool done() const { return page_ == Page::kDone; }
  int row() const { return row_; }                ///< the chosen row on a list page
  int comparison() const { return comparison_; }  ///< 0..14 on a comparison page
  /// On a comparison page: -1 none chosen yet, 0 the pair's first, 1 its second.
  int choice(int comparison) const { return choices_[comparison]; }
  /// The answers so far (complete once done()).
  QuestionnaireAnswers answers() const;

 private:
  QuestionnaireAnswers a_;
  Page page_ = Page::kRatings;
  int row_ = 0;
  int comparison_ = 0;
  std::array<int, kTlxPairs> choices_;
};

}  // namespace spir::study
