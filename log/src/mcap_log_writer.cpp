// McapLogWriter: a session as ROS 2 messages and spir's own JSON rows.
#include "mcap_log_internal.h"

#include <spir/engine/config.h>
#include <spir/log/ros2_robot.h>

#include <nlohmann/json.hpp>

#include <cmath>

namespace spir {

using mcap_log::Json;

struct McapLogWriter::Impl {
  mcap::Writer out;
  RobotDescription robot;
  CameraModel camera;
  McapLogOptions options;
  std::map<std::string, std::uint16_t> channels;  // by topic
  std::uint64_t next_image = 0;
  bool statics_written = false;
  bool centre_line_written = false;

  Impl(const std::filesystem::path& file, const RobotDescription& r, const CameraModel& c,
       McapLogOptions o)
      : out(file, writerOptions(o)), robot(r), camera(c), options(std::move(o)) {}

  static mcap::WriterOptions writerOptions(const McapLogOptions& o) {
    mcap::WriterOptions w;
    w.profile = "ros2";
    w.library = "spir " SPIR_VERSION_STRING;
    w.compression = o.compression;
    return w;
  }
  std::uint16_t rosChannel(const std::string& topic, std::string_view type, bool latched);
  std::uint16_t jsonChannel(const std::string& topic, const char* schema);
  void writeStatics(std::uint64_t log_time);
  void json(const std::string& topic, const char* schema, std::uint64_t log_time, const Json& row);
};

std::uint16_t McapLogWriter::Impl::rosChannel(const std::string& topic, std::string_view type,
                                              bool latched) {
  const auto it = channels.find(topic);
  if (it != channels.end()) return it->second;
  const std::uint16_t schema = out.addSchema(std::string(type), "ros2msg", ros2::definition(type));
  const std::uint16_t id = out.addChannel(
      schema, topic, "cdr",
      {{"offered_qos_profiles", ros2::offeredQosYaml(true, latched, latched ? 1 : 10)}});
  channels[topic] = id;
  return id;
}

std::uint16_t McapLogWriter::Impl::jsonChannel(const std::string& topic, const char* schema_text) {
  const auto it = channels.find(topic);
  if (it != channels.end()) return it->second;
  const std::uint16_t schema = out.addSchema(topic.substr(1), "jsonschema", schema_text);
  const std::uint16_t id = out.addChannel(schema, topic, "json");
  channels[topic] = id;
  return id;
}

void McapLogWriter::Impl::json(const std::string& topic, const char* schema, std::uint64_t log_time,
                               const Json& row) {
  out.write(jsonChannel(topic, schema), log_time, log_time, row.dump());
}

// camera_info, /tf_static and /robot_description once, at the first message's
// time: a time-0 message would stretch a viewer's timeline back to 1970.
void McapLogWriter::Impl::writeStatics(std::uint64_t log_time) {
  if (statics_written) return;
  statics_written = true;
  const McapTopics topics = defaultMcapTopics();
  const ros2::Time stamp{static_cast<std::int32_t>(log_time / 1000000000u),
                         static_cast<std::uint32_t>(log_time % 1000000000u)};
  out.write(rosChannel(topics.camera_info, ros2::kCameraInfo, true), log_time, log_time,
            ros2::encode(ros2::cameraInfoFor(camera, stamp, mcap_log::kCameraFrame)));
  ros2::TfMessage tf;
  tf.transforms.push_back(
      ros2::transformOf(mcap_log::kBaseFrame, mcap_log::kCameraFrame, robot.robot_T_camera, stamp));
  out.write(rosChannel(topics.tf_static, ros2::kTfMessage, true), log_time, log_time,
            ros2::encode(tf));
  if (!options.urdf.empty()) {
    out.write(rosChannel(topics.robot_description, ros2::kString, true), log_time, log_time,
              ros2::encode(ros2::String{options.urdf}));
  }
}

McapLogWriter::McapLogWriter(const std::filesystem::path& file, const RobotDescription& robot,
                             const CameraModel& camera, const std::string& source,
                             std::optional<Seconds> command_delay, McapLogOptions options)
    : impl_(std::make_unique<Impl>(file, robot, camera, std::move(options))) {
  mcap::KeyValues values{
      {"format", "spir-log"}, {"version", std::to_string(kLogFormatVersion)}, {"source", source}};
  if (command_delay) values["command_delay"] = mcap_log::number(command_delay->count());
  impl_->out.addMetadata({mcap_log::kMetadataName, values});
  // The drawn model's files are not in the session: it draws the built-in
  // model, or the URDF on /robot_description, or --robot's.
  RobotDescription stored = robot;
  stored.mesh.clear();
  stored.urdf.clear();
  impl_->out.attach({0, 0, "robot.yaml", "application/yaml", toRobotDescriptionYaml(stored)});
  impl_->out.attach({0, 0, "camera.yaml", "application/yaml", toCameraInfoYaml(camera, "onboard")});
}

McapLogWriter::~McapLogWriter() = default;

std::uint64_t McapLogWriter::addImage(RobotTime stamp, const std::vector<std::uint8_t>& jpeg,
                                      const Pose3& world_T_robot) {
  Impl& m = *impl_;
  const std::uint64_t t = mcap_log::logTime(stamp);
  m.writeStatics(t);
  const std::uint64_t id = m.next_image++;
  ros2::CompressedImage image;
  image.header = {ros2::Time::fromSeconds(toSeconds(stamp)), mcap_log::kCameraFrame};
  image.format = "jpeg";
  image.data.assign(reinterpret_cast<const char*>(jpeg.data()), jpeg.size());
  // Images in chunks of their own: a reader finds them by their message
  // indexes and reads the small channels' chunks alone (docs/log-format.md).
  const std::uint16_t channel =
      m.rosChannel(defaultMcapTopics().image, ros2::kCompressedImage, false);
  m.out.giveOwnChunks(channel);
  m.out.write(channel, t, t, ros2::encode(image));
  Json row = mcap_log::poseJson(world_T_robot);
  row["id"] = id;
  row["bytes"] = jpeg.size();
  row["stamp"] = toSeconds(stamp);
  m.json(mcap_log::kImageRows, mcap_log::kImageRowSchema, t, row);
  return id;
}

void McapLogWriter::addPose(const RobotState& state) {
  Impl& m = *impl_;
  const std::uint64_t t = mcap_log::logTime(state.stamp);
  m.writeStatics(t);
  const McapTopics topics = defaultMcapTopics();
  const ros2::Odometry odometry = ros2::odometryFromState(state, m.robot.kinematics);
  // /odom and /tf in chunks of their own too: reading a spir session reads
  // its own rows, and these are for the other tools.
  const std::uint16_t odom = m.rosChannel(topics.odometry, ros2::kOdometry, false);
  m.out.giveOwnChunks(odom);
  m.out.write(odom, t, t, ros2::encode(odometry));
  ros2::TfMessage tf;
  tf.transforms.push_back(
      ros2::transformOf("odom", mcap_log::kBaseFrame, state.world_T_robot, odometry.header.stamp));
  const std::uint16_t tf_channel = m.rosChannel("/tf", ros2::kTfMessage, false);
  m.out.giveOwnChunks(tf_channel);
  m.out.write(tf_channel, t, t, ros2::encode(tf));
  Json row = mcap_log::poseJson(state.world_T_robot);
  row["stamp"] = toSeconds(state.stamp);
  row["speed"] = state.speed;
  row["steering"] = state.steering;
  row["yaw_rate"] = state.yaw_rate;
  m.json(mcap_log::kPoseRows, mcap_log::kPoseRowSchema, t, row);
}

void McapLogWriter::addCommand(const OperatorCommand& command) {
  Impl& m = *impl_;
  const double seconds = toSeconds(command.stamp);
  const std::uint64_t t = mcap_log::logTimeOf(seconds);
  ros2::TwistStamped twist;
  twist.header = {ros2::Time::fromSeconds(seconds), mcap_log::kBaseFrame};
  twist.twist = ros2::twistFor({command.speed, command.steering}, m.robot.kinematics);
  m.out.write(m.rosChannel(defaultMcapTopics().commands, ros2::kTwistStamped, false), t, t,
              ros2::encode(twist));
  m.json(mcap_log::kCommandRows, mcap_log::kCommandRowSchema, t,
         Json{{"stamp", seconds}, {"speed", command.speed}, {"steering", command.steering}});
}

void McapLogWriter::setCentreLine(const std::vector<Eigen::Vector2d>& points) {
  Impl& m = *impl_;
  if (m.centre_line_written) throw std::logic_error("McapLogWriter: the centre line is set once");
  std::string csv = "x,y\n";
  char text[64];
  for (const Eigen::Vector2d& p : points) {
    std::snprintf(text, sizeof text, "%.17g,%.17g\n", p.x(), p.y());
    csv += text;
  }
  m.out.attach({0, 0, "centre_line.csv", "text/csv", csv});
  m.centre_line_written = true;
}

void McapLogWriter::addFrame(double t, const FramesCsvRow& row) {
  impl_->json(mcap_log::kFrameRows, mcap_log::kFrameRowSchema, mcap_log::logTimeOf(t),
              mcap_log::frameJson(row));
}

void McapLogWriter::close() {
  impl_->out.close();
}

Json mcap_log::frameJson(const FramesCsvRow& row) {
  Json object = Json::object();
  const std::string line = row.text();
  std::size_t at = 0;
  for (const char* column : framesCsvColumns()) {
    const std::size_t comma = line.find(',', at);
    const std::string field =
        line.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    if (!field.empty()) object[column] = mcap_log::fieldValue(field);
    at = comma == std::string::npos ? line.size() : comma + 1;
  }
  return object;
}

nlohmann::json frameRowJson(const FramesCsvRow& row) {
  return mcap_log::frameJson(row);
}

const char* frameRowSchema() {
  return mcap_log::kFrameRowSchema;
}

McapFramesWriter::McapFramesWriter(const std::filesystem::path& file) {
  mcap::WriterOptions o;
  o.profile = "ros2";
  o.library = "spir " SPIR_VERSION_STRING;
  own_.emplace(file, o);
  out_ = &*own_;
  addChannel();
}

McapFramesWriter::McapFramesWriter(mcap::Writer& into) : out_(&into) {
  addChannel();
}

void McapFramesWriter::addChannel() {
  const std::uint16_t schema =
      out_->addSchema(mcap_log::kFrameRows.substr(1), "jsonschema", mcap_log::kFrameRowSchema);
  channel_ = out_->addChannel(schema, mcap_log::kFrameRows, "json");
}

void McapFramesWriter::add(double t, const FramesCsvRow& row) {
  const std::uint64_t when = mcap_log::logTimeOf(t);
  out_->write(channel_, when, when, mcap_log::frameJson(row).dump());
}

void McapFramesWriter::close() {
  if (own_) own_->close();
}

const std::filesystem::path& McapLogWriter::path() const {
  return impl_->out.path();
}

void writeMcapLog(const Log& log, const std::filesystem::path& file, McapLogOptions options) {
  McapLogWriter out(file, log.robot, log.camera, log.source, log.command_delay, std::move(options));
  // Rows in time order, as a recorder would have written them.
  std::size_t p = 0, i = 0;
  while (p < log.poses.size() || i < log.images.size()) {
    const bool pose_first = i == log.images.size() ||
                            (p < log.poses.size() && log.poses[p].stamp <= log.images[i].stamp);
    if (pose_first) {
      out.addPose(log.poses[p++]);
    } else {
      const LogImage& image = log.images[i++];
      out.addImage(image.stamp, readImageBytes(image), image.world_T_robot);
    }
  }
  for (const OperatorCommand& c : log.commands) out.addCommand(c);
  if (!log.centre_line.empty()) out.setCentreLine(log.centre_line);
  out.close();
}

void writeDirectoryLog(const Log& log, const std::filesystem::path& dir) {
  LogWriter out(dir, log.robot, log.camera, log.source, !log.centre_line.empty(),
                log.command_delay);
  for (const LogImage& image : log.images) {
    out.addImage(image.stamp, readImageBytes(image), image.world_T_robot);
  }
  for (const RobotState& s : log.poses) out.addPose(s);
  for (const OperatorCommand& c : log.commands) out.addCommand(c);
  if (!log.centre_line.empty()) out.setCentreLine(log.centre_line);
  out.close();
}

}  // namespace spir
