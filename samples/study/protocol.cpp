#include "study/protocol.h"

#include "replay/front_view.h"

#include <spir/engine/config.h>
#include <spir/log/link_model.h>
#include <spir/util/file.h>
#include <spir/util/utf8.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>

namespace spir::study {

namespace {

constexpr std::uintmax_t kMaxProtocolBytes = 1 << 20;

[[noreturn]] void fail(const std::string& key, const std::string& problem) {
  throw std::invalid_argument("protocol: " + key + ": " + problem);
}

void onlyKeys(const YAML::Node& node, const std::string& where,
              std::initializer_list<const char*> known) {
  if (!node.IsMap()) fail(where.empty() ? "top level" : where, "expected a mapping");
  for (const auto& entry : node) {
    const std::string name = entry.first.IsScalar() ? entry.first.Scalar() : "?";
    bool found = false;
    for (const char* k : known) found = found || name == k;
    if (!found) fail(where.empty() ? name : where + "." + name, "unknown key");
  }
}

// `where`: the mapping's own key ("display"), for the dotted name in errors.
std::string path(const std::string& where, const char* key) {
  return where.empty() ? key : where + "." + key;
}

template <class T>
void read(const YAML::Node& node, const char* key, T& value, const std::string& where = {}) {
  const YAML::Node v = node[key];
  if (!v.IsDefined()) return;
  if (!v.IsScalar()) fail(path(where, key), "expected a single value");
  try {
    value = v.as<T>();
  } catch (const YAML::Exception&) {
    fail(path(where, key), "not a valid value: '" + v.Scalar() + "'");
  }
}

void readNumber(const YAML::Node& node, const char* key, double& value, double lo, double hi,
                const std::string& where = {}) {
  read(node, key, value, where);
  if (!std::isfinite(value) || value < lo || value > hi) {
    std::ostringstream range;
    range << "must lie in [" << lo << ", " << hi << "]";
    fail(path(where, key), range.str());
  }
}

void readInt(const YAML::Node& node, const char* key, int& value, int lo, int hi,
             const std::string& where = {}) {
  read(node, key, value, where);
  if (value < lo || value > hi) {
    fail(path(where, key), "must lie in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
}

void readPreset(const YAML::Node& node, const char* key, std::string& value) {
  read(node, key, value);
  for (const std::string& known : linkPresetNames()) {
    if (known == value) return;
  }
  fail(key, "unknown link preset '" + value + "'");
}

AxisMapping readInput(const YAML::Node& node) {
  AxisMapping m;
  onlyKeys(
      node, "input",
      {"steering_axis", "throttle_axis", "brake_axis", "pedals", "invert_steering", "deadzone"});
  readInt(node, "steering_axis", m.steering_axis, -1, 63, "input");
  readInt(node, "throttle_axis", m.throttle_axis, -1, 63, "input");
  readInt(node, "brake_axis", m.brake_axis, -1, 63, "input");
  read(node, "pedals", m.pedals, "input");
  read(node, "invert_steering", m.invert_steering, "input");
  readNumber(node, "deadzone", m.deadzone, 0.0, 0.9, "input");
  return m;
}

// The YAML, by the rules every YAML file keeps (no key twice, bounded
// nesting: checkYamlStructure), with refusals as the protocol's.
YAML::Node loadProtocolYaml(const std::string& yaml_text) {
  try {
    checkYamlStructure(yaml_text, "protocol");
  } catch (const ConfigError& e) {
    throw std::invalid_argument("protocol: " + (e.key().empty() ? "" : e.key() + ": ") +
                                e.problem());
  }
  try {
    return YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument("protocol: YAML syntax error at line " +
                                std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

}  // namespace

Protocol parseProtocol(const std::string& yaml_text) {
  const YAML::Node root = loadProtocolYaml(yaml_text);
  Protocol p;
  onlyKeys(
      root, "",
      {"name", "seed", "operators", "subjects", "conditions", "trials_per_condition",
       "practice_laps", "time_limit", "front_link", "spir_link", "display", "log_images", "input"});
  read(root, "name", p.name);
  if (p.name.empty() || p.name.size() > 100 || !isWellFormedUtf8(p.name, false)) {
    fail("name", "must be 1 to 100 bytes of UTF-8 text without control characters");
  }
  read(root, "seed", p.seed);
  read(root, "operators", p.operators);
  if (p.operators != "model" && p.operators != "person") {
    fail("operators", "must be 'model' or 'person'");
  }
  readInt(root, "subjects", p.subjects, 1, kMaxSubjects);
  if (const YAML::Node c = root["conditions"]; c.IsDefined()) {
    if (!c.IsSequence() || c.size() < 1 || c.size() > 4) {
      fail("conditions", "expected a list of 1 to 4 of A, B, C, D");
    }
    p.conditions.clear();
    for (const YAML::Node& item : c) {
      if (!item.IsScalar()) fail("conditions", "expected letters");
      try {
        p.conditions.push_back(samples::conditionFromName(item.Scalar()));
      } catch (const std::invalid_argument& e) {
        fail("conditions", e.what());
      }
      for (std::size_t i = 0; i + 1 < p.conditions.size(); ++i) {
        if (p.conditions[i] == p.conditions.back()) fail("conditions", "a condition repeats");
      }
    }
  }
  readInt(root, "trials_per_condition", p.trials_per_condition, 1, kMaxTrialsPerCondition);
  readInt(root, "practice_laps", p.practice_laps, 0, kMaxTrialsPerCondition);
  readNumber(root, "time_limit", p.time_limit, 1.0, kMaxTimeLimit);
  readPreset(root, "front_link", p.front_link);
  readPreset(root, "spir_link", p.spir_link);
  if (const YAML::Node d = root["display"]; d.IsDefined()) {
    onlyKeys(d, "display", {"width", "height", "rate"});
    readInt(d, "width", p.display_width, 64, 8192, "display");
    readInt(d, "height", p.display_height, 64, 8192, "display");
    readNumber(d, "rate", p.display_rate, 5.0, 240.0, "display");
    if (static_cast<long long>(p.display_width) * p.display_height > samples::kMaxFramePixels) {
      fail("display", std::to_string(p.display_width) + "x" + std::to_string(p.display_height) +
                          " is beyond the frame budget of 7680x4320 pixels");
    }
  }
  read(root, "log_images", p.log_images);
  if (const YAML::Node i = root["input"]; i.IsDefined()) p.input = readInput(i);
  if (const std::string refusal = studyBudgetRefusal(p); !refusal.empty()) {
    throw std::invalid_argument("protocol: " + refusal);
  }
  return p;
}

long long plannedTrialCount(const Protocol& p) {
  const long long per_subject = p.practice_laps + static_cast<long long>(p.trials_per_condition) *
                                                      static_cast<long long>(p.conditions.size());
  return p.subjects * per_subject;
}

namespace {

std::string hours(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f h", seconds / 3600.0);
  return text;
}

}  // namespace

std::string studyBudgetRefusal(const Protocol& p) {
  const long long trials = plannedTrialCount(p);
  const double robot = static_cast<double>(trials) * p.time_limit;
  const double session = static_cast<double>(trials / p.subjects) * p.time_limit;
  std::ostringstream why;
  if (trials > kMaxStudyTrials) {
    why << "subjects x (practice_laps + conditions x trials_per_condition) = " << trials
        << " trials, beyond the budget of " << kMaxStudyTrials
        << ": lower subjects or trials_per_condition";
  } else if (robot > kMaxStudyRobotSeconds) {
    why << trials << " trials x time_limit " << p.time_limit << " s = up to " << hours(robot)
        << " of robot time, beyond the budget of " << hours(kMaxStudyRobotSeconds)
        << ": lower time_limit, subjects or trials_per_condition";
  } else if (p.operators == "person" && session > kMaxPersonSessionSeconds) {
    why << "a person's session of " << trials / p.subjects << " trials x time_limit "
        << p.time_limit << " s = up to " << hours(session) << ", beyond "
        << hours(kMaxPersonSessionSeconds) << ": lower time_limit, practice_laps or "
        << "trials_per_condition";
  }
  return why.str();
}

std::string describeWorkload(const Protocol& p) {
  const long long trials = plannedTrialCount(p);
  std::ostringstream text;
  text << trials << " trials (" << p.subjects << " subjects x (" << p.practice_laps
       << " practice + " << p.conditions.size() << " conditions x " << p.trials_per_condition
       << ")); each lap ends by time_limit " << p.time_limit << " s: at most "
       << hours(static_cast<double>(trials) * p.time_limit) << " of robot time, "
       << hours(static_cast<double>(trials / p.subjects) * p.time_limit) << " per subject";
  return text.str();
}

Protocol loadProtocol(const std::filesystem::path& file) {
  const std::string text = readBoundedFile(file, kMaxProtocolBytes);
  try {
    return parseProtocol(text);
  } catch (const std::invalid_argument& e) {
    throw InputError(file.string(), 0, "", e.what());
  }
}

std::string toYaml(const Protocol& p) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << p.name;
  out << YAML::Key << "seed" << YAML::Value << p.seed;
  out << YAML::Key << "operators" << YAML::Value << p.operators;
  out << YAML::Key << "subjects" << YAML::Value << p.subjects;
  out << YAML::Key << "conditions" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (Condition c : p.conditions) out << conditionName(c);
  out << YAML::EndSeq;
  out << YAML::Key << "trials_per_condition" << YAML::Value << p.trials_per_condition;
  out << YAML::Key << "practice_laps" << YAML::Value << p.practice_laps;
  out << YAML::Key << "time_limit" << YAML::Value << p.time_limit;
  out << YAML::Key << "front_link" << YAML::Value << p.front_link;
  out << YAML::Key << "spir_link" << YAML::Value << p.spir_link;
  out << YAML::Key << "display" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "width" << YAML::Value << p.display_width;
  out << YAML::Key << "height" << YAML::Value << p.display_height;
  out << YAML::Key << "rate" << YAML::Value << p.display_rate << YAML::EndMap;
  out << YAML::Key << "log_images" << YAML::Value << p.log_images;
  const AxisMapping& m = p.input;
  out << YAML::Key << "input" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "steering_axis" << YAML::Value << m.steering_axis;
  out << YAML::Key << "throttle_axis" << YAML::Value << m.throttle_axis;
  out << YAML::Key << "brake_axis" << YAML::Value << m.brake_axis;
  out << YAML::Key << "pedals" << YAML::Value << m.pedals;
  out << YAML::Key << "invert_steering" << YAML::Value << m.invert_steering;
  out << YAML::Key << "deadzone" << YAML::Value << m.deadzone << YAML::EndMap;
  out << YAML::EndMap;
  return std::string(out.c_str()) + "\n";
}

std::vector<std::vector<int>> balancedLatinSquare(int k) {
  if (k < 1) throw std::invalid_argument("a Latin square needs at least one condition");
  std::vector<int> first;  // 0, 1, k-1, 2, k-2, ...
  for (int j = 0, lo = 1, hi = k - 1; j < k; ++j) {
    first.push_back(j == 0 ? 0 : (j % 2 == 1 ? lo++ : hi--));
  }
  std::vector<std::vector<int>> rows;
  for (int r = 0; r < k; ++r) {
    std::vector<int> row;
    for (int c : first) row.push_back((c + r) % k);
    rows.push_back(row);
  }
  if (k % 2 == 1) {
    for (int r = 0; r < k; ++r) rows.emplace_back(rows[r].rbegin(), rows[r].rend());
  }
  return rows;
}

std::string subjectName(int subject) {
  std::string name = std::to_string(subject + 1);
  name.insert(name.begin(), 'S');  // "S" + ... trips GCC 12's -Wrestrict at -O3
  return name;
}

std::vector<PlannedTrial> planStudy(const Protocol& p) {
  const std::vector<std::vector<int>> square =
      balancedLatinSquare(static_cast<int>(p.conditions.size()));
  std::vector<PlannedTrial> plan;
  for (int s = 0; s < p.subjects; ++s) {
    const int row = s % static_cast<int>(square.size());
    std::vector<int> repetitions(p.conditions.size(), 0);
    const int measured = p.trials_per_condition * static_cast<int>(p.conditions.size());
    for (int i = 0; i < p.practice_laps + measured; ++i) {
      const bool practice = i < p.practice_laps;
      const int slot = practice ? i : i - p.practice_laps;
      const int c = square[row][slot % square[row].size()];
      PlannedTrial t;
      t.subject = s;
      t.order = i + 1;
      t.condition = p.conditions[c];
      t.practice = practice;
      t.repetition = practice ? 0 : ++repetitions[c];
      t.square_row = row;
      // One seed per trial, from the study's, the subject and the place.
      t.seed = p.seed * 1'000'003ull + static_cast<std::uint64_t>(s) * 1009ull +
               static_cast<std::uint64_t>(i) + 1;
      plan.push_back(t);
    }
  }
  return plan;
}

}  // namespace spir::study
