#include "spir/log/log.h"
#include "spir/log/mcap_log.h"

#include "spir/engine/yaml_field.h"
#include "spir/util/csv.h"
#include "spir/util/file.h"
#include "spir/util/utf8.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <charconv>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace spir {

namespace fs = std::filesystem;

namespace {

constexpr const char* kImagesHeader = "id,stamp,file,x,y,z,roll,pitch,yaw";
constexpr const char* kPosesHeader = "stamp,x,y,z,roll,pitch,yaw,speed,steering,yaw_rate";
constexpr const char* kCentreHeader = "x,y";
constexpr const char* kCommandsHeader = "stamp,speed,steering";

// Text from a log, quoted in a message: at most a bounded prefix of it.
std::string quote(const std::string& text) {
  constexpr std::size_t kMax = 80;
  return "'" + (text.size() <= kMax ? text : text.substr(0, kMax) + "...") + "'";
}

// A file the log names must be a regular file of bounded size.
// (spir/util/file.h's rules; the error names the line that named the file).
void checkFile(const fs::path& path, std::uintmax_t max_bytes, const fs::path& named_in, int line) {
  try {
    checkBoundedFile(path, max_bytes);
  } catch (const InputError& e) {
    const std::string what = named_in == path ? "the file" : quote(path.string());
    const bool missing = e.problem() == "no such file";
    throw LogError(named_in, line, what + (missing ? " is missing" : ": " + e.problem()));
  }
}

// A path the log gives, resolved inside the log directory: relative, and
// not leaving it (by '..' or by a symbolic link).
fs::path insideLog(const fs::path& dir, const std::string& relative, const fs::path& named_in,
                   int line) {
  const fs::path given(relative);
  if (relative.empty() || given.is_absolute()) {
    throw LogError(named_in, line, "expected a path relative to the log, got " + quote(relative));
  }
  if (!isInsideFolder(dir / given, dir)) {
    throw LogError(named_in, line, "path " + quote(relative) + " leaves the log directory");
  }
  return dir / given;
}

// One CSV file read line by line; every error names the file and line.
class CsvReader {
 public:
  CsvReader(fs::path path, const char* header) : path_(std::move(path)) {
    checkFile(path_, kMaxLogCsvBytes, path_, 0);
    in_.open(path_);
    if (!in_) throw LogError(path_, 0, "cannot open");
    skipByteOrderMark(in_);
    std::string first;
    if (!std::getline(in_, first))
      fail("empty file; expected the header '" + std::string(header) + "'");
    line_ = 1;
    strip(first);
    if (first != header) {
      fail("header is " + quote(first) + ", expected '" + std::string(header) + "'");
    }
    names_ = splitCsvLine(first);
  }

  // The next non-empty row's fields, or false at the end.
  bool next() {
    std::string text;
    while (std::getline(in_, text)) {
      ++line_;
      if (text.size() > kMaxLogLine) {
        fail("line longer than " + std::to_string(kMaxLogLine) + " characters");
      }
      strip(text);
      if (text.empty()) continue;
      fields_ = splitCsvLine(text);
      if (fields_.size() != names_.size()) {
        fail("expected " + std::to_string(names_.size()) + " columns, got " +
             std::to_string(fields_.size()));
      }
      return true;
    }
    return false;
  }

  double number(std::size_t column) const {
    const std::string& s = fields_[column];
    double value = 0.0;
    const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (error != std::errc() || end != s.data() + s.size()) {
      fail("column '" + names_[column] + "': expected a number, got " + quote(s));
    }
    if (!std::isfinite(value)) fail("column '" + names_[column] + "': must be finite");
    return value;
  }

  std::uint64_t integer(std::size_t column) const {
    const std::string& s = fields_[column];
    std::uint64_t value = 0;
    const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (error != std::errc() || end != s.data() + s.size()) {
      fail("column '" + names_[column] + "': expected a non-negative integer, got " + quote(s));
    }
    return value;
  }

  const std::string& text(std::size_t column) const { return fields_[column]; }
  const fs::path& path() const { return path_; }
  int line() const { return line_; }

  [[noreturn]] void fail(const std::string& problem) const {
    throw LogError(path_, line_, problem);
  }

 private:
  static void strip(std::string& s) {
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
  }

  fs::path path_;
  std::ifstream in_;
  int line_ = 0;
  std::vector<std::string> names_;
  std::vector<std::string> fields_;
};

Pose3 poseFrom(const CsvReader& csv, std::size_t first) {
  const Pose3 pose =
      poseFromXyzRpy({csv.number(first), csv.number(first + 1), csv.number(first + 2)},
                     {csv.number(first + 3), csv.number(first + 4), csv.number(first + 5)});
  // Finite is not enough: 1e308 poisons every metric it reaches.
  if (const PoseDefect d = checkPose(pose); d != PoseDefect::kNone) {
    csv.fail(std::string("pose: ") + toString(d));
  }
  return pose;
}

void writePose(std::ostream& out, const Pose3& pose) {
  const Eigen::Vector3d t = pose.translation();
  const Eigen::Vector3d rpy = rpyOf(pose.linear());
  char text[160];
  std::snprintf(text, sizeof text, "%.12g,%.12g,%.12g,%.12g,%.12g,%.12g", t.x(), t.y(), t.z(),
                rpy.x(), rpy.y(), rpy.z());
  out << text;
}

std::string stampText(RobotTime stamp) {
  char text[40];
  std::snprintf(text, sizeof text, "%.6f", toSeconds(stamp));
  return text;
}

// The manifest's value for `key`, a string; errors name the manifest.
std::string manifestString(const YAML::Node& root, const fs::path& file, const char* key) {
  const YAML::Node node = root[key];
  if (!node.IsDefined() || node.IsNull())
    throw LogError(file, 0, std::string("missing key '") + key + "'");
  if (!node.IsScalar())
    throw LogError(file, node.Mark().line + 1, std::string("'") + key + "' must be a string");
  return node.Scalar();
}

// A file the manifest names under `key`, inside the log directory.
fs::path logFile(const YAML::Node& manifest, const fs::path& manifest_path, const fs::path& dir,
                 const char* key) {
  return insideLog(dir, manifestString(manifest, manifest_path, key), manifest_path,
                   manifest[key].Mark().line + 1);
}

// One of the log's YAML files, by the rules every YAML file keeps (the
// engine's: no key twice anywhere, nesting within the reader's limit).
YAML::Node loadLogYaml(const fs::path& file) {
  const std::string text = readBoundedFile(file, kMaxLogYamlBytes);
  try {
    YAML::Node node = detail::loadYaml(text, file.string());
    detail::checkNoDuplicateKeys(node, file.string(), "");
    return node;
  } catch (const ConfigError& e) {
    throw LogError(file, 0, e.key().empty() ? e.problem() : e.key() + ": " + e.problem());
  }
}

// The files robot.yaml names (camera_info, mesh, urdf) are the log's too.
void confineRobotPaths(const fs::path& robot_path, const fs::path& dir) {
  const YAML::Node robot = loadLogYaml(robot_path);
  if (!robot.IsMap()) return;  // the description's own parser says what is wrong
  for (const char* key : {"camera_info", "mesh", "urdf"}) {
    // A file is named by a scalar, or (a mesh) by the mapping form's `file`.
    YAML::Node node = robot[key];
    if (node.IsDefined() && node.IsMap()) node = node["file"];
    if (node.IsDefined() && node.IsScalar()) {
      const fs::path file = insideLog(dir, node.Scalar(), robot_path, node.Mark().line + 1);
      if (fs::exists(file)) checkFile(file, kMaxLogCsvBytes, robot_path, node.Mark().line + 1);
    }
  }
}

// Version 2's commands.csv and command delay, both optional.
void readCommands(const YAML::Node& manifest, const fs::path& manifest_path, Log& log) {
  if (manifest["command_delay"].IsDefined()) {
    const std::string text = manifestString(manifest, manifest_path, "command_delay");
    double delay = -1.0;
    const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), delay);
    if (error != std::errc() || end != text.data() + text.size() || !(delay >= 0.0) ||
        delay > 60.0) {
      throw LogError(manifest_path, manifest["command_delay"].Mark().line + 1,
                     "command_delay: expected seconds in [0, 60], got '" + text + "'");
    }
    log.command_delay = Seconds(delay);
  }
  if (!manifest["commands"].IsDefined()) return;
  CsvReader csv(logFile(manifest, manifest_path, log.dir, "commands"), kCommandsHeader);
  while (csv.next()) {
    const OperatorCommand command{stationTime(csv.number(0)), csv.number(1), csv.number(2)};
    if (!log.commands.empty() && command.stamp <= log.commands.back().stamp) {
      csv.fail("stamp must increase");
    }
    log.commands.push_back(command);
  }
}

}  // namespace

LogError::LogError(fs::path file, int line, const std::string& problem)
    : InputError(file.string(), line, "", problem), file_(std::move(file)) {}

namespace {

// manifest.yaml: a mapping without repeated keys, format spir-log, a known
// version; the log's version and source are taken from it.
YAML::Node readManifest(const fs::path& dir, const fs::path& manifest_path, Log& log) {
  if (!fs::is_regular_file(manifest_path)) {
    throw LogError(manifest_path, 0, "not found: is '" + dir.string() + "' a spir log?");
  }
  checkFile(manifest_path, kMaxLogYamlBytes, manifest_path, 0);
  const YAML::Node manifest = loadLogYaml(manifest_path);
  if (!manifest.IsMap()) throw LogError(manifest_path, 1, "expected a mapping");
  if (manifestString(manifest, manifest_path, "format") != "spir-log") {
    throw LogError(manifest_path, manifest["format"].Mark().line + 1, "format must be 'spir-log'");
  }
  const std::string version = manifestString(manifest, manifest_path, "version");
  if (version != "1" && version != "2") {
    throw LogError(manifest_path, manifest["version"].Mark().line + 1,
                   "unknown version '" + version + "' (this reader knows versions 1 and 2)");
  }
  log.version = version == "1" ? 1 : 2;
  if (manifest["source"].IsDefined())
    log.source = manifestString(manifest, manifest_path, "source");
  return manifest;
}

// robot.yaml (its mesh, URDF and camera_info kept inside the log) and
// camera.yaml.
void readRobotAndCamera(const YAML::Node& manifest, const fs::path& manifest_path, Log& log) {
  const fs::path robot_path = logFile(manifest, manifest_path, log.dir, "robot");
  checkFile(robot_path, kMaxLogYamlBytes, manifest_path, manifest["robot"].Mark().line + 1);
  confineRobotPaths(robot_path, log.dir);
  // A refusal in the file itself reads "robot.yaml: key: problem", once.
  const auto problem = [](const ConfigError& e, const fs::path& file) {
    if (e.source() != file.string()) return std::string(e.what());
    return e.key().empty() ? e.problem() : e.key() + ": " + e.problem();
  };
  try {
    log.robot = loadRobotDescription(robot_path);
    log.robot.confined_to = log.dir;
  } catch (const ConfigError& e) {
    throw LogError(robot_path, 0, problem(e, robot_path));
  }
  const fs::path camera_path = logFile(manifest, manifest_path, log.dir, "camera");
  checkFile(camera_path, kMaxLogYamlBytes, manifest_path, manifest["camera"].Mark().line + 1);
  try {
    log.camera = loadCameraInfo(camera_path);
  } catch (const ConfigError& e) {
    throw LogError(camera_path, 0, problem(e, camera_path));
  }
}

// images.csv: ids and stamps increasing, each file present, bounded and
// inside the log.
void readImages(const YAML::Node& manifest, const fs::path& manifest_path, Log& log) {
  CsvReader csv(logFile(manifest, manifest_path, log.dir, "images"), kImagesHeader);
  while (csv.next()) {
    LogImage image;
    image.id = csv.integer(0);
    image.stamp = robotTime(csv.number(1));
    image.file = insideLog(log.dir, csv.text(2), csv.path(), csv.line());
    if (!fs::exists(image.file)) csv.fail("image " + quote(csv.text(2)) + " is missing");
    checkFile(image.file, kMaxLogImageBytes, csv.path(), csv.line());
    image.world_T_robot = poseFrom(csv, 3);
    if (!log.images.empty()) {
      if (image.id <= log.images.back().id) csv.fail("id must increase");
      if (image.stamp <= log.images.back().stamp) csv.fail("stamp must increase");
    }
    log.images.push_back(std::move(image));
  }
}

// poses.csv: at least one row, stamps increasing.
void readPoses(const YAML::Node& manifest, const fs::path& manifest_path, Log& log) {
  CsvReader csv(logFile(manifest, manifest_path, log.dir, "poses"), kPosesHeader);
  while (csv.next()) {
    RobotState state;
    state.stamp = robotTime(csv.number(0));
    state.world_T_robot = poseFrom(csv, 1);
    state.speed = csv.number(7);
    state.steering = csv.number(8);
    state.yaw_rate = csv.number(9);
    if (!log.poses.empty() && state.stamp <= log.poses.back().stamp)
      csv.fail("stamp must increase");
    log.poses.push_back(state);
  }
  if (log.poses.empty()) csv.fail("no pose rows");
}

// centre_line.csv, when the manifest names one: at least 2 points.
void readCentreLine(const YAML::Node& manifest, const fs::path& manifest_path, Log& log) {
  if (!manifest["centre_line"].IsDefined()) return;
  CsvReader csv(logFile(manifest, manifest_path, log.dir, "centre_line"), kCentreHeader);
  while (csv.next()) log.centre_line.emplace_back(csv.number(0), csv.number(1));
  if (log.centre_line.size() < 2) csv.fail("a centre line needs at least 2 points");
}

}  // namespace

Log readLog(const fs::path& dir) {
  if (isMcapPath(dir)) return readMcapLog(dir);
  Log log;
  log.dir = dir;
  const fs::path manifest_path = dir / "manifest.yaml";
  const YAML::Node manifest = readManifest(dir, manifest_path, log);
  readRobotAndCamera(manifest, manifest_path, log);
  readImages(manifest, manifest_path, log);
  readPoses(manifest, manifest_path, log);
  readCentreLine(manifest, manifest_path, log);
  if (log.version >= 2) readCommands(manifest, manifest_path, log);
  return log;
}

RobotState truthAt(const std::vector<RobotState>& states, RobotTime t) {
  if (states.empty()) throw std::invalid_argument("truthAt: no states");
  const auto after = std::lower_bound(states.begin(), states.end(), t,
                                      [](const RobotState& s, RobotTime x) { return s.stamp < x; });
  if (after == states.begin()) return states.front();
  if (after == states.end()) return states.back();
  return interpolateState(*(after - 1), *after, t);
}

std::vector<std::uint8_t> readImageBytes(const LogImage& image) {
  if (image.load) return image.load();
  checkFile(image.file, kMaxLogImageBytes, image.file, 0);
  std::ifstream in(image.file, std::ios::binary);
  if (!in) throw LogError(image.file, 0, "cannot open");
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (bytes.empty()) throw LogError(image.file, 0, "empty file");
  return bytes;
}

LogWriter::LogWriter(const fs::path& dir, const RobotDescription& robot, const CameraModel& camera,
                     const std::string& source, bool with_centre_line,
                     std::optional<Seconds> command_delay)
    : dir_(dir), with_centre_line_(with_centre_line) {
  fs::create_directories(dir_ / "images");
  {
    std::ofstream out(dir_ / "robot.yaml");
    out << toRobotDescriptionYaml(robot, "camera.yaml");
    if (!out) throw LogError(dir_ / "robot.yaml", 0, "cannot write");
  }
  saveCameraInfo(dir_ / "camera.yaml", camera, "onboard");
  {
    YAML::Emitter yaml;
    yaml << YAML::BeginMap << YAML::Key << "format" << YAML::Value << "spir-log" << YAML::Key
         << "version" << YAML::Value << kLogFormatVersion << YAML::Key << "source" << YAML::Value
         << source << YAML::Key << "robot" << YAML::Value << "robot.yaml" << YAML::Key << "camera"
         << YAML::Value << "camera.yaml" << YAML::Key << "images" << YAML::Value << "images.csv"
         << YAML::Key << "poses" << YAML::Value << "poses.csv" << YAML::Key << "commands"
         << YAML::Value << "commands.csv";
    if (command_delay)
      yaml << YAML::Key << "command_delay" << YAML::Value << command_delay->count();
    if (with_centre_line) yaml << YAML::Key << "centre_line" << YAML::Value << "centre_line.csv";
    yaml << YAML::EndMap;
    std::ofstream out(dir_ / "manifest.yaml");
    out << yaml.c_str() << "\n";
    if (!out) throw LogError(dir_ / "manifest.yaml", 0, "cannot write");
  }
  images_.open(dir_ / "images.csv");
  poses_.open(dir_ / "poses.csv");
  commands_.open(dir_ / "commands.csv");
  if (!images_ || !poses_ || !commands_) throw LogError(dir_, 0, "cannot create the CSV files");
  images_ << kImagesHeader << "\n";
  poses_ << kPosesHeader << "\n";
  commands_ << kCommandsHeader << "\n";
}

LogWriter::~LogWriter() {
  try {
    close();
  } catch (const std::exception&) {
    // Destructors must not throw; an explicit close() reports the problem.
  }
}

std::uint64_t LogWriter::addImage(RobotTime stamp, const std::vector<std::uint8_t>& jpeg,
                                  const Pose3& world_T_robot) {
  const std::uint64_t id = next_id_++;
  char name[32];
  std::snprintf(name, sizeof name, "images/%06" PRIu64 ".jpg", id);
  std::ofstream out(dir_ / name, std::ios::binary);
  out.write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
  if (!out) throw LogError(dir_ / name, 0, "cannot write");
  images_ << id << ',' << stampText(stamp) << ',' << name << ',';
  writePose(images_, world_T_robot);
  images_ << '\n';
  return id;
}

void LogWriter::addPose(const RobotState& state) {
  poses_ << stampText(state.stamp) << ',';
  writePose(poses_, state.world_T_robot);
  char text[96];
  std::snprintf(text, sizeof text, ",%.9g,%.9g,%.9g\n", state.speed, state.steering,
                state.yaw_rate);
  poses_ << text;
}

void LogWriter::addCommand(const OperatorCommand& command) {
  char text[96];
  std::snprintf(text, sizeof text, "%.6f,%.9g,%.9g\n", toSeconds(command.stamp), command.speed,
                command.steering);
  commands_ << text;
}

void LogWriter::setCentreLine(const std::vector<Eigen::Vector2d>& points) {
  if (!with_centre_line_) throw std::logic_error("LogWriter: constructed without a centre line");
  std::ofstream out(dir_ / "centre_line.csv");
  out << kCentreHeader << "\n";
  char text[64];
  for (const Eigen::Vector2d& p : points) {
    std::snprintf(text, sizeof text, "%.6f,%.6f\n", p.x(), p.y());
    out << text;
  }
  if (!out) throw LogError(dir_ / "centre_line.csv", 0, "cannot write");
  wrote_centre_line_ = true;
}

void LogWriter::close() {
  if (images_.is_open()) {
    images_.close();
    poses_.close();
    commands_.close();
    if (images_.fail() || poses_.fail() || commands_.fail())
      throw LogError(dir_, 0, "cannot finish the CSV files");
    if (with_centre_line_ && !wrote_centre_line_) {
      throw LogError(dir_ / "centre_line.csv", 0, "the manifest names a centre line; none was set");
    }
  }
}

}  // namespace spir
