#include "study/analysis.h"
#include <spir/util/format.h>

#include <spir/log/frames_csv.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

namespace spir::study {

const char* const kModelDisclaimer =
    "These trials were driven by modelled operators: a model of an operator, for testing the "
    "harness and comparing displays under stated assumptions (docs/study.md). They are not "
    "evidence about people.";

const char* const kNoQuestionnairesForModels =
    "Modelled operators do not answer questionnaires: NASA-TLX and SUS are given to people "
    "only, so this study has none.";

namespace {

struct MeasureSpec {
  const char* name;
  const char* title;
  const char* unit;
  double (*value)(const LapMeasures&);
};

const MeasureSpec kMeasures[] = {
    {"average_speed", "Average speed", "m/s", [](const LapMeasures& m) { return m.average_speed; }},
    {"position_error_mean", "Position error (mean)", "m",
     [](const LapMeasures& m) { return m.position_error_mean; }},
    {"position_error_sum", "Position error (sum)", "m",
     [](const LapMeasures& m) { return m.position_error_sum; }},
};

std::string pText(double p) {
  return formatP(p);
}
const char* stars(double p) {
  return significanceMarks(p);
}
// "p = 0.0032" or "p < 0.0001".
std::string pIs(double p) {
  const std::string text = formatP(p);
  return text.rfind('<', 0) == 0 ? "p " + text : "p = " + text;
}

// Each subject's values per condition; subjects in first-seen order.
struct Cells {
  std::vector<std::string> subjects;
  std::set<std::string> conditions;
  std::map<std::string, std::map<std::string, std::vector<double>>> values;

  void subject(const std::string& s) {
    if (std::find(subjects.begin(), subjects.end(), s) == subjects.end()) subjects.push_back(s);
  }
};

// The subjects with a value for every condition, and each one's mean per
// condition (rows subjects, columns conditions in order).
void tabulate(const Cells& cells, std::vector<std::string>& conditions,
              std::vector<std::string>& included, std::vector<std::string>& dropped,
              Eigen::MatrixXd& data) {
  conditions.assign(cells.conditions.begin(), cells.conditions.end());
  static const std::vector<double> kNone;
  const auto values = [&](const std::string& s,
                          const std::string& c) -> const std::vector<double>& {
    const auto row = cells.values.find(s);
    if (row == cells.values.end()) return kNone;
    const auto cell = row->second.find(c);
    return cell == row->second.end() ? kNone : cell->second;
  };
  for (const std::string& s : cells.subjects) {
    bool complete = true;
    for (const std::string& c : conditions) complete = complete && !values(s, c).empty();
    (complete ? included : dropped).push_back(s);
  }
  data.resize(static_cast<Eigen::Index>(included.size()),
              static_cast<Eigen::Index>(conditions.size()));
  for (std::size_t i = 0; i < included.size(); ++i) {
    for (std::size_t j = 0; j < conditions.size(); ++j) {
      const std::vector<double>& v = values(included[i], conditions[j]);
      double sum = 0.0;
      for (double x : v) sum += x;
      data(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = sum / v.size();
    }
  }
}

MeasureAnalysis analyseCells(const char* name, const char* title, const char* unit,
                             const Cells& cells) {
  MeasureAnalysis a;
  a.name = name;
  a.title = title;
  a.unit = unit;
  tabulate(cells, a.conditions, a.subjects, a.dropped, a.data);
  if (a.data.rows() > 0) a.summary = summarise(a.data);
  a.analysed = a.data.rows() >= 2 && a.data.cols() >= 2;
  if (a.analysed) {
    a.anova = withinSubjectsAnova(a.data);
    std::vector<double> means;
    for (const ConditionSummary& s : a.summary) means.push_back(s.mean);
    a.lsd = fisherLsd(means, a.anova.residual.ms, a.anova.residual.df, a.anova.subjects);
    a.paired = pairedTests(a.data);
    a.tukey = tukeyHsd(means, a.anova.residual.ms, a.anova.residual.df, a.anova.subjects);
    a.sphericity = sphericity(a.data, a.anova);
    a.effect = effectSize(a.anova);
    a.within_half_95 = withinSubjectHalfWidths95(a.data);
    const int k = static_cast<int>(a.data.cols());
    a.subjects_for_80 = subjectsForPower(a.effect.partial_eta2, k, 0.05, 0.8);
    a.subjects_for_90 = subjectsForPower(a.effect.partial_eta2, k, 0.05, 0.9);
    for (std::size_t i = 0; i < a.paired.size(); ++i) {
      if (a.lsd.pairs[i].at_05 != (a.paired[i].p_holm < 0.05)) a.disagreements.push_back(i);
    }
  }
  return a;
}

MeasureAnalysis analyseMeasure(const MeasureSpec& spec, const std::vector<TrialRow>& rows) {
  Cells cells;
  for (const TrialRow& r : rows) {
    cells.subject(r.subject);
    if (r.practice) continue;
    cells.conditions.insert(r.condition);
    if (r.outcome.lap.completed) {
      cells.values[r.subject][r.condition].push_back(spec.value(r.outcome.lap));
    }
  }
  return analyseCells(spec.name, spec.title, spec.unit, cells);
}

// NaN for no values (no subject answered every condition).
double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

QuestionnaireAnalysis analyseQuestionnaires(const std::vector<QuestionnaireAnswers>& answers) {
  QuestionnaireAnalysis q;
  q.rows = static_cast<int>(answers.size());
  const auto cellsOf = [&](const auto& value) {
    Cells cells;
    for (const QuestionnaireAnswers& a : answers) {
      cells.subject(a.subject);
      cells.conditions.insert(a.condition);
      cells.values[a.subject][a.condition].push_back(value(a));
    }
    return cells;
  };
  q.scores.push_back(analyseCells("tlx_raw", "NASA-TLX, raw", "0-100", cellsOf(rawTlx)));
  q.scores.push_back(
      analyseCells("tlx_weighted", "NASA-TLX, weighted", "0-100", cellsOf(weightedTlx)));
  q.scores.push_back(
      analyseCells("sus_score", "System Usability Scale", "0-100", cellsOf(susScore)));
  for (int item = 0; item < kSusItems; ++item) {
    ItemRankTest t;
    t.name = "sus_" + std::to_string(item + 1);
    t.statement = kSusStatements[item];
    std::vector<std::string> included, dropped;
    Eigen::MatrixXd data;
    tabulate(cellsOf([item](const QuestionnaireAnswers& a) { return double(a.sus[item]); }),
             t.conditions, included, dropped, data);
    for (Eigen::Index j = 0; j < data.cols(); ++j) {
      const Eigen::VectorXd column = data.col(j);
      t.medians.push_back(
          median(std::vector<double>(column.data(), column.data() + column.size())));
    }
    t.analysed = data.rows() >= 2 && data.cols() >= 2;
    if (t.analysed) t.friedman = friedmanTest(data);
    q.sus_items.push_back(t);
  }
  return q;
}

}  // namespace

std::string powerSentence(const MeasureAnalysis& a) {
  const auto subjects = [](int n) {
    return n > 0 ? std::to_string(n)
                 : std::string("more than ") + std::to_string(kMaxPlannedSubjects);
  };
  std::ostringstream out;
  out << "were the effect this study's (partial eta squared "
      << formatFixed(a.effect.partial_eta2, 3) << "), " << subjects(a.subjects_for_80)
      << " subjects would give 80 % power and " << subjects(a.subjects_for_90)
      << " 90 % at the 5 % level (" << a.anova.conditions
      << " conditions, sphericity assumed; a pilot's effect is biased upwards).";
  return out.str();
}

namespace {

std::string sphericityMarkdown(const MeasureAnalysis& a) {
  const Sphericity& s = a.sphericity;
  const EffectSize& e = a.effect;
  std::ostringstream out;
  if (a.anova.conditions > 2 && std::isnan(s.gg_epsilon)) {
    out << "Sphericity: not tested, fewer subjects than conditions (the contrasts' covariance "
           "is singular).\n\n";
  } else if (a.anova.conditions > 2) {
    out << "Sphericity: Mauchly's W = " << formatFixed(s.mauchly_w, 4) << ", "
        << (std::isnan(s.mauchly_p) ? std::string("p n/a (a singular covariance)")
                                    : pIs(s.mauchly_p))
        << ". Greenhouse-Geisser epsilon " << formatFixed(s.gg_epsilon, 4) << " (" << pIs(s.gg_p)
        << stars(s.gg_p) << "), Huynh-Feldt epsilon " << formatFixed(s.hf_epsilon, 4) << " ("
        << pIs(s.hf_p) << stars(s.hf_p) << ").\n\n";
  }
  out << "Effect size: partial eta squared " << formatFixed(e.partial_eta2, 3) << " (95 % CI "
      << formatFixed(e.partial_eta2_low_95, 3) << " to " << formatFixed(e.partial_eta2_high_95, 3)
      << "), generalized eta squared " << formatFixed(e.generalized_eta2, 3) << " (95 % CI "
      << formatFixed(e.generalized_eta2_low_95, 3) << " to "
      << formatFixed(e.generalized_eta2_high_95, 3)
      << ", the subjects' spread held at its observed value).\n\n";
  out << "Planning: " << powerSentence(a) << "\n\n";
  return out.str();
}

std::string anovaMarkdown(const MeasureAnalysis& a) {
  const WithinSubjectsAnova& t = a.anova;
  std::ostringstream s;
  s << "| SV | SS | df | MS | F | p |\n|---|---:|---:|---:|---:|---:|\n";
  s << "| A (conditions) | " << formatFixed(t.condition.ss, 4) << " | " << t.condition.df << " | "
    << formatFixed(t.condition.ms, 4) << " | " << formatFixed(t.condition.f, 2)
    << stars(t.condition.p) << " | " << pText(t.condition.p) << " |\n";
  s << "| Sub (subjects) | " << formatFixed(t.subject.ss, 4) << " | " << t.subject.df << " | "
    << formatFixed(t.subject.ms, 4) << " | | |\n";
  s << "| SxA (residual) | " << formatFixed(t.residual.ss, 4) << " | " << t.residual.df << " | "
    << formatFixed(t.residual.ms, 4) << " | | |\n";
  s << "| Total | " << formatFixed(t.total.ss, 4) << " | " << t.total.df << " | | | |\n\n";
  s << "Critical F(" << t.condition.df << ", " << t.residual.df
    << "): " << formatFixed(t.f_critical_05, 2) << " at 5 %, " << formatFixed(t.f_critical_01, 2)
    << " at 1 %. ** p < .01, * p < .05.\n\n";
  return s.str();
}

std::string comparisonsMarkdown(const MeasureAnalysis& a) {
  std::ostringstream s;
  const std::string hsd =
      std::isnan(a.tukey.hsd_05)
          ? "not computed beyond " + std::to_string(kMaxTukeyConditions) + " conditions"
          : "HSD " + formatFixed(a.tukey.hsd_05, 4) + " " + a.unit + " at 5 %";
  s << "Pairs: paired t-tests with Holm's correction (the default); Tukey's HSD on the pooled "
       "error ("
    << hsd << "); Fisher's LSD, the paper's test (LSD " << formatFixed(a.lsd.lsd_05, 4) << " "
    << a.unit << " at 5 %, " << formatFixed(a.lsd.lsd_01, 4) << " " << a.unit << " at 1 %).\n\n";
  s << "| pair | difference | paired t | df | p | p (Holm) | p (Tukey) | LSD 5 % | LSD 1 % |\n"
       "|---|---:|---:|---:|---:|---:|---:|:---:|:---:|\n";
  for (std::size_t i = 0; i < a.lsd.pairs.size(); ++i) {
    const PairDifference& d = a.lsd.pairs[i];
    const PairedTest& t = a.paired[i];
    const double tukey = a.tukey.p[i];
    s << "| " << a.conditions[d.a] << " - " << a.conditions[d.b] << " | "
      << formatFixed(d.difference, 4) << " | " << formatFixed(t.t, 3) << " | " << t.df << " | "
      << pText(t.p) << " | " << pText(t.p_holm) << stars(t.p_holm) << " | " << pText(tukey)
      << stars(tukey) << " | " << (d.at_05 ? "*" : "n.s.") << " | " << (d.at_01 ? "**" : "n.s.")
      << " |\n";
  }
  return s.str() + "\n";
}

}  // namespace

std::string formatP(double p) {
  if (std::isnan(p)) return "";
  if (p < 0.0001) return "< 0.0001";
  return formatFixed(p, 4);
}

const char* significanceMarks(double p) {
  return p < 0.01 ? " **" : p < 0.05 ? " *" : "";
}

StudyAnalysis analyse(const std::vector<TrialRow>& rows) {
  StudyAnalysis a;
  a.trials = static_cast<int>(rows.size());
  for (const TrialRow& r : rows) {
    a.practice += r.practice;
    a.incomplete += !r.practice && !r.outcome.lap.completed;
    a.modelled = a.modelled || r.operator_kind == "model";
  }
  for (const MeasureSpec& spec : kMeasures) a.measures.push_back(analyseMeasure(spec, rows));
  return a;
}

StudyAnalysis analyse(const std::vector<TrialRow>& rows,
                      const std::vector<QuestionnaireAnswers>& questionnaires) {
  StudyAnalysis a = analyse(rows);
  a.questionnaires = analyseQuestionnaires(questionnaires);
  return a;
}

StudyAnalysis analyseStudy(const std::vector<TrialRow>& rows, const std::filesystem::path& folder) {
  const std::filesystem::path answers = folder / "questionnaires.csv";
  if (!std::filesystem::exists(answers)) return analyse(rows);
  return analyse(rows, readQuestionnaires(answers));
}

namespace {

std::string measureMarkdown(const MeasureAnalysis& a, const char* heading) {
  std::ostringstream s;
  s << heading << " " << a.title << " (" << a.unit << ")\n\n";
  s << "| condition | mean | standard error | 95 % CI (within subjects) "
       "|\n|---|---:|---:|---:|\n";
  for (std::size_t j = 0; j < a.summary.size(); ++j) {
    s << "| " << a.conditions[j] << " | " << formatFixed(a.summary[j].mean, 4) << " | "
      << formatFixed(a.summary[j].standard_error, 4) << " | ";
    if (j < a.within_half_95.size()) {
      s << formatFixed(a.summary[j].mean - a.within_half_95[j], 4) << " to "
        << formatFixed(a.summary[j].mean + a.within_half_95[j], 4);
    }
    s << " |\n";
  }
  s << "\n";
  if (!a.dropped.empty()) {
    s << "Left out (a condition without a value):";
    for (const std::string& d : a.dropped) s << " " << d;
    s << ".\n\n";
  }
  if (!a.analysed) {
    s << "Not analysed: fewer than 2 subjects or 2 conditions with complete data.\n\n";
    return s.str();
  }
  s << "Within-subjects ANOVA, " << a.anova.subjects << " subjects x " << a.anova.conditions
    << " conditions:\n\n"
    << anovaMarkdown(a) << sphericityMarkdown(a) << comparisonsMarkdown(a);
  for (std::size_t i : a.disagreements) s << disagreementSentence(a, i) << "\n\n";
  return s.str();
}

std::string questionnairesMarkdown(const StudyAnalysis& study) {
  std::ostringstream s;
  s << "## Questionnaires\n\n";
  if (!study.questionnaires) {
    s << (study.modelled ? kNoQuestionnairesForModels : "No questionnaires.csv in this study.")
      << "\n\n";
    return s.str();
  }
  const QuestionnaireAnalysis& q = *study.questionnaires;
  s << q.rows << " questionnaires (NASA-TLX and SUS), one per subject and condition.\n\n";
  for (const MeasureAnalysis& a : q.scores) s << measureMarkdown(a, "###");
  s << "### SUS items (Friedman's rank test)\n\n| item | statement |";
  if (!q.sus_items.empty()) {
    for (const std::string& c : q.sus_items.front().conditions) s << " median " << c << " |";
  }
  s << " chi^2 | df | p |\n|---|---|";
  if (!q.sus_items.empty()) {
    for (std::size_t j = 0; j < q.sus_items.front().conditions.size(); ++j) s << "---:|";
  }
  s << "---:|---:|---:|\n";
  for (const ItemRankTest& t : q.sus_items) {
    s << "| " << t.name << " | " << t.statement << " |";
    for (double m : t.medians) s << " " << formatFixed(m, 1) << " |";
    if (t.analysed) {
      s << " " << formatFixed(t.friedman.chi2, 3) << " | " << t.friedman.df << " | "
        << pText(t.friedman.p) << stars(t.friedman.p) << " |\n";
    } else {
      s << " | | |\n";
    }
  }
  return s.str() + "\n";
}

}  // namespace

std::string disagreementSentence(const MeasureAnalysis& a, std::size_t pair) {
  const PairDifference& d = a.lsd.pairs[pair];
  std::ostringstream s;
  s << "Fisher's LSD and Holm's paired t-tests disagree on " << a.conditions[d.a] << " - "
    << a.conditions[d.b] << ": the LSD calls the difference "
    << (d.at_05 ? "significant" : "not significant") << " at 5 %, Holm's p is "
    << pText(a.paired[pair].p_holm) << ".";
  return s.str();
}

std::string toMarkdown(const StudyAnalysis& study) {
  std::ostringstream s;
  s << "# Study statistics\n\n";
  if (study.modelled) s << "**" << kModelDisclaimer << "**\n\n";
  s << study.trials << " trials: " << study.practice << " practice, " << study.incomplete
    << " measured trials without a completed lap (not analysed). Each cell is a subject's mean "
       "over its completed trials of a condition.\n\n";
  for (const MeasureAnalysis& a : study.measures) s << measureMarkdown(a, "##");
  s << questionnairesMarkdown(study);
  return s.str();
}

namespace {

nlohmann::json jsonValue(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

// The tests of an analysed measure: the ANOVA, the LSD and paired tests,
// sphericity, effect sizes and the planning figures.
void addTestsJson(const MeasureAnalysis& a, nlohmann::json& m) {
  using nlohmann::json;
  const auto row = [](const AnovaRow& r) {
    return json{{"ss", jsonValue(r.ss)},
                {"df", r.df},
                {"ms", jsonValue(r.ms)},
                {"f", jsonValue(r.f)},
                {"p", jsonValue(r.p)}};
  };
  m["anova"] = {{"conditions", row(a.anova.condition)},   {"subjects", row(a.anova.subject)},
                {"residual", row(a.anova.residual)},      {"total", row(a.anova.total)},
                {"f_critical_05", a.anova.f_critical_05}, {"f_critical_01", a.anova.f_critical_01}};
  json pairs = json::array();
  for (std::size_t i = 0; i < a.lsd.pairs.size(); ++i) {
    const PairDifference& d = a.lsd.pairs[i];
    const PairedTest& t = a.paired[i];
    pairs.push_back({{"a", a.conditions[d.a]},
                     {"b", a.conditions[d.b]},
                     {"difference", d.difference},
                     {"lsd_05", d.at_05},
                     {"lsd_01", d.at_01},
                     {"t", jsonValue(t.t)},
                     {"df", t.df},
                     {"p", jsonValue(t.p)},
                     {"p_holm", jsonValue(t.p_holm)},
                     {"p_tukey", jsonValue(a.tukey.p[i])}});
  }
  m["lsd"] = {{"lsd_05", a.lsd.lsd_05}, {"lsd_01", a.lsd.lsd_01}, {"pairs", pairs}};
  m["tukey_hsd_05"] = jsonValue(a.tukey.hsd_05);
  const Sphericity& sp = a.sphericity;
  m["sphericity"] = {
      {"mauchly_w", jsonValue(sp.mauchly_w)},   {"mauchly_p", jsonValue(sp.mauchly_p)},
      {"gg_epsilon", jsonValue(sp.gg_epsilon)}, {"gg_p", jsonValue(sp.gg_p)},
      {"hf_epsilon", jsonValue(sp.hf_epsilon)}, {"hf_p", jsonValue(sp.hf_p)}};
  m["power"] = {{"alpha", 0.05},
                {"subjects_for_80", a.subjects_for_80},
                {"subjects_for_90", a.subjects_for_90}};
  m["effect_size"] = {
      {"partial_eta2", jsonValue(a.effect.partial_eta2)},
      {"partial_eta2_ci95",
       {jsonValue(a.effect.partial_eta2_low_95), jsonValue(a.effect.partial_eta2_high_95)}},
      {"generalized_eta2", jsonValue(a.effect.generalized_eta2)},
      {"generalized_eta2_ci95",
       {jsonValue(a.effect.generalized_eta2_low_95),
        jsonValue(a.effect.generalized_eta2_high_95)}}};
}

}  // namespace

namespace {

nlohmann::json measureJson(const MeasureAnalysis& a) {
  using nlohmann::json;
  json m{{"title", a.title},       {"unit", a.unit},       {"conditions", a.conditions},
         {"subjects", a.subjects}, {"dropped", a.dropped}, {"analysed", a.analysed}};
  json summary = json::array();
  for (std::size_t j = 0; j < a.summary.size(); ++j) {
    json c{{"condition", a.conditions[j]},
           {"mean", a.summary[j].mean},
           {"standard_error", a.summary[j].standard_error}};
    if (j < a.within_half_95.size()) c["within_ci95_half_width"] = jsonValue(a.within_half_95[j]);
    summary.push_back(c);
  }
  m["summary"] = summary;
  json data = json::array();
  for (Eigen::Index i = 0; i < a.data.rows(); ++i) {
    json r = json::array();
    for (Eigen::Index j = 0; j < a.data.cols(); ++j) r.push_back(a.data(i, j));
    data.push_back(r);
  }
  m["data"] = data;
  if (a.analysed) addTestsJson(a, m);
  return m;
}

nlohmann::json questionnairesJson(const QuestionnaireAnalysis& q) {
  using nlohmann::json;
  json out{{"rows", q.rows}};
  for (const MeasureAnalysis& a : q.scores) out["scores"][a.name] = measureJson(a);
  json items = json::array();
  for (const ItemRankTest& t : q.sus_items) {
    json item{{"name", t.name},
              {"statement", t.statement},
              {"conditions", t.conditions},
              {"medians", t.medians},
              {"analysed", t.analysed}};
    if (t.analysed) {
      item["friedman"] = {{"chi2", jsonValue(t.friedman.chi2)},
                          {"df", t.friedman.df},
                          {"p", jsonValue(t.friedman.p)}};
    }
    items.push_back(item);
  }
  out["sus_items"] = items;
  return out;
}

}  // namespace

nlohmann::json toJson(const StudyAnalysis& study) {
  using nlohmann::json;
  json out{{"trials", study.trials},
           {"practice", study.practice},
           {"incomplete", study.incomplete},
           {"modelled_operators", study.modelled}};
  if (study.modelled) out["disclaimer"] = kModelDisclaimer;
  for (const MeasureAnalysis& a : study.measures) out["measures"][a.name] = measureJson(a);
  if (study.questionnaires) {
    out["questionnaires"] = questionnairesJson(*study.questionnaires);
  } else if (study.modelled) {
    out["questionnaires"] = kNoQuestionnairesForModels;
  }
  return out;
}

}  // namespace spir::study
