#include "study/study.h"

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
      << letter(t.condition) << ',' << t.repetition << ',' << (t.practice ? 1 : 0) << '\n';
  }
  return s.str();
}

}  // namespace

std::string trialLogName(const PlannedTrial& t) {
  char name[64];
  std::snprintf(name, sizeof name, "%s_%02d_%s%s", subjectName(t.subject).c_str(), t.order,
                letter(t.condition), t.practice ? "_practice" : "");
  return name;
}

void writeTrials(const fs::path& file, const std::vector<TrialRow>& rows) {
  std::string text;
  for (const std::string& c : kTrialsCsvColumns) text += (text.empty() ? "" : ",") + c;
  text += '\n';
  for (const TrialRow& r : rows) text += formatRow(r) + '\n';
  writeFileAtomically(file, text);
}

std::vector<TrialRow> readTrials(const fs::path& file) {
  checkBoundedFile(file, kMaxTrialsCsvBytes);
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot read");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(file.string() + ": empty");
  const std::vector<std::string> header = splitCsvLine(line);
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < header.size(); ++i) index[header[i]] = i;
  for (const char* needed : {"subject", "condition", "practice", "completed", "average_speed",
                             "position_error_sum", "position_error_mean"}) {
    if (!index.count(needed)) {
      throw std::runtime_error(file.string() + ":1: no column '" + needed + "'");
    }
  }
  std::vector<TrialRow> rows;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = splitCsvLine(line);
    const auto text = [&](const std::string& column) -> std::string {
      const auto it = index.find(column);
      if (it == index.end()) return "";
      if (it->second >= cells.size()) {
        throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": column '" +
                                 column + "' missing");
      }
      return cells[it->second];
    };
    const auto number_of = [&](const std::string& column) {
      const std::string t = text(column);
      if (t.empty()) return 0.0;
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(t, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != t.size() || !std::isfinite(v) || std::abs(v) > kMaxTrialsCsvValue) {
        throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": column '" +
                                 column + "': not a number within +-1e12: '" + t + "'");
      }
      return v;
    };
    const auto count_of = [&](const std::string& column) {  // a whole number of things
      const double v = number_of(column);
      if (v < 0.0 || v > 1e9 || v != std::floor(v)) {
        throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": column '" +
                                 column + "': not a whole number in [0, 1e9]");
      }
      return static_cast<int>(v);
    };
    const auto name_of = [&](const std::string& column) {  // text that goes into reports
      const std::string t = text(column);
      if (t.size() > 200 || !isWellFormedUtf8(t, false)) {
        throw std::runtime_error(file.string() + ":" + std::to_string(number) + ": column '" +
                                 column +
                                 "': not UTF-8 text of at most 200 bytes without "
                                 "control characters");
      }
      return t;
    };
    TrialRow r;
    r.subject = name_of("subject");
    r.condition = name_of("condition");
    if (r.subject.empty() || r.condition.empty()) {
      throw std::runtime_error(file.string() + ":" + std::to_string(number) +
                               ": subject and condition must not be empty");
    }
    r.order = count_of("order");
    r.repetition = count_of("repetition");
    r.practice = number_of("practice") != 0.0;
    r.operator_kind = name_of("operator");
    r.log = name_of("log");
    LapMeasures& m = r.outcome.lap;
    m.completed = number_of("completed") != 0.0;
    m.lap_time = number_of("lap_time");
    m.average_speed = number_of("average_speed");
    m.path_speed = number_of("path_speed");
    m.path_length = number_of("path_length");
    m.progress = number_of("progress");
    m.position_error_sum = number_of("position_error_sum");
    m.position_error_mean = number_of("position_error_mean");
    m.max_position_error = number_of("max_position_error");
    m.samples = count_of("samples");
    m.off_road_time = number_of("off_road_time");
    m.off_road_count = count_of("off_road_count");
    r.outcome.frames = count_of("frames");
    r.outcome.frames_with_background = count_of("frames_with_background");
    r.outcome.images_received = count_of("images_received");
    r.outcome.mean_pose_age = number_of("mean_pose_age");
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<TrialRow> runStudy(const Protocol& protocol, const StudyOptions& o) {
  const bool person = protocol.operators == "person";
  if (person && !o.person) throw std::invalid_argument("study: no input for a person");
  if (o.out.empty()) throw std::invalid_argument("study: no output folder");
  fs::create_directories(o.out / "logs");
  const std::vector<PlannedTrial> plan = planStudy(protocol);
  writeFileAtomically(o.out / "protocol.yaml", toYaml(protocol));
  writeFileAtomically(o.out / "order.csv", orderCsv(plan));

  const samples::Course course = samples::Course::drivingSchool();
  std::vector<OperatorModelParams> subjects;
  for (int s = 0; s < protocol.subjects && !person; ++s) {
    subjects.push_back(sampleSubject(o.model_means, o.model_spread, protocol.seed, s));
  }
  if (!person) writeFileAtomically(o.out / "operators.csv", paramsCsv(subjects));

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

  std::vector<TrialRow> rows(plan.size());
  std::mutex mutex;  // rows' file and the callback
  std::vector<TrialRow> done;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::exception_ptr failure;
  const auto worker = [&] {
    for (std::size_t i; !stop && (i = next++) < plan.size();) {
      const PlannedTrial& t = plan[i];
      try {
        std::unique_ptr<Operator> op;
        if (person) {
          op = o.person(t.subject);
        } else {
          op = std::make_unique<ModelledOperator>(course, subjects[t.subject],
                                                  protocol.seed + 17ull * t.subject);
        }
        TrialSettings s = base;
        const std::string name = trialLogName(t);
        s.log = o.out / "logs" / name;
        TrialRow row;
        row.subject = subjectName(t.subject);
        row.condition = letter(t.condition);
        row.order = t.order;
        row.repetition = t.repetition;
        row.practice = t.practice;
        row.operator_kind = protocol.operators;
        row.outcome = runTrial(t, s, *op);
        row.log = "logs/" + name;
        std::lock_guard lock(mutex);
        if (!row.outcome.started) {  // quit before it began: no row, no more trials
          stop = true;
          continue;
        }
        rows[i] = row;
        done.push_back(row);
        writeTrials(o.out / "trials.csv", done);  // kept current, for a long session
        if (o.on_trial) o.on_trial(t, row);
        if (row.outcome.quit) stop = true;
      } catch (...) {
        std::lock_guard lock(mutex);
        if (!failure) failure = std::current_exception();
        stop = true;
      }
    }
  };
  const int threads = person ? 1 : std::clamp(o.threads, 1, 64);
  std::vector<std::thread> pool;
  for (int i = 1; i < threads; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& th : pool) th.join();
  if (failure) std::rethrow_exception(failure);
  // In plan order (a person who quit leaves the trials not run out).
  std::vector<TrialRow> ordered;
  for (TrialRow& r : rows) {
    if (!r.subject.empty()) ordered.push_back(std::move(r));
  }
  writeTrials(o.out / "trials.csv", ordered);
  return ordered;
}

}  // namespace spir::study
