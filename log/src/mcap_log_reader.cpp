// readMcapLog: a spir session from its own rows, a ROS 2 recording from its
// ROS 2 messages (see mcap_log.h).
#include "mcap_log_internal.h"

#include <spir/engine/config.h>
#include <spir/engine/robot_file.h>
#include <spir/log/mcap.h>
#include <spir/log/ros2_robot.h>
#include <spir/util/utf8.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>

namespace spir {

using mcap_log::Json;

McapTopics defaultMcapTopics() {
  return {"/odom",      "/camera/image_raw/compressed", "/camera/camera_info",
          "/tf_static", "/robot_description",           "/cmd_vel"};
}

void addMcapTopic(const std::string& option, McapTopics& topics) {
  const std::size_t eq = option.find('=');
  const std::string role = option.substr(0, eq);
  const std::string topic = eq == std::string::npos ? "" : option.substr(eq + 1);
  std::map<std::string, std::string*> roles{{"odom", &topics.odometry},
                                            {"image", &topics.image},
                                            {"camera_info", &topics.camera_info},
                                            {"tf_static", &topics.tf_static},
                                            {"robot_description", &topics.robot_description},
                                            {"cmd_vel", &topics.commands}};
  const auto it = roles.find(role);
  if (it == roles.end() || topic.empty() || !isWellFormedUtf8(topic, false)) {
    throw std::invalid_argument("--topic '" + option +
                                "': expected ROLE=TOPIC with ROLE one of odom, image, camera_info, "
                                "tf_static, robot_description, cmd_vel");
  }
  *it->second = topic;
}

bool isMcapPath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".mcap";
}

bool isSpirLog(const std::filesystem::path& path) {
  if (std::filesystem::is_directory(path)) {
    return std::filesystem::is_regular_file(path / "manifest.yaml");
  }
  if (!std::filesystem::is_regular_file(path) || !isMcapPath(path)) return false;
  char magic[mcap::kMagic.size()] = {};
  std::ifstream(path, std::ios::binary).read(magic, sizeof magic);
  return std::string_view(magic, sizeof magic) == mcap::kMagic;
}

namespace {

class McapLogReader {
 public:
  McapLogReader(const std::filesystem::path& file, const McapReadOptions& options)
      : file_(file), options_(options), reader_(std::make_shared<mcap::Reader>(file)) {
    log_.dir = file;
  }
  Log read();

 private:
  [[noreturn]] void fail(const std::string& problem) const { throw LogError(file_, 0, problem); }
  const mcap::Metadata* spirMetadata() const;
  std::optional<std::uint16_t> channelFor(const std::string& wanted, const std::string& fallback,
                                          std::initializer_list<std::string_view> types,
                                          const char* role, bool by_name_only = false) const;
  void readSpirSession(const mcap::Metadata& metadata);
  void readSessionMetadata(const mcap::Metadata& metadata);
  std::vector<LogImage> readSessionRows(bool images_by_index);
  RobotState poseRow(std::string_view data) const;
  LogImage imageRow(std::string_view data) const;
  OperatorCommand commandRow(std::string_view data) const;
  void attachImages(std::vector<LogImage> jpegs, bool by_index);
  void readCentreLine();
  void readRosRecording();
  std::string attachment(const std::string& name) const;
  std::uint16_t checkedSchema(const mcap::Channel& channel) const;
  Json row(std::string_view data, const std::string& topic) const;
  LogImage imageAt(const mcap::MessageView& m, const mcap::Reader::Location& at,
                   std::string* frame);
  std::vector<LogImage> indexedImages(const std::vector<mcap::Reader::IndexedMessage>& index) const;
  void onCameraInfo(std::string_view data);
  void takeCamera();
  void readRosMessages(std::string& urdf);
  void describeRobot(const std::string& urdf);
  void placeImages();
  void checkOrder() const;
  void refuse(const std::string& reason) { ++log_.refused[reason]; }

  std::filesystem::path file_;
  McapReadOptions options_;
  std::shared_ptr<mcap::Reader> reader_;
  Log log_;
  std::optional<std::uint16_t> odometry_, image_, camera_info_, tf_static_, description_, commands_;
  ros2::TransformTree transforms_;
  std::vector<ros2::Odometry> odometry_messages_;
  std::vector<std::pair<ros2::Twist, double>> command_messages_;  // with their stamps (s)
  std::string base_frame_ = mcap_log::kBaseFrame;
  std::string camera_frame_;
  std::uint64_t camera_infos_ = 0;  // camera_info messages seen
  std::optional<CameraModel> camera_from_info_;
  std::string camera_refused_;
};

const mcap::Metadata* McapLogReader::spirMetadata() const {
  for (const mcap::Metadata& m : reader_->metadata()) {
    const auto format = m.values.find("format");
    if (m.name == mcap_log::kMetadataName && format != m.values.end() &&
        format->second == "spir-log") {
      return &m;
    }
  }
  return nullptr;
}

std::optional<std::uint16_t> McapLogReader::channelFor(
    const std::string& wanted, const std::string& fallback,
    std::initializer_list<std::string_view> types, const char* role, bool by_name_only) const {
  std::vector<const mcap::Channel*> typed;
  std::string names;
  for (const auto& [id, channel] : reader_->channels()) {
    const auto schema = reader_->schemas().find(channel.schema_id);
    if (schema == reader_->schemas().end()) continue;
    if (std::find(types.begin(), types.end(), schema->second.name) == types.end()) continue;
    if (channel.message_encoding != "cdr") continue;
    typed.push_back(&channel);
    names += (names.empty() ? "" : ", ") + channel.topic;
  }
  const std::string& name = wanted.empty() ? fallback : wanted;
  for (const mcap::Channel* c : typed) {
    if (c->topic == name) return checkedSchema(*c);
  }
  const std::string type(*types.begin());
  if (!wanted.empty()) {
    fail("no " + type + " topic '" + wanted + "' (--topic " + role + "=): the file's are " +
         (names.empty() ? "none" : names));
  }
  if (by_name_only) return std::nullopt;  // a common type (String, TFMessage): by name only
  if (typed.size() == 1) return checkedSchema(*typed[0]);
  if (typed.size() > 1) {
    fail("several " + type + " topics (" + names + "): choose one with --topic " + role + "=TOPIC");
  }
  return std::nullopt;
}

// A channel spir decodes with its own definition of the type: the file's
// schema must say the same fields.
std::uint16_t McapLogReader::checkedSchema(const mcap::Channel& channel) const {
  const mcap::Schema& schema = reader_->schemas().at(channel.schema_id);
  if (schema.encoding == "ros2msg") {
    const std::string problem = ros2::schemaMismatch(schema.name, schema.data);
    if (!problem.empty()) {
      fail(
          "the schema of " + channel.topic + " (" + schema.name + ") " +
          (problem.rfind("does not parse", 0) == 0 ? problem : "differs from ROS 2's: " + problem));
    }
  }
  return channel.id;
}

std::string McapLogReader::attachment(const std::string& name) const {
  for (const mcap::AttachmentIndex& a : reader_->attachments()) {
    if (a.name == name) {
      if (a.data_size > kMaxLogYamlBytes) fail("attachment " + name + " is over its size limit");
      return reader_->readAttachment(a).data;
    }
  }
  return {};
}

Json McapLogReader::row(std::string_view data, const std::string& topic) const {
  if (data.size() > mcap_log::kMaxRowBytes)
    fail(topic + ": a row of " + std::to_string(data.size()) + " bytes");
  Json j = Json::parse(data, nullptr, false);
  if (j.is_discarded() || !j.is_object()) fail(topic + ": a message that is not a JSON object");
  return j;
}

double number(const Json& row, const char* key, const std::filesystem::path& file,
              const std::string& topic) {
  const auto it = row.find(key);
  if (it == row.end() || !it->is_number())
    throw LogError(file, 0, topic + ": no number '" + key + "'");
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw LogError(file, 0, topic + ": '" + key + "' is not finite");
  return v;
}

Pose3 poseOf(const Json& row, const std::filesystem::path& file, const std::string& topic) {
  const auto n = [&](const char* key) { return number(row, key, file, topic); };
  return poseFromXyzRpy({n("x"), n("y"), n("z")}, {n("roll"), n("pitch"), n("yaw")});
}

LogImage McapLogReader::imageAt(const mcap::MessageView& m, const mcap::Reader::Location& at,
                                std::string* frame) {
  std::size_t offset = 0, size = 0;
  const ros2::CompressedImage header = ros2::decodeCompressedImageHeader(m.data, &offset, &size);
  if (frame != nullptr) *frame = header.header.frame_id;
  if (header.format.find("jpeg") == std::string::npos ||
      header.format.find("compressedDepth") != std::string::npos) {
    refuse("unsupported_image_format");
    return {};
  }
  if (size > kMaxLogImageBytes) {
    refuse("image_too_large");
    return {};
  }
  LogImage image;
  image.stamp = robotTime(header.header.stamp.seconds());
  image.bytes = size;
  image.file = file_;
  const std::shared_ptr<mcap::Reader> reader = reader_;
  image.load = [reader, at, offset, size] {
    const std::string data = reader->messageData(at);
    const auto* p = reinterpret_cast<const std::uint8_t*>(data.data()) + offset;
    return std::vector<std::uint8_t>(p, p + size);
  };
  return image;
}

// Images known by their locations only: the loader reads the message and
// takes its JPEG.
std::vector<LogImage> McapLogReader::indexedImages(
    const std::vector<mcap::Reader::IndexedMessage>& index) const {
  std::vector<LogImage> images;
  const std::shared_ptr<mcap::Reader> reader = reader_;
  const std::filesystem::path file = file_;
  for (const mcap::Reader::IndexedMessage& m : index) {
    LogImage image;
    image.file = file_;
    const mcap::Reader::Location at = m.location;
    image.load = [reader, at, file] {
      const std::string data = reader->messageData(at);
      std::size_t offset = 0, size = 0;
      try {
        ros2::decodeCompressedImageHeader(data, &offset, &size);
      } catch (const InputError& e) {
        throw LogError(file, 0, e.what());
      }
      if (size > kMaxLogImageBytes) throw LogError(file, 0, "an image over its size limit");
      const auto* p = reinterpret_cast<const std::uint8_t*>(data.data()) + offset;
      return std::vector<std::uint8_t>(p, p + size);
    };
    images.push_back(std::move(image));
  }
  return images;
}

// The metadata record and the robot.yaml attachment.
void McapLogReader::readSessionMetadata(const mcap::Metadata& metadata) {
  const auto value = [&](const char* key) {
    const auto it = metadata.values.find(key);
    return it == metadata.values.end() ? std::string() : it->second;
  };
  log_.source = value("source");
  log_.version = value("version") == "1" ? 1 : kLogFormatVersion;
  if (!value("command_delay").empty())
    log_.command_delay = Seconds(std::stod(value("command_delay")));
  const std::string robot_yaml = attachment("robot.yaml");
  if (robot_yaml.empty()) fail("a spir session without its robot.yaml attachment");
  try {
    log_.robot =
        parseRobotDescription(robot_yaml, file_.string() + ":robot.yaml", file_.parent_path());
  } catch (const ConfigError& e) {
    fail(std::string("robot.yaml: ") + e.what());
  }
}

RobotState McapLogReader::poseRow(std::string_view data) const {
  const std::string& t = mcap_log::kPoseRows;
  const Json j = row(data, t);
  RobotState s;
  s.stamp = robotTime(number(j, "stamp", file_, t));
  s.world_T_robot = poseOf(j, file_, t);
  s.speed = number(j, "speed", file_, t);
  s.steering = number(j, "steering", file_, t);
  s.yaw_rate = number(j, "yaw_rate", file_, t);
  return s;
}

LogImage McapLogReader::imageRow(std::string_view data) const {
  const std::string& t = mcap_log::kImageRows;
  const Json j = row(data, t);
  LogImage image;
  image.id = static_cast<std::uint64_t>(number(j, "id", file_, t));
  image.stamp = robotTime(number(j, "stamp", file_, t));
  image.world_T_robot = poseOf(j, file_, t);
  const auto bytes = j.find("bytes");
  if (bytes != j.end() && bytes->is_number_unsigned()) image.bytes = bytes->get<std::size_t>();
  return image;
}

OperatorCommand McapLogReader::commandRow(std::string_view data) const {
  const std::string& t = mcap_log::kCommandRows;
  const Json j = row(data, t);
  return {stationTime(number(j, "stamp", file_, t)), number(j, "speed", file_, t),
          number(j, "steering", file_, t)};
}

// The rows, the camera_info and, when the file has no message index for
// them, the image messages: one pass over the small channels' chunks.
std::vector<LogImage> McapLogReader::readSessionRows(bool images_by_index) {
  std::map<std::string, std::uint16_t> rows;
  for (const auto& [id, c] : reader_->channels()) {
    if (c.message_encoding == "json") rows[c.topic] = id;
  }
  const auto rowChannel = [&](const std::string& topic) {
    const auto it = rows.find(topic);
    return it == rows.end() ? std::optional<std::uint16_t>() : it->second;
  };
  const auto pose_rows = rowChannel(mcap_log::kPoseRows);
  const auto image_rows = rowChannel(mcap_log::kImageRows);
  const auto command_rows = rowChannel(mcap_log::kCommandRows);
  const std::optional<std::uint16_t> image_messages = images_by_index ? std::nullopt : image_;
  std::vector<LogImage> jpegs;
  reader_->forEachMessage(
      [&](const mcap::MessageView& m, const mcap::Reader::Location& at) {
        if (m.channel_id == image_messages) jpegs.push_back(imageAt(m, at, nullptr));
        if (m.channel_id == pose_rows) log_.poses.push_back(poseRow(m.data));
        if (m.channel_id == image_rows) log_.images.push_back(imageRow(m.data));
        if (m.channel_id == command_rows) log_.commands.push_back(commandRow(m.data));
        if (m.channel_id == camera_info_) onCameraInfo(m.data);
      },
      [&](std::uint16_t c) {
        return c == image_messages || c == pose_rows || c == image_rows || c == command_rows ||
               c == camera_info_;
      });
  return jpegs;
}

// Each image row takes the loader of the image message beside it.
void McapLogReader::attachImages(std::vector<LogImage> jpegs, bool by_index) {
  if (jpegs.size() != log_.images.size()) {
    fail(std::to_string(log_.images.size()) + " image rows on " + mcap_log::kImageRows + " but " +
         std::to_string(jpegs.size()) + " images on " + reader_->channels().at(*image_).topic);
  }
  for (std::size_t i = 0; i < jpegs.size(); ++i) {
    if (by_index) jpegs[i].stamp = log_.images[i].stamp;  // the row says it; the message is unread
    if (!jpegs[i].load ||
        std::abs(toSeconds(jpegs[i].stamp) - toSeconds(log_.images[i].stamp)) > 1e-6) {
      fail("image row " + std::to_string(i) + " does not match the image message beside it");
    }
    log_.images[i].load = std::move(jpegs[i].load);
    if (!by_index) log_.images[i].bytes = jpegs[i].bytes;
    log_.images[i].file = file_;
  }
}

void McapLogReader::readCentreLine() {
  std::istringstream lines(attachment("centre_line.csv"));
  std::string line;
  std::getline(lines, line);  // the header
  while (std::getline(lines, line)) {
    double x = 0, y = 0;
    if (std::sscanf(line.c_str(), "%lf,%lf", &x, &y) != 2 || !std::isfinite(x) ||
        !std::isfinite(y)) {
      fail("centre_line.csv: a line that is not two numbers");
    }
    log_.centre_line.emplace_back(x, y);
  }
}

void McapLogReader::readSpirSession(const mcap::Metadata& metadata) {
  readSessionMetadata(metadata);
  const McapTopics topics = defaultMcapTopics();
  camera_info_ = channelFor(topics.camera_info, "", {ros2::kCameraInfo}, "camera_info");
  if (!camera_info_) fail("a spir session without " + topics.camera_info);
  image_ = channelFor(topics.image, "", {ros2::kCompressedImage}, "image");
  // The images from their message indexes when the file has them, one per
  // row (no image chunk is read); else from the messages themselves.
  std::vector<mcap::Reader::IndexedMessage> indexed;
  if (image_) indexed = reader_->messageIndex(*image_);
  const bool by_index = !indexed.empty();
  std::vector<LogImage> jpegs = readSessionRows(by_index);
  takeCamera();
  attachImages(by_index ? indexedImages(indexed) : std::move(jpegs), by_index);
  readCentreLine();
}

void McapLogReader::onCameraInfo(std::string_view data) {
  ++camera_infos_;
  if (camera_from_info_) return;  // the first usable one
  const ros2::Decoded<CameraModel> d = ros2::cameraFromInfo(ros2::decodeCameraInfo(data));
  if (d.value) {
    camera_from_info_ = d.value;
  } else {
    camera_refused_ = d.refused;
  }
}

void McapLogReader::takeCamera() {
  const std::string& topic = reader_->channels().at(*camera_info_).topic;
  if (camera_infos_ == 0) {
    fail("camera_info " + topic + " has no messages: the camera's intrinsics are missing");
  }
  if (!camera_from_info_) {
    fail("camera_info " + topic + " gives no camera" +
         (camera_refused_.empty() ? std::string() : " (" + camera_refused_ + ")"));
  }
  log_.camera = *camera_from_info_;
  log_.robot.camera = *camera_from_info_;
}

// Every message a ROS 2 recording's roles need, in one pass over the file.
// Odometry and commands are kept as messages until the robot is known (the
// steering angle needs its kinematics); images are indexed, their bytes left
// in the file.
void McapLogReader::readRosMessages(std::string& urdf) {
  const std::optional<std::uint16_t> twist_stamped =
      commands_ && reader_->schemas().at(reader_->channels().at(*commands_).schema_id).name ==
                       ros2::kTwistStamped
          ? commands_
          : std::nullopt;
  reader_->forEachMessage(
      [&](const mcap::MessageView& m, const mcap::Reader::Location& at) {
        if (m.channel_id == odometry_) {
          odometry_messages_.push_back(ros2::decodeOdometry(m.data));
          if (odometry_messages_.size() == 1 && !odometry_messages_[0].child_frame_id.empty()) {
            base_frame_ = odometry_messages_[0].child_frame_id;
          }
        } else if (m.channel_id == image_) {
          std::string frame;
          LogImage image = imageAt(m, at, &frame);
          if (camera_frame_.empty()) camera_frame_ = frame;
          if (image.load) log_.images.push_back(std::move(image));
        } else if (twist_stamped && m.channel_id == *twist_stamped) {
          const ros2::TwistStamped t = ros2::decodeTwistStamped(m.data);
          command_messages_.emplace_back(t.twist, t.header.stamp.seconds());
        } else if (m.channel_id == commands_) {
          command_messages_.emplace_back(ros2::decodeTwist(m.data), m.log_time * 1e-9);
        } else if (m.channel_id == camera_info_) {
          onCameraInfo(m.data);
        } else if (m.channel_id == tf_static_) {
          const int refused = transforms_.add(ros2::decodeTfMessage(m.data));
          if (refused > 0) log_.refused["bad_transform"] += static_cast<std::uint64_t>(refused);
        } else if (m.channel_id == description_ && urdf.empty()) {
          urdf = ros2::decodeString(m.data).data;
        }
      },
      [&](std::uint16_t c) {
        return c == odometry_ || c == image_ || c == commands_ || c == camera_info_ ||
               c == tf_static_ || c == description_;
      });
  if (camera_info_) takeCamera();
  if (log_.images.empty() && log_.refused.empty()) {
    fail("no images on " + reader_->channels().at(*image_).topic);
  }
}

void McapLogReader::describeRobot(const std::string& urdf) {
  // The intrinsics: camera_info's, else --robot's.
  const std::optional<CameraModel> camera =
      camera_info_ ? log_.robot.camera : (options_.robot ? options_.robot->camera : std::nullopt);
  if (options_.robot) {
    log_.robot = *options_.robot;
  } else if (!urdf.empty()) {
    RobotFromUrdf r =
        robotFromUrdfText(urdf, reader_->channels().at(*description_).topic, options_.package_path,
                          defaultRobotDescription(), base_frame_);
    log_.robot = std::move(r.description);
    log_.model = std::make_shared<const RobotModel>(std::move(r.model));
  } else {
    fail(
        "no robot description: no std_msgs/msg/String on /robot_description (--topic "
        "robot_description=TOPIC), and no --robot FILE");
  }
  log_.robot.camera = camera;
  if (!log_.robot.camera) {
    fail(
        "no camera intrinsics: no sensor_msgs/msg/CameraInfo topic (--topic camera_info=TOPIC), "
        "and no --robot FILE with a camera");
  }
  log_.camera = *log_.robot.camera;
  const bool robot_gives_mount = options_.robot && options_.robot->camera;
  if (!robot_gives_mount) {
    const std::optional<Pose3> mount = transforms_.lookup(base_frame_, camera_frame_);
    if (!mount) {
      fail("no camera mount: /tf_static has no chain " + base_frame_ + " -> " +
           (camera_frame_.empty() ? std::string("(the images name no frame)") : camera_frame_) +
           " (--topic tf_static=TOPIC, or --robot FILE with its camera)");
    }
    log_.robot.robot_T_camera = *mount;
  }
}

template <class T, class Stamp>
void sortAndDropRepeats(std::vector<T>& rows, Stamp stamp, std::uint64_t& repeats) {
  std::stable_sort(rows.begin(), rows.end(),
                   [&](const T& a, const T& b) { return stamp(a) < stamp(b); });
  const auto end = std::unique(rows.begin(), rows.end(),
                               [&](const T& a, const T& b) { return stamp(a) == stamp(b); });
  repeats += static_cast<std::uint64_t>(rows.end() - end);
  rows.erase(end, rows.end());
}

void McapLogReader::placeImages() {
  for (const ros2::Odometry& o : odometry_messages_) {
    const ros2::Decoded<RobotState> d = ros2::stateFromOdometry(o, log_.robot.kinematics);
    if (d.value && std::isfinite(d.value->world_T_robot.translation().sum())) {
      log_.poses.push_back(*d.value);
    } else {
      refuse(d.value ? "non_finite_position" : d.refused);
    }
  }
  std::uint64_t repeats = 0;
  sortAndDropRepeats(
      log_.poses, [](const RobotState& s) { return s.stamp; }, repeats);
  if (log_.poses.empty()) fail("no usable odometry on " + reader_->channels().at(*odometry_).topic);
  sortAndDropRepeats(
      log_.images, [](const LogImage& i) { return i.stamp; }, repeats);
  std::vector<LogImage> placed;
  for (LogImage& image : log_.images) {
    if (image.stamp < log_.poses.front().stamp || image.stamp > log_.poses.back().stamp) {
      refuse("image_outside_the_odometry");
      continue;
    }
    image.world_T_robot = truthAt(log_.poses, image.stamp).world_T_robot;
    image.id = placed.size();
    placed.push_back(std::move(image));
  }
  log_.images = std::move(placed);
  if (log_.images.empty()) {
    std::string refused;
    for (const auto& [reason, n] : log_.refused) refused += " " + reason + ": " + std::to_string(n);
    fail("no usable images on " + reader_->channels().at(*image_).topic +
         (refused.empty() ? std::string() : " (refused:" + refused + ")"));
  }
  for (const auto& [twist, stamp] : command_messages_) {
    log_.commands.push_back(
        {stationTime(stamp), twist.linear[0],
         ros2::steeringFromTwist(log_.robot.kinematics, twist.linear[0], twist.angular[2])});
  }
  sortAndDropRepeats(
      log_.commands, [](const OperatorCommand& c) { return c.stamp; }, repeats);
  if (repeats > 0) log_.refused["repeated_stamp"] += repeats;
}

void McapLogReader::readRosRecording() {
  const McapTopics d = defaultMcapTopics();
  const McapTopics& o = options_.topics;
  odometry_ = channelFor(o.odometry, d.odometry, {ros2::kOdometry}, "odom");
  if (!odometry_)
    fail("no nav_msgs/msg/Odometry topic: the robot's poses are missing (--topic odom=TOPIC)");
  image_ = channelFor(o.image, d.image, {ros2::kCompressedImage}, "image");
  if (!image_) {
    fail(
        "no sensor_msgs/msg/CompressedImage topic: the camera's images are missing (record "
        "image_transport's compressed topic, e.g. /camera/image_raw/compressed; --topic "
        "image=TOPIC)");
  }
  camera_info_ = channelFor(o.camera_info, d.camera_info, {ros2::kCameraInfo}, "camera_info");
  tf_static_ = channelFor(o.tf_static, d.tf_static, {ros2::kTfMessage}, "tf_static", true);
  description_ = channelFor(o.robot_description, d.robot_description, {ros2::kString},
                            "robot_description", true);
  commands_ = channelFor(o.commands, d.commands, {ros2::kTwist, ros2::kTwistStamped}, "cmd_vel");
  std::string urdf;
  readRosMessages(urdf);
  describeRobot(urdf);
  placeImages();
  log_.source = "ROS 2 recording (" + reader_->library() + ")";
}

void McapLogReader::checkOrder() const {
  for (std::size_t i = 1; i < log_.poses.size(); ++i) {
    if (!(log_.poses[i - 1].stamp < log_.poses[i].stamp))
      fail(mcap_log::kPoseRows + ": stamps not increasing");
  }
  for (std::size_t i = 1; i < log_.images.size(); ++i) {
    if (!(log_.images[i - 1].stamp < log_.images[i].stamp) ||
        !(log_.images[i - 1].id < log_.images[i].id)) {
      fail(mcap_log::kImageRows + ": stamps or ids not increasing");
    }
  }
  for (std::size_t i = 1; i < log_.commands.size(); ++i) {
    if (!(log_.commands[i - 1].stamp < log_.commands[i].stamp)) {
      fail(mcap_log::kCommandRows + ": stamps not increasing");
    }
  }
  if (log_.poses.empty()) fail("a spir session without poses");
}

Log McapLogReader::read() {
  const mcap::Metadata* spir = spirMetadata();
  try {
    if (spir != nullptr && !options_.ros_messages_only) {
      readSpirSession(*spir);
      checkOrder();
    } else {
      readRosRecording();
    }
  } catch (const LogError&) {
    throw;
  } catch (const mcap::McapError&) {
    throw;
  } catch (const InputError& e) {  // a message that does not decode, a URDF that does not build
    fail(e.what());
  } catch (const std::invalid_argument& e) {
    fail(e.what());
  }
  return std::move(log_);
}

}  // namespace

Log readMcapLog(const std::filesystem::path& file, const McapReadOptions& options) {
  return McapLogReader(file, options).read();
}

}  // namespace spir
