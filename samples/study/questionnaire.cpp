#include "study/questionnaire.h"
#include "study/csv_table.h"
#include "study/study.h"

#include <spir/util/csv.h>
#include <spir/util/file.h>

#include <numeric>
#include <set>
#include <sstream>

namespace spir::study {

namespace fs = std::filesystem;

const std::array<const char*, kTlxScales> kTlxScaleNames = {
    "mental", "physical", "temporal", "performance", "effort", "frustration"};
const std::array<const char*, kTlxScales> kTlxScaleTitles = {
    "Mental demand", "Physical demand", "Temporal demand", "Performance", "Effort", "Frustration"};
const std::array<const char*, kSusItems> kSusStatements = {
    "I think that I would like to use this display frequently.",
    "I found the display unnecessarily complex.",
    "I thought the display was easy to use.",
    "I think that I would need the support of a technical person to be able to use this display.",
    "I found the various functions in this display were well integrated.",
    "I thought there was too much inconsistency in this display.",
    "I would imagine that most people would learn to use this display very quickly.",
    "I found the display very cumbersome to use.",
    "I felt very confident using the display.",
    "I needed to learn a lot of things before I could get going with this display."};

std::array<std::pair<int, int>, kTlxPairs> tlxPairs() {
  std::array<std::pair<int, int>, kTlxPairs> pairs;
  std::size_t n = 0;
  for (int i = 0; i < kTlxScales; ++i) {
    for (int j = i + 1; j < kTlxScales; ++j) pairs[n++] = {i, j};
  }
  return pairs;
}

double rawTlx(const QuestionnaireAnswers& a) {
  return std::accumulate(a.tlx.begin(), a.tlx.end(), 0.0) / kTlxScales;
}

double weightedTlx(const QuestionnaireAnswers& a) {
  double sum = 0.0;
  for (int i = 0; i < kTlxScales; ++i) sum += double(a.weights[i]) * a.tlx[i];
  return sum / kTlxPairs;
}

double susScore(const QuestionnaireAnswers& a) {
  int sum = 0;
  for (int i = 0; i < kSusItems; ++i) sum += i % 2 == 0 ? a.sus[i] - 1 : 5 - a.sus[i];
  return 2.5 * sum;
}

std::string answersProblem(const QuestionnaireAnswers& a) {
  for (int i = 0; i < kTlxScales; ++i) {
    if (a.tlx[i] < 0 || a.tlx[i] > 100 || a.tlx[i] % 5 != 0) {
      return std::string("tlx_") + kTlxScaleNames[i] +
             " must be a multiple of 5 in [0, 100], got " + std::to_string(a.tlx[i]);
    }
    if (a.weights[i] < 0 || a.weights[i] > kTlxScales - 1) {
      return std::string("weight_") + kTlxScaleNames[i] + " must lie in [0, 5], got " +
             std::to_string(a.weights[i]);
    }
  }
  const int weights = std::accumulate(a.weights.begin(), a.weights.end(), 0);
  if (weights != kTlxPairs) {
    return "the weights must sum to 15 (one per comparison), got " + std::to_string(weights);
  }
  for (int i = 0; i < kSusItems; ++i) {
    if (a.sus[i] < 1 || a.sus[i] > 5) {
      return "sus_" + std::to_string(i + 1) + " must lie in [1, 5], got " +
             std::to_string(a.sus[i]);
    }
  }
  return "";
}

const std::vector<std::string> kQuestionnaireColumns = [] {
  std::vector<std::string> c{"subject", "condition", "after_order"};
  for (const char* s : kTlxScaleNames) c.push_back(std::string("tlx_") + s);
  for (const char* s : kTlxScaleNames) c.push_back(std::string("weight_") + s);
  for (int i = 1; i <= kSusItems; ++i) c.push_back("sus_" + std::to_string(i));
  for (const char* s : {"tlx_raw", "tlx_weighted", "sus_score"}) c.push_back(s);
  return c;
}();

void writeQuestionnaires(const fs::path& file, const std::vector<QuestionnaireAnswers>& rows) {
  std::ostringstream s;
  s << joinCsvLine(kQuestionnaireColumns) << '\n';
  for (const QuestionnaireAnswers& a : rows) {
    std::vector<std::string> cells{a.subject, a.condition, std::to_string(a.after_order)};
    for (int v : a.tlx) cells.push_back(std::to_string(v));
    for (int v : a.weights) cells.push_back(std::to_string(v));
    for (int v : a.sus) cells.push_back(std::to_string(v));
    std::ostringstream derived;
    derived.precision(17);
    for (double v : {rawTlx(a), weightedTlx(a), susScore(a)}) {
      derived.str("");
      derived << v;
      cells.push_back(derived.str());
    }
    s << joinCsvLine(cells) << '\n';
  }
  writeFileAtomically(file, s.str());
}

std::vector<QuestionnaireAnswers> readQuestionnaires(const fs::path& file) {
  std::vector<std::string> required(kQuestionnaireColumns.begin(), kQuestionnaireColumns.end() - 3);
  CsvTable table(file, kMaxQuestionnaireBytes, required);
  std::vector<QuestionnaireAnswers> rows;
  std::set<std::pair<std::string, std::string>> seen;  // subject, condition
  StudyNames names;
  while (table.next()) {
    const CsvCells c = table.cells();
    QuestionnaireAnswers a;
    a.subject = c.name("subject");
    a.condition = c.name("condition");
    if (a.subject.empty() || a.condition.empty()) c.fail("subject and condition must not be empty");
    a.after_order = c.count("after_order");
    for (int i = 0; i < kTlxScales; ++i) {
      a.tlx[i] = c.integer(std::string("tlx_") + kTlxScaleNames[i], 0, 100);
      a.weights[i] = c.integer(std::string("weight_") + kTlxScaleNames[i], 0, 5);
    }
    for (int i = 0; i < kSusItems; ++i) a.sus[i] = c.integer("sus_" + std::to_string(i + 1), 1, 5);
    if (const std::string problem = answersProblem(a); !problem.empty()) c.fail(problem);
    // The derived columns, where given, must be what the answers give.
    const std::pair<const char*, double> derived[] = {
        {"tlx_raw", rawTlx(a)}, {"tlx_weighted", weightedTlx(a)}, {"sus_score", susScore(a)}};
    for (const auto& [column, value] : derived) {
      if (!c.text(column).empty() && std::abs(c.number(column) - value) > 1e-9 * (1 + value)) {
        c.fail(std::string("column '") + column + "' is not what the answers give (" +
               std::to_string(value) + ")");
      }
    }
    if (!seen.emplace(a.subject, a.condition).second) {
      c.fail("a second row for subject '" + a.subject + "' and condition '" + a.condition + "'");
    }
    names.add(table, a.subject, a.condition);
    rows.push_back(a);
  }
  return rows;
}

QuestionnaireForm::QuestionnaireForm(std::string subject, std::string condition, int after_order) {
  a_.subject = std::move(subject);
  a_.condition = std::move(condition);
  a_.after_order = after_order;
  a_.tlx.fill(50);
  a_.sus.fill(3);
  choices_.fill(-1);
}

void QuestionnaireForm::press(QuestionnaireInput input) {
  using In = QuestionnaireInput;
  const auto move = [&](int rows) {
    if (input == In::kUp) row_ = (row_ + rows - 1) % rows;
    if (input == In::kDown) row_ = (row_ + 1) % rows;
  };
  switch (page_) {
    case Page::kRatings:
      move(kTlxScales);
      if (input == In::kLeft) a_.tlx[row_] = std::max(0, a_.tlx[row_] - 5);
      if (input == In::kRight) a_.tlx[row_] = std::min(100, a_.tlx[row_] + 5);
      if (input == In::kConfirm) {
        page_ = Page::kComparison;
        comparison_ = 0;
      }
      break;
    case Page::kComparison:
      if (input == In::kLeft || input == In::kUp) choices_[comparison_] = 0;
      if (input == In::kRight || input == In::kDown) choices_[comparison_] = 1;
      if (input == In::kConfirm && choices_[comparison_] >= 0) {
        if (++comparison_ == kTlxPairs) {
          page_ = Page::kUsability;
          row_ = 0;
        }
      }
      if (input == In::kBack) {
        if (comparison_ == 0) {
          page_ = Page::kRatings;
          row_ = 0;
        } else {
          --comparison_;
        }
      }
      break;
    case Page::kUsability:
      move(kSusItems);
      if (input == In::kLeft) a_.sus[row_] = std::max(1, a_.sus[row_] - 1);
      if (input == In::kRight) a_.sus[row_] = std::min(5, a_.sus[row_] + 1);
      if (input == In::kConfirm) page_ = Page::kDone;
      if (input == In::kBack) {
        page_ = Page::kComparison;
        comparison_ = kTlxPairs - 1;
      }
      break;
    case Page::kDone:
      break;
  }
}

QuestionnaireAnswers QuestionnaireForm::answers() const {
  QuestionnaireAnswers a = a_;
  a.weights.fill(0);
  const auto pairs = tlxPairs();
  for (int i = 0; i < kTlxPairs; ++i) {
    if (choices_[i] >= 0) ++a.weights[choices_[i] == 0 ? pairs[i].first : pairs[i].second];
  }
  return a;
}

}  // namespace spir::study
