// The questionnaires: scores by their published rules worked by hand, the
// form answered by scripted keys, questionnaires.csv written, read back and
// refused when hostile, Friedman's test against R, and the analysis of the
// scores beside the lap measures.
#include "study/questionnaire.h"
#include "study/analysis.h"
#include "study/questionnaire_screen.h"
#include "study/study.h"
#include "test_support.h"

#include <spir/util/file.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace spir::study {
namespace {

namespace fs = std::filesystem;
using In = QuestionnaireInput;

QuestionnaireAnswers example(const std::string& subject, const std::string& condition) {
  QuestionnaireAnswers a;
  a.subject = subject;
  a.condition = condition;
  a.after_order = 4;
  a.tlx = {60, 45, 50, 50, 50, 50};
  a.weights = {4, 5, 3, 2, 1, 0};
  a.sus = {4, 3, 3, 3, 3, 3, 3, 3, 3, 3};
  return a;
}

// Raw TLX is the mean rating; weighted, sum(w r) / 15; SUS, 2.5 times the
// odd items' (x - 1) and the even items' (5 - x).
TEST(Questionnaire, ScoresFollowTheirPublishedRules) {
  const QuestionnaireAnswers a = example("S1", "C");
  EXPECT_DOUBLE_EQ(rawTlx(a), 305.0 / 6.0);
  EXPECT_DOUBLE_EQ(weightedTlx(a), 765.0 / 15.0);
  EXPECT_DOUBLE_EQ(susScore(a), 52.5);
  QuestionnaireAnswers best = a;
  best.sus = {5, 1, 5, 1, 5, 1, 5, 1, 5, 1};
  EXPECT_DOUBLE_EQ(susScore(best), 100.0);
  best.sus = {1, 5, 1, 5, 1, 5, 1, 5, 1, 5};
  EXPECT_DOUBLE_EQ(susScore(best), 0.0);
  EXPECT_EQ(answersProblem(a), "");
  QuestionnaireAnswers bad = a;
  bad.tlx[4] = 52;
  EXPECT_EQ(answersProblem(bad), "tlx_effort must be a multiple of 5 in [0, 100], got 52");
  bad = a;
  bad.weights[5] = 1;
  EXPECT_NE(answersProblem(bad).find("sum to 15"), std::string::npos);
  bad = a;
  bad.sus[9] = 6;
  EXPECT_EQ(answersProblem(bad), "sus_10 must lie in [1, 5], got 6");
}

// The form from scripted moves: ratings, 15 comparisons, SUS; Back returns,
// a comparison needs a choice before Confirm moves on, values stay in range.
TEST(Questionnaire, TheFormIsAnsweredByMovesAlone) {
  QuestionnaireForm form("S2", "D", 9);
  EXPECT_EQ(form.page(), QuestionnaireForm::Page::kRatings);
  for (int i = 0; i < 30; ++i) form.press(In::kRight);  // mental to 100, no further
  form.press(In::kUp);                                  // wraps to frustration
  for (int i = 0; i < 30; ++i) form.press(In::kLeft);   // to 0, no further
  form.press(In::kConfirm);
  ASSERT_EQ(form.page(), QuestionnaireForm::Page::kComparison);
  form.press(In::kConfirm);  // nothing chosen: stays
  EXPECT_EQ(form.comparison(), 0);
  form.press(In::kBack);
  EXPECT_EQ(form.page(), QuestionnaireForm::Page::kRatings);
  form.press(In::kConfirm);
  for (int i = 0; i < kTlxPairs; ++i) {
    form.press(i % 2 ? In::kRight : In::kLeft);
    form.press(In::kConfirm);
  }
  ASSERT_EQ(form.page(), QuestionnaireForm::Page::kUsability);
  form.press(In::kDown);
  form.press(In::kRight);
  form.press(In::kRight);
  form.press(In::kRight);  // item 2: 3 -> 5, no further
  form.press(In::kConfirm);
  ASSERT_TRUE(form.done());
  const QuestionnaireAnswers a = form.answers();
  EXPECT_EQ(a.subject, "S2");
  EXPECT_EQ(a.after_order, 9);
  EXPECT_EQ(a.tlx[0], 100);
  EXPECT_EQ(a.tlx[5], 0);
  EXPECT_EQ(a.sus[1], 5);
  EXPECT_EQ(answersProblem(a), "");
  // Pairs in order (0,1) (0,2) .. (4,5): even ones took the first, odd the second.
  std::array<int, kTlxScales> want{};
  const auto pairs = tlxPairs();
  for (int i = 0; i < kTlxPairs; ++i) ++want[i % 2 ? pairs[i].second : pairs[i].first];
  EXPECT_EQ(a.weights, want);
  // Every page draws at the window's size.
  const cv::Mat screen = drawQuestionnaire(form, 640, 480);
  EXPECT_EQ(screen.cols, 640);
  EXPECT_EQ(screen.rows, 480);
}

TEST(Questionnaire, KeysAndTheStickGiveMoves) {
  EXPECT_EQ(questionnaireInputForKey(0xff53), In::kRight);
  EXPECT_EQ(questionnaireInputForKey(0x10ff51), In::kLeft);  // a modifier bit set
  EXPECT_EQ(questionnaireInputForKey('s'), In::kDown);
  EXPECT_EQ(questionnaireInputForKey(13), In::kConfirm);
  EXPECT_EQ(questionnaireInputForKey(0xff08), In::kBack);
  EXPECT_FALSE(questionnaireInputForKey('x').has_value());
  StickMoves stick;
  EXPECT_TRUE(stick.update(0.3, 0.0).empty());
  EXPECT_EQ(stick.update(0.9, 0.0), std::vector<In>{In::kRight});
  EXPECT_TRUE(stick.update(1.0, 0.0).empty());  // held: one move only
  EXPECT_TRUE(stick.update(0.0, 0.0).empty());
  EXPECT_EQ(stick.update(0.0, -0.8), std::vector<In>{In::kUp});
}

TEST(Questionnaire, TheCsvRoundTripsAndRefusesWhatItCannotTake) {
  const fs::path dir = test::scratchPath("questionnaires");
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path file = dir / "questionnaires.csv";
  writeQuestionnaires(file, {example("S1", "A"), example("S1", "C")});
  const auto back = readQuestionnaires(file);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].condition, "C");
  EXPECT_EQ(back[1].tlx, example("S1", "C").tlx);
  EXPECT_EQ(back[1].weights, example("S1", "C").weights);
  const std::string text = readBoundedFile(file, 1 << 20);
  const std::string header = text.substr(0, text.find('\n') + 1);
  const std::string row =
      text.substr(header.size(), text.find('\n', header.size()) + 1 - header.size());
  const auto join = [](std::string a, const std::string& b) { return a.append(b); };
  const auto refusal = [&](const std::string& content) {
    writeFileAtomically(file, content);
    try {
      readQuestionnaires(file);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // With a BOM and CRLF it reads the same.
  std::string crlf;
  for (const char c : join(header, row))
    crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  writeFileAtomically(file, join("\xEF\xBB\xBF", crlf));
  EXPECT_EQ(readQuestionnaires(file).at(0).tlx, example("S1", "A").tlx);
  EXPECT_NE(
      refusal(join(join("subject,subject,", header.substr(8)), row)).find("column given twice"),
      std::string::npos);
  std::string wrong = row;
  wrong.replace(wrong.find(",60,"), 4, ",61,");
  EXPECT_NE(refusal(join(header, wrong)).find("tlx_mental must be a multiple of 5"),
            std::string::npos);
  wrong = row;
  wrong.replace(wrong.rfind(",52.5"), 5, ",99");
  EXPECT_NE(refusal(join(header, wrong)).find("'sus_score' is not what the answers give"),
            std::string::npos);
  EXPECT_NE(refusal(join(join(header, row), row)).find("a second row for subject 'S1'"),
            std::string::npos);
  wrong = row;
  wrong.replace(0, 2, "<b>\x01");
  EXPECT_NE(refusal(join(header, wrong)).find("not UTF-8 text"), std::string::npos);
  EXPECT_NE(refusal("subject,condition\nS1,A\n").find("no column 'after_order'"),
            std::string::npos);
  // As many subjects as trials.csv may hold, and one more.
  std::string many = header;
  for (std::size_t i = 0; i <= kMaxTrialsCsvSubjects; ++i) {
    std::string line = row;
    line.replace(0, 2, std::to_string(i));
    many += line;
  }
  EXPECT_NE(refusal(many).find("subject: more than 10000 subjects"), std::string::npos);
  std::string huge(kMaxQuestionnaireBytes + 1, '\n');
  EXPECT_NE(refusal(join(header, huge)).find("-byte limit"), std::string::npos);
  fs::remove_all(dir);
}

// R: m <- matrix(c(3,4,2,5, 2,2,3,4, 4,5,3,5, 1,3,3,4, 3,3,2,4), 5, byrow = TRUE);
// friedman.test(m): chi-squared 10.108695652173912, df 3, p 0.01766442400518169
// (ties within rows, which the correction counts).
TEST(Questionnaire, FriedmansTestMatchesR) {
  Eigen::MatrixXd m(5, 4);
  m << 3, 4, 2, 5, 2, 2, 3, 4, 4, 5, 3, 5, 1, 3, 3, 4, 3, 3, 2, 4;
  const FriedmanTest f = friedmanTest(m);
  EXPECT_NEAR(f.chi2, 10.108695652173912, 1e-12);
  EXPECT_EQ(f.df, 3.0);
  EXPECT_NEAR(f.p, 0.01766442400518169, 1e-14);
  EXPECT_TRUE(std::isnan(friedmanTest(Eigen::MatrixXd::Constant(4, 3, 2.0)).p));
}

// The scores go through the lap measures' analysis; every SUS item through
// Friedman's; a subject without every condition is left out.
TEST(Questionnaire, TheAnalysisTakesTheScoresAndTheItems) {
  std::vector<QuestionnaireAnswers> answers;
  for (int s = 0; s < 6; ++s) {
    for (const char* c : {"A", "B", "C"}) {
      std::string subject = std::to_string(s + 1);
      subject.insert(subject.begin(), 'S');  // "S" + ... trips GCC 12's -Wrestrict
      QuestionnaireAnswers a = example(subject, c);
      a.tlx[0] = 20 + 5 * s + (c[0] - 'A') * 15;
      a.sus[0] = 1 + (c[0] - 'A') + (s % 3 == 0);
      answers.push_back(a);
    }
  }
  answers.pop_back();  // S6 has no C
  const StudyAnalysis study = analyse({}, answers);
  ASSERT_TRUE(study.questionnaires);
  const QuestionnaireAnalysis& q = *study.questionnaires;
  ASSERT_EQ(q.scores.size(), 3u);
  EXPECT_EQ(q.scores[0].name, "tlx_raw");
  EXPECT_EQ(q.scores[0].dropped, std::vector<std::string>{"S6"});
  ASSERT_TRUE(q.scores[0].analysed);
  EXPECT_EQ(q.scores[0].anova.subjects, 5);
  EXPECT_GT(q.scores[0].anova.condition.f, 100.0);  // 15 apart, the same for every subject
  ASSERT_EQ(q.sus_items.size(), 10u);
  EXPECT_TRUE(q.sus_items[0].analysed);
  EXPECT_LT(q.sus_items[0].friedman.p, 0.05);
  EXPECT_TRUE(std::isnan(q.sus_items[1].friedman.p));  // every answer 3
  const std::string md = toMarkdown(study);
  EXPECT_NE(md.find("### NASA-TLX, raw"), std::string::npos);
  EXPECT_NE(md.find("Friedman"), std::string::npos);
  EXPECT_TRUE(toJson(study)["questionnaires"]["scores"].contains("sus_score"));
}

}  // namespace
}  // namespace spir::study
