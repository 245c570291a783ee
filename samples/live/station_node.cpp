#include "live/station_node.h"
#include <spir/engine/config.h>
#include <spir/engine/robot_file.h>
#include <spir/util/file.h>
#include <spir/util/format.h>

#include "live/wire.h"

#include "input/controls.h"
#include "input/joystick.h"
#include "replay/conditions.h"
#include "replay/front_view.h"
#include "sim/course.h"
#include "sim/simulator.h"
#include "web/page.h"

#include <spir/engine/pose.h>
#include <spir/log/frames_csv.h>
#include <spir/log/mcap_log.h>
#include <spir/log/ros2_robot.h>

#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

namespace spir::live {
namespace {

ViewSettings viewFor(samples::Condition condition, const std::string& link) {
  if (condition == samples::Condition::kFrontCamera) {
    throw std::invalid_argument("--condition A: the station draws B, C or D");
  }
  ViewSettings v = samples::conditionView(condition);
  v.link_label = std::string(samples::describe(condition)) + " | live, link " + link;
  return v;
}

std::uint64_t wallNanoseconds() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

bool isLoopback(const std::string& address) {
  return address.rfind("127.", 0) == 0 || address == "::1" || address == "localhost";
}

// 128 bits from the system's random source, as hex.
std::string randomToken() {
  std::random_device random;
  std::string token;
  static const char* digits = "0123456789abcdef";
  for (int i = 0; i < 8; ++i) {
    const unsigned v = random();
    for (int b = 0; b < 4; ++b) token.push_back(digits[(v >> (4 * b)) & 15]);
  }
  return token;
}

double rate(std::uint64_t count, double first, double last) {
  return count > 1 && last > first ? static_cast<double>(count - 1) / (last - first) : 0.0;
}

}  // namespace

struct StationNode::Inputs {
  samples::Course course = samples::Course::drivingSchool();
  study::KeyboardControls keyboard{study::ControlLimits{}};
  std::unique_ptr<study::Joysticks> joysticks;
  std::optional<samples::Driver> pursuit;
  bool quit = false;
};

namespace {

// The files the options name, and the robot that a URDF alone describes.
SelfDescriptionFiles descriptionFiles(const StationOptions& o) {
  SelfDescriptionFiles files;
  files.base = samples::Simulator::robotFor(samples::SimSettings{});
  files.package_path = o.package_path;
  if (!o.robot.empty()) {
    const std::string ext = lowerExtension(o.robot);
    files.robot_gives_camera = ext == ".yaml" || ext == ".yml";
    RobotDescription base = files.base;
    if (!files.robot_gives_camera) base.camera.reset();
    files.robot = loadRobot(o.robot, base);
    if (files.robot_gives_camera && !files.robot->camera) files.robot_gives_camera = false;
  }
  if (!o.camera_info.empty()) files.camera = loadCameraInfo(o.camera_info);
  return files;
}

}  // namespace

StationNode::StationNode(const StationOptions& options)
    : options_(options),
      link_(liveLink(options.link)),
      topics_(topicsFor(options.ros_namespace, options.topics)),
      view_(viewFor(options.condition, options.link)),
      fallback_kinematics_(samples::Simulator::robotFor(samples::SimSettings{}).kinematics),
      participant_(domainId(options.domain), options.security),
      states_in_(participant_, nav_msgs_msg_dds__Odometry__desc, topics_.states,
                 StreamQos::kStates),
      images_in_(participant_, sensor_msgs_msg_dds__CompressedImage__desc, topics_.images,
                 StreamQos::kImages),
      camera_info_in_(participant_, sensor_msgs_msg_dds__CameraInfo__desc, topics_.camera_info,
                      StreamQos::kCameraInfo),
      tf_in_(participant_, tf2_msgs_msg_dds__TFMessage__desc, topics_.tf_static,
             StreamQos::kLatched),
      description_in_(participant_, std_msgs_msg_dds__String__desc, topics_.robot_description,
                      StreamQos::kLatched),
      replies_in_(participant_, spir_msgs_msg_dds__ClockProbe__desc, topics_.replies,
                  StreamQos::kClock),
      probes_out_(participant_, spir_msgs_msg_dds__ClockProbe__desc, topics_.probes,
                  StreamQos::kClock),
      waitset_(participant_),
      self_(descriptionFiles(options)),
      inputs_(std::make_unique<Inputs>()),
      shown_condition_(options.condition) {
  if (!(options.fps >= 1.0 && options.fps <= 240.0)) {
    throw std::invalid_argument("--fps: must lie in [1, 240]");
  }
  if (!(options.clock_max_delay > 0.0)) {
    throw std::invalid_argument("--clock-max-delay: must be positive");
  }
  openInputs();
  openOutputs();
  openRecording();
  openWeb();
  setTaps();
  {
    std::lock_guard lock(mutex_);
    buildEngineWhenDescribed();  // --robot and --camera-info may say it all
  }
  for (dds_entity_t reader : {states_in_.id(), images_in_.id(), camera_info_in_.id(), tf_in_.id(),
                              description_in_.id(), replies_in_.id()}) {
    waitset_.attach(reader);
  }
  start_ = toSeconds(StationClock::now());
  start_wall_ = toSeconds(wallClockOffset().toRobot(StationTime(Seconds(start_))));
  receiver_ = std::thread([this] { receive(); });
}

// The operator's input and the command writer of the type asked for.
void StationNode::openInputs() {
  const StationOptions& o = options_;
  if (o.command_type == "twist") {
    twist_out_.emplace(participant_, geometry_msgs_msg_dds__Twist__desc, topics_.commands,
                       StreamQos::kCommands);
  } else if (o.command_type == "twist-stamped") {
    twist_stamped_out_.emplace(participant_, geometry_msgs_msg_dds__TwistStamped__desc,
                               topics_.commands, StreamQos::kCommands);
  } else {
    throw std::invalid_argument("--command-type: twist or twist-stamped");
  }
  if (o.driver == "pursuit") {
    inputs_->pursuit.emplace(inputs_->course, fallback_kinematics_, o.speed, 4.0, 0);
  } else if (o.driver == "joystick") {
    inputs_->joysticks = std::make_unique<study::Joysticks>();
    if (!inputs_->joysticks->open(0)) throw std::runtime_error("--driver joystick: no joystick");
  } else if (o.driver == "web") {
    if (!o.serve_port) throw std::invalid_argument("--driver web: needs --serve PORT");
  } else if (o.driver != "keyboard" && o.driver != "none") {
    throw std::invalid_argument("--driver: keyboard, joystick, pursuit, web or none");
  }
}

void StationNode::openOutputs() {
  const std::filesystem::path& out = options_.out;
  if (out.empty()) return;
  std::filesystem::create_directories(out);
  csv_.open(out / "frames.csv");
  if (!csv_) throw std::runtime_error("cannot write " + (out / "frames.csv").string());
  csv_ << framesCsvHeader() << '\n';
  if (options_.stills_every > 0) std::filesystem::create_directories(out / "stills");
}

// --record: every reader's bytes go to the recording before they are read.
void StationNode::openRecording() {
  if (options_.record.empty()) return;
  recorder_ = std::make_unique<SessionRecorder>(options_.record);
}

void StationNode::setTaps() {
  std::function<void(std::string_view)> record_states;
  if (recorder_) {
    record_states = recorder_->tap(rosTopicName(topics_.states), ros2::kOdometry, false, false);
  }
  if (web_) {
    states_in_.setTap([this, record_states](std::string_view cdr) {
      if (record_states) record_states(cdr);
      web_->odometry(cdr, wallNanoseconds());
    });
  } else if (record_states) {
    states_in_.setTap(record_states);
  }
  if (!recorder_) return;
  images_in_.setTap(
      recorder_->tap(rosTopicName(topics_.images), ros2::kCompressedImage, false, false));
  camera_info_in_.setTap(
      recorder_->tap(rosTopicName(topics_.camera_info), ros2::kCameraInfo, false, false));
  tf_in_.setTap(recorder_->tap(rosTopicName(topics_.tf_static), ros2::kTfMessage, true, true));
  description_in_.setTap(
      recorder_->tap(rosTopicName(topics_.robot_description), ros2::kString, true, true));
}

// --serve: the web server; a token is made when the server is reachable off
// loopback and none was given.
void StationNode::openWeb() {
  const StationOptions& o = options_;
  if (!o.serve_port) return;
  web::StationServerOptions w;
  w.server.bind = o.serve_bind;
  w.server.port = *o.serve_port;
  w.server.token = o.serve_token;
  if (!w.server.token.empty() &&
      (w.server.token.size() < 16 || w.server.token.size() > 256 ||
       w.server.token.find_first_not_of(
           "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-._~") !=
           std::string::npos)) {
    throw std::invalid_argument(
        "SPIR_SERVE_TOKEN: 16 to 256 characters of A-Z, a-z, 0-9 and -._~ (they stand in a URL as "
        "they are)");
  }
  if (w.server.token.empty() && !isLoopback(o.serve_bind)) w.server.token = randomToken();
  w.server.certificate = o.serve_certificate;
  w.server.key = o.serve_key;
  w.server.page_html = web::kPageHtml;
  w.server.page_js = web::kPageJs;
  w.jpeg_quality = o.serve_quality;
  w.width = o.serve_width;
  w.may_drive = o.driver == "web";
  w.driver = o.driver;
  web_ = std::make_unique<web::StationServer>(
      std::move(w), [this](const web::DriveRequest& d) { onWebDrive(d); });
  std::fprintf(stderr, "spir_station: serving %s\n", web_->url().c_str());
}

// The robot side's own rule for a Twist (decodeTwist), so that the engine
// predicts what the robot will make of the command.
DriveInputs StationNode::webInputs(const web::DriveRequest& drive) const {
  Engine* engine = ready_engine_.load();
  const Kinematics k = engine ? engine->settings().robot.kinematics : fallback_kinematics_;
  geometry_msgs_msg_dds__Twist_ twist{};
  twist.linear.x = drive.linear_x;
  twist.angular.z = drive.angular_z;
  return decodeTwist(twist, k, 0.0)
      .value.value_or(DriveInputs{});  // finite: checked by the web side
}

void StationNode::onWebDrive(const web::DriveRequest& drive) {
  if (!web_driving_) return;  // the run has ended: the robot was left stopped
  sendCommand(now(), webInputs(drive));
}

void StationNode::applyViewRequest() {
  const std::optional<web::ViewRequest> request = web_->takeViewRequest();
  if (!request) return;
  std::lock_guard lock(mutex_);
  if (request->condition) {
    const samples::Condition c = samples::conditionFromName(*request->condition);
    view_ = viewFor(c, options_.link);
    shown_condition_ = c;
  }
  if (request->prediction) {
    view_.prediction.mode = *request->prediction ? PredictionMode::kCommands : PredictionMode::kOff;
  }
  if (request->ghost) view_.ghost.enabled = *request->ghost;
  if (engine_) engine_->setView(view_);
}

StationNode::~StationNode() {
  receiving_ = false;
  waitset_.wake();
  if (receiver_.joinable()) receiver_.join();
  if (recorder_) {
    try {
      recorder_->close();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "spir_station: --record: %s\n", e.what());
    }
  }
}

double StationNode::now() const {
  return toSeconds(StationClock::now());
}

void StationNode::receive() {
  while (receiving_) {
    waitset_.wait(0.1);
    description_in_.take([this](const std_msgs_msg_dds__String_& m) { onRobotDescription(m); });
    tf_in_.take([this](const tf2_msgs_msg_dds__TFMessage_& m) { onTransforms(m); });
    camera_info_in_.take([this](const sensor_msgs_msg_dds__CameraInfo_& m) { onCameraInfo(m); });
    replies_in_.take([this](const spir_msgs_msg_dds__ClockProbe_& m) { onReply(m, now()); });
    states_in_.take([this](const nav_msgs_msg_dds__Odometry_& m) { onState(m, now()); });
    images_in_.take([this](const sensor_msgs_msg_dds__CompressedImage_& m) { onImage(m, now()); });
  }
}

Engine* StationNode::buildEngineWhenDescribed() {
  if (engine_) return engine_.get();
  std::optional<RobotModel> model = self_.takeModel();
  if (!model) return nullptr;
  robot_ = self_.description();
  EngineSettings settings;
  settings.robot = robot_;
  settings.view = view_;
  if (options_.store_mb > 0) {
    settings.store.max_bytes = static_cast<std::size_t>(options_.store_mb) << 20;
    settings.store.decoded_cache_bytes = settings.store.max_bytes;
  }
  settings.uplink_delay = link_.command_delay;
  if (clock_in_use_) settings.clock = *clock_in_use_;
  engine_ = std::make_unique<Engine>(settings, std::move(*model));
  ready_engine_.store(engine_.get());
  return engine_.get();
}

void StationNode::useClock(ClockOffset clock) {
  clock_in_use_ = clock;
  if (engine_) engine_->setClockOffset(clock);
}

std::optional<ClockOffset> StationNode::currentClock(double now) {
  if (clock_mode_ == ClockMode::kNone) {
    if (options_.clock == ClockPolicy::kAuto && auto_decides_at_ < 0.0) {
      auto_decides_at_ = now + kAutoWait;  // the robot's first data: wait for a reply
    }
    const bool decided = options_.clock == ClockPolicy::kSynced ||
                         (options_.clock == ClockPolicy::kAuto && now >= auto_decides_at_);
    if (!decided) return std::nullopt;
    clock_mode_ = ClockMode::kSynced;
    envelope_.clear();
  }
  if (clock_mode_ == ClockMode::kSynced) {
    const ClockOffset wall = wallClockOffset();
    // chrony slews the wall clock: follow it, without resetting the engine each sample.
    if (!clock_in_use_ || std::abs(wall.robotMinusStation().count() -
                                   clock_in_use_->robotMinusStation().count()) > 1e-3) {
      useClock(wall);
    }
  }
  return clock_in_use_;
}

StationNode::Ready StationNode::arrived(Stream& stream, double now) {
  std::lock_guard lock(mutex_);
  ++stream.received;
  const std::optional<ClockOffset> clock = currentClock(now);
  Engine* engine = buildEngineWhenDescribed();
  if (engine && clock) {
    if (!held_states_.empty()) pushHeldStates(*clock);
    return {engine, *clock, true};
  }
  if (&stream != &states_) {  // states are held (hold())
    ++stream.refused[clock ? "before_description" : "before_clock_sync"];
  }
  return {};
}

void StationNode::refuse(Stream& stream, const std::string& reason) {
  std::lock_guard lock(mutex_);
  ++stream.refused[reason];
}

void StationNode::stored(Stream& stream, double now, RobotTime stamp, const ClockOffset& clock) {
  std::lock_guard lock(mutex_);
  storedLocked(stream, now, stamp, clock);
}

void StationNode::storedLocked(Stream& stream, double now, RobotTime stamp,
                               const ClockOffset& clock) {
  ++stream.stored;
  const double on_station = toSeconds(clock.toStation(stamp));
  stream.ages.push_back(now - on_station);
  if (&stream == &states_) envelope_.add(now, on_station);
  if (stream.first < 0.0) stream.first = now;
  stream.last = now;
}

namespace {
constexpr double kHeldStates = 10.0;          // s of states kept before the description
constexpr std::size_t kMaxHeldStates = 2000;  // and at most this many (40 s at 50 Hz)
}  // namespace

void StationNode::hold(double now, const RobotState& state) {
  std::lock_guard lock(mutex_);
  held_states_.push_back({now, state});
  while (held_states_.front().arrival < now - kHeldStates || held_states_.size() > kMaxHeldStates) {
    held_states_.pop_front();
    ++states_.refused[engine_ ? "before_clock_sync" : "before_description"];
  }
}

// Under mutex_, once the engine and the clock exist: the held states, with
// the robot's own kinematics' steering and ages from the clock now known.
void StationNode::pushHeldStates(const ClockOffset& clock) {
  for (HeldState& h : held_states_) {
    h.state.steering = steeringFromTwist(robot_.kinematics, h.state.speed, h.state.yaw_rate);
    const StateInsert outcome = engine_->pushState(h.state);
    if (outcome != StateInsert::kStored) {
      ++states_.refused[toString(outcome)];
      continue;
    }
    storedLocked(states_, h.arrival, h.state.stamp, clock);
  }
  held_states_.clear();
}

void StationNode::onState(const nav_msgs_msg_dds__Odometry_& m, double now) {
  {
    std::lock_guard lock(mutex_);
    self_.noteFrames(m.child_frame_id ? m.child_frame_id : "", {});
  }
  const Ready ready = arrived(states_, now);
  // A held state's steering is recomputed when it is pushed.
  const Decoded<RobotState> d = decodeOdometry(m, ready.ready ? robot_.kinematics : Kinematics{});
  if (!d.value) return refuse(states_, d.refused);
  if (!ready.ready) return hold(now, *d.value);
  const StateInsert outcome = ready.engine->pushState(*d.value);
  if (outcome != StateInsert::kStored) return refuse(states_, toString(outcome));
  stored(states_, now, d.value->stamp, ready.clock);
}

void StationNode::onImage(const sensor_msgs_msg_dds__CompressedImage_& m, double now) {
  {
    std::lock_guard lock(mutex_);
    self_.noteFrames({}, m.header.frame_id ? m.header.frame_id : "");
  }
  const Ready ready = arrived(images_, now);
  if (!ready.ready) return;  // refused and counted
  Decoded<ImageMessage> d = [&] {
    std::lock_guard lock(mutex_);  // the intrinsics and mount as they are now
    return decodeImage(m, self_.camera(), self_.robotTCamera());
  }();
  if (!d.value) return refuse(images_, d.refused);
  const RobotTime stamp = d.value->stamp;
  const RecordStore::InsertResult r = ready.engine->pushImage(std::move(*d.value));
  if (!r.ok()) return refuse(images_, toString(r.outcome));
  stored(images_, now, stamp, ready.clock);
}

void StationNode::onCameraInfo(const sensor_msgs_msg_dds__CameraInfo_& m) {
  std::lock_guard lock(mutex_);
  self_.onCameraInfo(m);
  buildEngineWhenDescribed();
}

void StationNode::onTransforms(const tf2_msgs_msg_dds__TFMessage_& m) {
  std::lock_guard lock(mutex_);
  self_.onTransforms(m);
  buildEngineWhenDescribed();
}

void StationNode::onRobotDescription(const std_msgs_msg_dds__String_& m) {
  std::lock_guard lock(mutex_);
  self_.onRobotDescription(m);
  buildEngineWhenDescribed();
}

void StationNode::onReply(const spir_msgs_msg_dds__ClockProbe_& m, double now) {
  const std::optional<double> t1 = fromTime(m.station_sent);
  const std::optional<double> t2 = fromTime(m.robot_received);
  const std::optional<double> t3 = fromTime(m.robot_sent);
  std::lock_guard lock(mutex_);
  if (options_.clock == ClockPolicy::kSynced) return;
  if (!t1 || !t2 || !t3 || !clock_.add(m.robot_session, *t1, *t2, *t3, now)) return;
  if (clock_mode_ != ClockMode::kProbe) envelope_.clear();
  clock_mode_ = ClockMode::kProbe;
  useClock(*clock_.offset());
}

void StationNode::sendProbe(double now) {
  next_probe_ = now + options_.probe_interval;
  if (options_.clock == ClockPolicy::kSynced) return;
  spir_msgs_msg_dds__ClockProbe_ probe{};
  probe.seq = ++probe_seq_;
  probe.station_sent = toTime(now);
  probes_out_.write(probe);
}

DriveInputs StationNode::operatorInputs(const FrameInfo& info, int key) {
  Inputs& in = *inputs_;
  if (key >= 0) in.keyboard.press(key);
  if (in.keyboard.quit()) in.quit = true;
  if (in.pursuit) {
    if (!info.has_background) return {};  // nothing to steer by yet
    RobotState drawn;
    drawn.world_T_robot = info.world_T_robot;
    return in.pursuit->command(drawn);
  }
  if (in.joysticks) {
    in.joysticks->update();
    return study::inputsFromAxes(study::AxisMapping{}, in.joysticks->axes(),
                                 study::ControlLimits{});
  }
  if (options_.driver == "web") {
    const auto drive = web_->drive(
        std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count());
    return drive ? webInputs(*drive) : DriveInputs{};  // the dead-man rule: stop
  }
  if (options_.driver == "none") return {};
  return in.keyboard.inputs();
}

void StationNode::sendCommand(double now, const DriveInputs& inputs) {
  std::lock_guard lock(command_mutex_);
  Engine* engine = ready_engine_.load();
  const Kinematics kinematics = engine ? engine->settings().robot.kinematics : fallback_kinematics_;
  if (twist_out_) {
    twist_out_->write(encodeTwist(inputs, kinematics));
  } else {
    const ClockOffset clock = engine ? engine->clockOffset() : wallClockOffset();
    twist_stamped_out_->write(encodeTwistStamped(
        inputs, kinematics, toSeconds(clock.toRobot(StationTime(Seconds(now))))));
  }
  if (engine) engine->pushCommand({StationTime(Seconds(now)), inputs.speed, inputs.steering});
  ++commands_sent_;
}

// Before the robot is described: a dark frame saying what the station waits for.
// The frame, its facts and, twice a second, the link's state to web clients.
void StationNode::publishWeb(const FrameInfo& info, const cv::Mat& frame, const FramesCsvRow& row,
                             double t) {
  const std::uint64_t wall = wallNanoseconds();
  nlohmann::json facts = frameRowJson(row);
  facts["condition"] = samples::conditionName(shown_condition_);
  Engine* engine = ready_engine_.load();
  std::optional<double> image_age, state_age;
  if (engine) {
    const double robot_now = toSeconds(engine->clockOffset().toRobot(info.t));
    if (info.has_background) image_age = robot_now - toSeconds(info.record_stamp);
    if (toSeconds(info.pose_stamp) > 0.0) state_age = robot_now - toSeconds(info.pose_stamp);
  }
  if (image_age) facts["image_age"] = *image_age;
  if (state_age) facts["state_age"] = *state_age;
  web_->frame(frame, std::move(facts), wall);
  if (t < next_link_) return;
  next_link_ = t + 0.5;
  nlohmann::json link = {{"stale", info.stale || !engine},
                         {"commands_sent", commands_sent_.load()},
                         {"driver", options_.driver}};
  if (image_age) link["image_age"] = *image_age;
  if (state_age) link["state_age"] = *state_age;
  web_->link(std::move(link), wall);
}

FrameInfo StationNode::waitingFrame(double now, cv::Mat& frame) {
  std::vector<std::string> lines{"spir_station: waiting for the robot to describe itself"};
  {
    std::lock_guard lock(mutex_);
    for (const std::string& w : self_.waitingFor()) lines.push_back("  " + w);
  }
  if (!clock_notice_.empty()) lines.push_back(clock_notice_);
  frame.setTo(cv::Scalar(32, 32, 32));
  int y = 40;
  for (const std::string& line : lines) {
    cv::putText(frame, line, {20, y}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(230, 230, 230), 1,
                cv::LINE_AA);
    y += 24;
  }
  FrameInfo info;
  info.t = StationTime(Seconds(now));
  info.stale = true;  // nothing can be shown yet
  return info;
}

// The clock check's verdict in the HUD's label (and on the waiting frame).
void StationNode::updateClockNotice() {
  std::string notice;
  {
    std::lock_guard lock(mutex_);
    notice = clockWarning(envelope_.lowest(), options_.clock_max_delay);
  }
  if (notice == clock_notice_) return;
  clock_notice_ = notice;
  if (Engine* engine = ready_engine_.load()) {
    ViewSettings v = view_;
    if (!notice.empty()) v.link_label += " | " + notice;
    engine->setView(v);
  }
}

void StationNode::record(const FrameInfo& info, const cv::Mat& frame, double t) {
  const std::uint64_t index = metrics_.frames();  // this frame's number, from 0
  metrics_.addEngineFrame(info, frame.size());
  if (was_stale_ && !info.stale) ++stale_recoveries_;
  was_stale_ = info.stale;
  if (info.has_background)
    shown_age_.push_back(toSeconds(ready_engine_.load()->clockOffset().toRobot(info.t)) -
                         toSeconds(info.record_stamp));
  if (csv_.is_open() || recorder_ || web_) {
    FramesCsvRow row;
    row.set("frame", std::to_string(index));
    row.set("t", formatFixed(toSeconds(info.t) - start_, 4));
    setFrameInfo(row, info);
    row.set("frame_ms", formatFixed(info.render_ms, 3));
    if (csv_.is_open()) csv_ << row.text() << '\n';
    if (recorder_) recorder_->frame(start_wall_ + toSeconds(info.t) - start_, row);
    if (web_) publishWeb(info, frame, row, t);
  }
  if (options_.stills_every > 0 && index % static_cast<std::uint64_t>(options_.stills_every) == 0) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06llu.png", static_cast<unsigned long long>(index));
    cv::imwrite((options_.out / "stills" / name).string(), frame);
  }
  if (!options_.video.empty()) {
    if (!video_.isOpened()) {
      video_.open(options_.video.string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'),
                  options_.fps, frame.size());
      if (!video_.isOpened()) throw std::runtime_error("cannot write " + options_.video.string());
    }
    video_.write(frame);
  }
}

void StationNode::run(const std::function<bool()>& stop) {
  int width = 0;
  int height = 0;
  if (const std::string why = samples::sizeRefusal(options_.size, width, height); !why.empty()) {
    throw std::invalid_argument("--size '" + options_.size + "': " + why);
  }
  cv::Mat frame(height, width, CV_8UC3);
  const double period = 1.0 / options_.fps;
  double next = now();
  while (!stop() && !inputs_->quit &&
         (options_.duration <= 0.0 || now() - start_ < options_.duration)) {
    const double t = now();
    if (t >= next_probe_) sendProbe(t);
    if (t >= next_notice_check_) {
      updateClockNotice();
      next_notice_check_ = t + 1.0;
    }
    Engine* engine = ready_engine_.load();
    const FrameInfo info =
        engine ? engine->renderFrame(StationTime(Seconds(t)), frame) : waitingFrame(t, frame);
    int key = -1;
    if (options_.window) {
      cv::imshow("spir_station", frame);
      key = cv::waitKeyEx(1);
    }
    sendCommand(t, operatorInputs(info, key));
    if (web_) applyViewRequest();
    record(info, frame, t);
    next = std::max(next + period, now());
    std::this_thread::sleep_for(std::chrono::duration<double>(next - now()));
  }
  ran_for_ = now() - start_;
  web_driving_ = false;
  sendCommand(now(), {});  // leave the robot stopped
  if (csv_.is_open()) csv_.close();
  if (video_.isOpened()) video_.release();
}

nlohmann::json StationNode::Stream::summary() const {
  return {{"received", received},
          {"stored", stored},
          {"rejected_by_reason", refused},
          {"rate_hz", rate(stored, first, last)},
          {"age_at_arrival_s", samples::distribution(ages)}};
}

namespace {

// What DDS itself dropped before the reader saw it.
nlohmann::json ddsLosses(const ReaderLosses& l) {
  return {{"sample_lost", l.lost},
          {"sample_rejected", l.rejected},
          {"last_rejected_reason", l.last_rejected_reason},
          {"oversize", l.oversize}};
}

}  // namespace

nlohmann::json StationNode::summary() const {
  std::lock_guard lock(mutex_);
  nlohmann::json j;
  j["condition"] = samples::conditionName(options_.condition);
  j["link"] = link_.name;
  j["security"] = options_.security.empty() ? "none" : "dds-security";
  j["ran_s"] = ran_for_;
  j["cpu_s"] = processCpuSeconds();
  j["start_wall_s"] = start_wall_;
  metrics_.writeTo(j);
  j["stale_recoveries"] = stale_recoveries_;
  j["states"] = states_.summary();
  j["states"]["dds_dropped"] = ddsLosses(states_in_.losses());
  j["images"] = images_.summary();
  j["images"]["shown_age_s"] = samples::distribution(shown_age_);
  j["images"]["dds_dropped"] = ddsLosses(images_in_.losses());
  j["commands"] = {{"sent", commands_sent_.load()},
                   {"driver", options_.driver},
                   {"type", options_.command_type},
                   {"topic", topics_.commands}};
  j["robot"] = self_.summary();
  if (recorder_)
    j["recording"] = {{"file", options_.record.string()}, {"messages", recorder_->counts()}};
  j["robot"]["engine_built"] = engine_ != nullptr;
  if (web_) j["web"] = web_->summary();
  const std::optional<ClockSample> best = clock_.best();
  const char* mode = clock_mode_ == ClockMode::kProbe    ? "probe"
                     : clock_mode_ == ClockMode::kSynced ? "synced"
                                                         : "none";
  const std::optional<double> lowest = envelope_.lowest();
  nlohmann::json& c = j["clock"];
  c["policy"] = toString(options_.clock);
  c["mode"] = mode;
  c["offset_s"] = clock_in_use_ ? clock_in_use_->robotMinusStation().count() : 0.0;
  c["round_trip_s"] = best ? best->delay : 0.0;
  c["exchanges"] = clock_.accepted();
  c["refused"] = clock_.refused();
  c["robot_sessions"] = clock_.sessions();
  c["lowest_state_delay_s"] = lowest ? nlohmann::json(*lowest) : nlohmann::json(nullptr);
  c["delay_samples"] = envelope_.samples();
  c["warning"] = clockWarning(lowest, options_.clock_max_delay);
  c["note"] =
      "robot minus station; ages use the estimate current at each arrival; the lowest state "
      "delay is over the last 10 s";
  return j;
}

}  // namespace spir::live
