#include "live/robot_node.h"

#include "live/robot_urdf.h"
#include "live/wire.h"

#include <spir/engine/config.h>
#include <spir/engine/jpeg.h>
#include <spir/engine/pose.h>
#include <spir/engine/robot_file.h>
#include <spir/util/percentile.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

namespace spir::live {
namespace {

// The CDR size of an Odometry with its frame names (bytes), for the shaper.
constexpr std::size_t kOdometryBytes = 4 + 8 + 12 + 16 + 7 * 8 + 36 * 8 + 6 * 8 + 36 * 8;

double median(std::vector<double> values) {
  return values.empty() ? 0.0 : percentile(std::move(values), 0.5);
}

double wallClock() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::uint64_t newSession() {
  std::random_device device;
  return (static_cast<std::uint64_t>(device()) << 32) ^ device() ^
         static_cast<std::uint64_t>(wallClock() * 1e6);
}

}  // namespace

RobotNode::RobotNode(const RobotOptions& options, std::unique_ptr<RobotBody> body)
    : options_(options),
      body_(std::move(body)),
      link_(liveLink(options.link)),
      session_(newSession()),
      topics_(topicsFor(options.ros_namespace)),
      uplink_(link_, options.seed),
      downlink_(link_.command_delay.count()),
      participant_(domainId(options.domain), options.security),
      states_out_(participant_, nav_msgs_msg_dds__Odometry__desc, topics_.states,
                  StreamQos::kStates),
      images_out_(participant_, sensor_msgs_msg_dds__CompressedImage__desc, topics_.images,
                  StreamQos::kImages),
      replies_out_(participant_, spir_msgs_msg_dds__ClockProbe__desc, topics_.replies,
                   StreamQos::kClock),
      camera_info_out_(participant_, sensor_msgs_msg_dds__CameraInfo__desc, topics_.camera_info,
                       StreamQos::kCameraInfo),
      tf_static_out_(participant_, tf2_msgs_msg_dds__TFMessage__desc, topics_.tf_static,
                     StreamQos::kLatched),
      description_out_(participant_, std_msgs_msg_dds__String__desc, topics_.robot_description,
                       StreamQos::kLatched),
      commands_in_(participant_, geometry_msgs_msg_dds__Twist__desc, topics_.commands,
                   StreamQos::kCommands),
      probes_in_(participant_, spir_msgs_msg_dds__ClockProbe__desc, topics_.probes,
                 StreamQos::kClock) {
  const RobotDescription& robot = body_->description();
  if (!robot.camera) throw std::invalid_argument("the robot's description has no camera");
  describeItself(robot);
  if (!options.out.empty()) {
    std::filesystem::create_directories(options.out);
    const std::vector<Eigen::Vector2d> line = body_->centreLine();
    // Commands are logged as they reach the robot, so the log's command delay is 0.
    log_ = std::make_unique<LogWriter>(options.out / "log", robot, *robot.camera,
                                       "spir_robot (live, link " + link_.name + ")", !line.empty(),
                                       Seconds(0.0));
    if (!line.empty()) log_->setCentreLine(line);
  }
}

// What a ROS 2 robot publishes about itself, latched: the camera mount on
// /tf_static and the model on /robot_description (camera_info goes with
// each image).
void RobotNode::describeItself(const RobotDescription& robot) {
  geometry_msgs_msg_dds__TransformStamped_ mount =
      encodeTransform(kBaseFrame, kCameraFrame, robot.robot_T_camera);
  mount.header.stamp = toTime(wallClock() + options_.clock_offset);
  tf2_msgs_msg_dds__TFMessage_ tf{};
  tf.transforms._buffer = &mount;
  tf.transforms._length = tf.transforms._maximum = 1;
  tf.transforms._release = false;
  tf_static_out_.write(tf);
  const std::string urdf = urdfFor(robotModelFor(robot), robot.kinematics.type);
  std_msgs_msg_dds__String_ description{};
  description.data = const_cast<char*>(urdf.c_str());  // the C struct is not const
  description_out_.write(description);
}

RobotNode::~RobotNode() {
  if (camera_.valid()) camera_.wait();
}

void RobotNode::run(const std::function<bool()>& stop) {
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  epoch_ = wallClock();
  const double period = body_->period();
  long ticks = 0;
  double t = 0.0;
  while (!stop() && (options_.duration <= 0.0 || t < options_.duration)) {
    t = std::chrono::duration<double>(Clock::now() - start).count();
    takeInbound(t);
    downlink_.run(t);
    // Tick k ends at (k + 1) periods: its state is stamped and sent then.
    while ((ticks + 1) * period <= t) tick(static_cast<double>(++ticks) * period);
    uplink_.run(t);
    // Sleep to the next tick or send, at most 2 ms, to poll DDS as often.
    double next = static_cast<double>(ticks + 1) * period;
    if (const std::optional<double> due = uplink_.nextDue()) next = std::min(next, *due);
    const double sleep = std::clamp(next - t, 0.0, 0.002);
    std::this_thread::sleep_for(std::chrono::duration<double>(sleep));
  }
  ran_for_ = t;
  if (log_) log_->close();
}

// One controller tick ending at run time t (the new state's stamp).
void RobotNode::tick(double t) {
  watchdog(t);
  state_ = body_->tick(t);
  if (log_) log_->addPose(state_);
  uplink_.offerState(t, kOdometryBytes, [this, state = state_] { publishState(state); });
  capture(t);
}

// Commands and probes wait out the downlink's delay before the robot sees them.
void RobotNode::takeInbound(double t) {
  commands_in_.take([&](const geometry_msgs_msg_dds__Twist_& m) {
    ++commands_received_;
    const Decoded<DriveInputs> d = decodeTwist(m, body_->description().kinematics, last_steering_);
    if (!d.value) {
      ++commands_refused_;
      return;
    }
    const DriveInputs inputs = withinLimits(*d.value);
    last_steering_ = inputs.steering;
    downlink_.received(t, [this, inputs](double at) { applyCommand(at, inputs); });
  });
  probes_in_.take([&](const spir_msgs_msg_dds__ClockProbe_& m) {
    downlink_.received(t, [this, m](double at) { answerProbe(at, m); });
  });
}

// A command the robot would not take from its own controls is clamped to them.
DriveInputs RobotNode::withinLimits(const DriveInputs& asked) {
  const Kinematics& k = body_->description().kinematics;
  const double steering_limit =
      k.type == DriveType::kAckermann ? k.max_steering : options_.max_yaw_rate;
  DriveInputs inputs = asked;
  inputs.speed = std::clamp(asked.speed, -options_.max_speed, options_.max_speed);
  inputs.steering = std::clamp(asked.steering, -steering_limit, steering_limit);
  if (inputs.speed != asked.speed || inputs.steering != asked.steering) ++commands_clamped_;
  return inputs;
}

void RobotNode::applyCommand(double t, const DriveInputs& inputs) {
  last_command_t_ = t;
  stopped_by_watchdog_ = false;
  body_->drive(t, inputs);
  if (log_) {
    // commands.csv wants increasing stamps; two arrivals in one poll are 1 us apart.
    last_logged_command_ = std::max(t, last_logged_command_ + 1e-6);
    log_->addCommand({stationTime(last_logged_command_), inputs.speed, inputs.steering});
  }
  ++commands_applied_;
}

// A robot whose operator has gone quiet stops (a teleoperated robot's watchdog).
void RobotNode::watchdog(double t) {
  if (options_.command_timeout <= 0.0 || stopped_by_watchdog_) return;
  if (last_command_t_ < 0.0 || t - last_command_t_ < options_.command_timeout) return;
  body_->drive(t, {0.0, last_steering_});
  stopped_by_watchdog_ = true;
  ++watchdog_stops_;
}

void RobotNode::answerProbe(double t, spir_msgs_msg_dds__ClockProbe_ probe) {
  probe.robot_session = session_;
  probe.robot_received = toTime(wire(t));
  probe.robot_sent = toTime(wire(t));
  ++probes_answered_;
  uplink_.offerReply(t, [this, probe] { replies_out_.write(probe); });
}

// A frame is rendered off the loop; when it is done the link takes it.
void RobotNode::capture(double t) {
  if (camera_.valid()) {
    if (camera_.wait_for(std::chrono::seconds(0)) != std::future_status::ready) return;
    std::shared_ptr<Capture> done = camera_.get();
    capture_to_offer_s_.push_back(t - done->t);  // rendering and encoding
    if (log_) log_->addImage(done->state.stamp, done->jpeg, done->state.world_T_robot);
    uplink_.offerImage(t, done->jpeg.size(), [this, done] { publishImage(*done); });
  }
  if (!uplink_.wantsImage(t)) return;
  ++captures_;
  auto job = std::make_shared<Capture>();
  job->t = t;
  job->state = state_;
  const int quality = options_.jpeg_quality.value_or(link_.jpeg_quality);
  camera_ = std::async(std::launch::async, [this, job, quality] {
    job->jpeg = encodeJpeg(body_->capture(job->state), quality);
    return job;
  });
}

void RobotNode::publishState(const RobotState& state) {
  states_out_.write(
      encodeOdometry(state, wire(toSeconds(state.stamp)), body_->description().kinematics));
  ++states_published_;
}

void RobotNode::publishImage(const Capture& capture) {
  const double stamp = wire(toSeconds(capture.state.stamp));
  std::vector<double> d;
  camera_info_out_.write(encodeCameraInfo(stamp, *body_->description().camera, kCameraFrame, d));
  images_out_.write(encodeImage(stamp, capture.jpeg));
  ++images_published_;
}

nlohmann::json RobotNode::summary() const {
  const ShaperStats& s = uplink_.stats();
  const auto channel = [](const ChannelStats& c) {
    return nlohmann::json{{"offered", c.offered},
                          {"sent", c.sent},
                          {"lost", c.lost},
                          {"delivered", c.delivered},
                          {"duplicated", c.duplicated}};
  };
  nlohmann::json j;
  j["link"] = link_.name;
  j["session"] = session_;
  j["security"] = options_.security.empty() ? "none" : "dds-security";
  j["ran_s"] = ran_for_;
  j["cpu_s"] = processCpuSeconds();
  j["states"] = {{"published", states_published_}, {"link", channel(s.states)}};
  j["images"] = {{"captured", captures_},
                 {"offered", s.images_offered},
                 {"superseded", s.images_superseded},
                 {"capture_to_offer_p50_s", median(capture_to_offer_s_)},
                 {"published", images_published_},
                 {"link", channel(s.images)}};
  j["commands"] = {{"received", commands_received_},
                   {"applied", commands_applied_},
                   {"refused", commands_refused_},
                   {"clamped", commands_clamped_},
                   {"limits",
                    {{"max_speed", options_.max_speed},
                     {"max_steering", body_->description().kinematics.max_steering},
                     {"max_yaw_rate", options_.max_yaw_rate}}},
                   {"watchdog_stops", watchdog_stops_}};
  j["clock"] = {{"probes_answered", probes_answered_}, {"clock_offset_s", options_.clock_offset}};
  j.update(body_->summary());
  return j;
}

}  // namespace spir::live
