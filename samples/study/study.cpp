#include "study/study.h"
#include "study/csv_table.h"

#include "sim/course.h"

#include <spir/util/csv.h>
#include <spir/util/file.h>
#include <spir/util/format.h>
#include <spir/util/utf8.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace spir::study {

namespace fs = std::filesystem;

const std::vector<std::string> kTrialsCsvColumns = {"subject",
                                                    "condition",
                                                    "order",
                                                    "repetition",
                                                    "practice",
                                                    "operator",
                                                    "completed",
                                                    "lap_time",
                                                    "average_speed",
                                                    "path_speed",
                                                    "path_length",
                                                    "progress",
                                                    "position_error_sum",
                                                    "position_error_mean",
                                                    "max_position_error",
                                                    "samples",
                                                    "off_road_time",
                                                    "off_road_count",
                                                    "frames",
                                                    "frames_with_background",
                                                    "images_received",
                                                    "mean_pose_age",
                                                    "log"};

namespace {

// One CSV row by column name, written in kTrialsCsvColumns' order.
std::string formatRow(const TrialRow& r) {
  const LapMeasures& m = r.outcome.lap;
  const std::map<std::string, std::string> cell = {
      {"subject", r.subject},
      {"condition", r.condition},
      {"order", std::to_string(r.order)},
      {"repetition", std::to_string(r.repetition)},
      {"practice", r.practice ? "1" : "0"},
      {"operator", r.operator_kind},
      {"completed", m.completed ? "1" : "0"},
      {"lap_time", formatFixed(m.lap_time, 3)},
      {"average_speed", formatFixed(m.average_speed, 5)},
      {"path_speed", formatFixed(m.path_speed, 5)},
      {"path_length", formatFixed(m.path_length, 3)},
      {"progress", formatFixed(m.progress, 3)},
      {"position_error_sum", formatFixed(m.position_error_sum, 3)},
      {"position_error_mean", formatFixed(m.position_error_mean, 5)},
      {"max_position_error", formatFixed(m.max_position_error, 4)},
      {"samples", std::to_string(m.samples)},
      {"off_road_time", formatFixed(m.off_road_time, 2)},
      {"off_road_count", std::to_string(m.off_road_count)},
      {"frames", std::to_string(r.outcome.frames)},
      {"frames_with_background", std::to_string(r.outcome.frames_with_background)},
      {"images_received", std::to_string(r.outcome.images_received)},
      {"mean_pose_age", formatFixed(r.outcome.mean_pose_age, 4)},
      {"log", r.log},
  };
  std::vector<std::string> fields;
  for (const std::string& column : kTrialsCsvColumns) fields.push_back(cell.at(column));
  return joinCsvLine(fields);
}

std::string paramsCsv(const std::vector<OperatorModelParams>& subjects) {
  std::ostringstream s;
  s << "subject,reaction_delay,pixel_noise,base_noise,front_noise,front_heading_noise,"
       "noise_time,lookahead,lag_compensation,lag_uncertainty,tolerance,max_speed,blind_speed,"
       "blind_drift,switch_penalty\n";
  for (std::size_t i = 0; i < subjects.size(); ++i) {
    const OperatorModelParams& p = subjects[i];
    s << subjectName(static_cast<int>(i)) << std::setprecision(6) << ',' << p.reaction_delay << ','
      << p.pixel_noise << ',' << p.base_noise << ',' << p.front_noise << ','
      << p.front_heading_noise << ',' << p.noise_time << ',' << p.lookahead << ','
      << p.lag_compensation << ',' << p.lag_uncertainty << ',' << p.tolerance << ',' << p.max_speed
      << ',' << p.blind_speed << ',' << p.blind_drift << ',' << p.switch_penalty << '\n';
  }
  return s.str();
}

std::string orderCsv(const std::vector<PlannedTrial>& plan) {
  std::ostringstream s;
  s << "subject,square_row,order,condition,repetition,practice\n";
  for (const PlannedTrial& t : plan) {
    s << subjectName(t.subject) << ',' << t.square_row << ',' << t.order << ','
      << conditionName(t.condition) << ',' << t.repetition << ',' << (t.practice ? 1 : 0) << '\n';
  }
  return s.str();
}

}  // namespace

std::string trialLogName(const PlannedTrial& t) {
  char name[64];
  std::snprintf(name, sizeof name, "%s_%02d_%s%s", subjectName(t.subject).c_str(), t.order,
                conditionName(t.condition), t.practice ? "_practice" : "");
  return name;
}

void writeTrials(const fs::path& file, const std::vector<TrialRow>& rows) {
  std::string text;
  for (const std::string& c : kTrialsCsvColumns) text += (text.empty() ? "" : ",") + c;
  text += '\n';
  for (const TrialRow& r : rows) text += formatRow(r) + '\n';
  writeFileAtomically(file, text);
}

namespace {

TrialRow parseTrialRow(const CsvCells& c) {
  TrialRow r;
  r.subject = c.name("subject");
  r.condition = c.name("condition");
  if (r.subject.empty() || r.condition.empty()) c.fail("subject and condition must not be empty");
  r.order = c.count("order");
  r.repetition = c.count("repetition");
  r.practice = c.number("practice") != 0.0;
  r.operator_kind = c.name("operator");
  r.log = c.name("log");
  LapMeasures& m = r.outcome.lap;
  m.completed = c.number("completed") != 0.0;
  m.lap_time = c.number("lap_time");
  m.average_speed = c.number("average_speed");
  m.path_speed = c.number("path_speed");
  m.path_length = c.number("path_length");
  m.progress = c.number("progress");
  m.position_error_sum = c.number("position_error_sum");
  m.position_error_mean = c.number("position_error_mean");
  m.max_position_error = c.number("max_position_error");
  m.samples = c.count("samples");
  m.off_road_time = c.number("off_road_time");
  m.off_road_count = c.count("off_road_count");
  r.outcome.frames = c.count("frames");
  r.outcome.frames_with_background = c.count("frames_with_background");
  r.outcome.images_received = c.count("images_received");
  r.outcome.mean_pose_age = c.number("mean_pose_age");
  return r;
}

}  // namespace

void StudyNames::add(const CsvTable& table, const std::string& subject,
                     const std::string& condition) {
  conditions_.insert(condition);
  subjects_.insert(subject);
  if (conditions_.size() > kMaxTrialsCsvConditions) {
    throw InputError(table.file().string(), table.line(), "condition",
                     "more than " + std::to_string(kMaxTrialsCsvConditions) + " conditions");
  }
  if (subjects_.size() > kMaxTrialsCsvSubjects) {
    throw InputError(table.file().string(), table.line(), "subject",
                     "more than " + std::to_string(kMaxTrialsCsvSubjects) + " subjects");
  }
}

std::vector<TrialRow> readTrials(const fs::path& file) {
  CsvTable table(file, kMaxTrialsCsvBytes,
                 {"subject", "condition", "practice", "completed", "average_speed",
                  "position_error_sum", "position_error_mean"});
  std::vector<TrialRow> rows;
  StudyNames names;
  while (table.next()) {
    rows.push_back(parseTrialRow(table.cells()));
    names.add(table, rows.back().subject, rows.back().condition);
  }
  return rows;
}

namespace {

// What every trial of a study shares: the protocol's links and display, and
// how fast it runs (a person in real time, modelled operators flat out).
TrialSettings baseTrialSettings(const Protocol& protocol, const StudyOptions& o, bool person) {
  TrialSettings base;
  base.time_limit = protocol.time_limit;
  base.front_link = protocol.front_link;
  base.spir_link = protocol.spir_link;
  base.display_width = protocol.display_width;
  base.display_height = protocol.display_height;
  base.display_rate = protocol.display_rate;
  base.render_width = person ? protocol.display_width : o.model_render_width;
  base.render_height = person ? protocol.display_height : o.model_render_height;
  base.pace = person ? RunPace::kRealTime : RunPace::kAsFastAsPossible;
  base.log_images = protocol.log_images;
  return base;
}

// The trials of a plan, `threads` at once, each writing its log; trials.csv
// is kept current as they finish. A person who quits before a trial starts
// ends the study; the first failure stops it and is rethrown.
class StudyRunner {
 public:
  StudyRunner(const Protocol& protocol, const StudyOptions& o,
              const std::vector<PlannedTrial>& plan,
              const std::vector<OperatorModelParams>& subjects)
      : protocol_(protocol),
        o_(o),
        plan_(plan),
        subjects_(subjects),
        person_(protocol.operators == "person"),
        course_(samples::Course::drivingSchool()),
        base_(baseTrialSettings(protocol, o, person_)),
        rows_(plan.size()),
        first_of_condition_(plan.size(), false),
        last_of_condition_(plan.size(), false) {
    // The study's first measured trial of each condition (its still shows
    // the condition in the report), and each subject's last of each (the
    // questionnaires follow it), in plan order.
    std::set<Condition> seen;
    std::set<std::pair<int, Condition>> seen_after;
    for (std::size_t i = 0; i < plan.size(); ++i) {
      const PlannedTrial& t = plan[i];
      first_of_condition_[i] = !t.practice && seen.insert(t.condition).second;
      const PlannedTrial& back = plan[plan.size() - 1 - i];
      last_of_condition_[plan.size() - 1 - i] =
          !back.practice && seen_after.emplace(back.subject, back.condition).second;
    }
  }

  std::vector<TrialRow> run() {
    const int threads = person_ ? 1 : std::clamp(o_.threads, 1, 64);
    std::vector<std::thread> pool;
    for (int i = 1; i < threads; ++i) pool.emplace_back([this] { work(); });
    work();
    for (std::thread& th : pool) th.join();
    if (failure_) std::rethrow_exception(failure_);
    // In plan order (a person who quit leaves the trials not run out).
    std::vector<TrialRow> ordered;
    for (TrialRow& r : rows_) {
      if (!r.subject.empty()) ordered.push_back(std::move(r));
    }
    return ordered;
  }

 private:
  void work() {
    for (std::size_t i; !stop_ && (i = next_++) < plan_.size();) {
      try {
        runOne(i);
      } catch (...) {
        std::lock_guard lock(mutex_);
        if (!failure_) failure_ = std::current_exception();
        stop_ = true;
      }
    }
  }

  void runOne(std::size_t i) {
    const PlannedTrial& t = plan_[i];
    std::unique_ptr<Operator> op =
        person_ ? o_.person(t.subject)
                : std::make_unique<ModelledOperator>(course_, subjects_[t.subject],
                                                     protocol_.seed + 17ull * t.subject);
    TrialSettings s = base_;
    const std::string name = trialLogName(t);
    s.log = o_.out / "logs" / name;
    if (first_of_condition_[i])
      s.still = o_.out / "stills" / (conditionName(t.condition) + std::string(".png"));
    TrialRow row;
    row.subject = subjectName(t.subject);
    row.condition = conditionName(t.condition);
    row.order = t.order;
    row.repetition = t.repetition;
    row.practice = t.practice;
    row.operator_kind = protocol_.operators;
    row.outcome = runTrial(t, s, *op);
    row.log = "logs/" + name;
    std::lock_guard lock(mutex_);
    if (!row.outcome.started) {  // quit before it began: no row, no more trials
      stop_ = true;
      return;
    }
    rows_[i] = row;
    done_.push_back(row);
    writeTrials(o_.out / "trials.csv", done_);  // kept current, for a long session
    if (o_.on_trial) o_.on_trial(t, row);
    if (row.outcome.quit) stop_ = true;
    if (!stop_ && person_ && o_.questionnaire && last_of_condition_[i]) ask(t);
  }

  // Called with mutex_ held (a person's trials run on one thread).
  void ask(const PlannedTrial& t) {
    std::optional<QuestionnaireAnswers> answers = o_.questionnaire(t);
    if (!answers) {
      stop_ = true;
      return;
    }
    if (const std::string problem = answersProblem(*answers); !problem.empty()) {
      throw std::logic_error("questionnaire: " + problem);
    }
    answers_.push_back(*answers);
    writeQuestionnaires(o_.out / "questionnaires.csv", answers_);
  }

  const Protocol& protocol_;
  const StudyOptions& o_;
  const std::vector<PlannedTrial>& plan_;
  const std::vector<OperatorModelParams>& subjects_;
  const bool person_;
  const samples::Course course_;
  const TrialSettings base_;
  std::vector<TrialRow> rows_;
  std::vector<bool> first_of_condition_;
  std::vector<bool> last_of_condition_;
  std::mutex mutex_;  // rows_, done_, trials.csv and the callback
  std::vector<TrialRow> done_;
  std::vector<QuestionnaireAnswers> answers_;
  std::atomic<std::size_t> next_{0};
  std::atomic<bool> stop_{false};
  std::exception_ptr failure_;
};

}  // namespace

std::vector<TrialRow> runStudy(const Protocol& protocol, const StudyOptions& o) {
  const bool person = protocol.operators == "person";
  if (person && !o.person) throw std::invalid_argument("study: no input for a person");
  if (o.out.empty()) throw std::invalid_argument("study: no output folder");
  if (const std::string refusal = studyBudgetRefusal(protocol); !refusal.empty()) {
    throw std::invalid_argument("study: " + refusal);
  }
  // An earlier study's rows (a person's, say) are never lost unasked.
  const auto is_study = [](const fs::path& dir) {
    return fs::is_directory(dir) &&
           (fs::is_regular_file(dir / "trials.csv") || fs::is_regular_file(dir / "protocol.yaml"));
  };
  if (claimOutput(o.out, o.force, "--out", "a study", is_study)) fs::remove_all(o.out);
  fs::create_directories(o.out / "logs");
  fs::create_directories(o.out / "stills");
  const std::vector<PlannedTrial> plan = planStudy(protocol);
  writeFileAtomically(o.out / "protocol.yaml", toYaml(protocol));
  writeFileAtomically(o.out / "order.csv", orderCsv(plan));
  std::vector<OperatorModelParams> subjects;
  for (int s = 0; s < protocol.subjects && !person; ++s) {
    subjects.push_back(sampleSubject(o.model_means, o.model_spread, protocol.seed, s));
  }
  if (!person) writeFileAtomically(o.out / "operators.csv", paramsCsv(subjects));
  const std::vector<TrialRow> ordered = StudyRunner(protocol, o, plan, subjects).run();
  writeTrials(o.out / "trials.csv", ordered);
  return ordered;
}

}  // namespace spir::study
