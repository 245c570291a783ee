#include "live/station_node.h"
#include <spir/engine/robot_file.h>
#include <spir/util/format.h>

#include "live/wire.h"

#include "input/controls.h"
#include "input/joystick.h"
#include "replay/conditions.h"
#include "replay/front_view.h"
#include "sim/course.h"
#include "sim/simulator.h"

#include <spir/engine/pose.h>
#include <spir/log/frames_csv.h>

#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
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

StationNode::StationNode(const StationOptions& options)
    : options_(options),
      link_(liveLink(options.link)),
      topics_(topicsFor(options.ros_namespace)),
      robot_(options.robot.empty()
                 ? samples::Simulator::robotFor(samples::SimSettings{})
                 : loadRobot(options.robot, samples::Simulator::robotFor(samples::SimSettings{}))),
      participant_(domainId(options.domain)),
      states_in_(participant_, nav_msgs_msg_dds__Odometry__desc, topics_.states,
                 StreamQos::kStates),
      images_in_(participant_, sensor_msgs_msg_dds__CompressedImage__desc, topics_.images,
                 StreamQos::kImages),
      replies_in_(participant_, spir_msgs_msg_dds__ClockProbe__desc, topics_.replies,
                  StreamQos::kClock),
      commands_out_(participant_, geometry_msgs_msg_dds__Twist__desc, topics_.commands,
                    StreamQos::kCommands),
      probes_out_(participant_, spir_msgs_msg_dds__ClockProbe__desc, topics_.probes,
                  StreamQos::kClock),
      waitset_(participant_),
      inputs_(std::make_unique<Inputs>()) {
  if (!robot_.camera) {
    throw std::invalid_argument("--robot: the description has no camera intrinsics");
  }
  if (!(options.fps >= 1.0 && options.fps <= 240.0)) {
    throw std::invalid_argument("--fps: must lie in [1, 240]");
  }
  EngineSettings settings;
  settings.robot = robot_;
  settings.view = viewFor(options.condition, options.link);
  settings.uplink_delay = link_.command_delay;
  engine_ = std::make_unique<Engine>(settings, robotModelFor(robot_));
  if (options.driver == "pursuit") {
    inputs_->pursuit.emplace(inputs_->course, robot_.kinematics, options.speed, 4.0, 0);
  } else if (options.driver == "joystick") {
    inputs_->joysticks = std::make_unique<study::Joysticks>();
    if (!inputs_->joysticks->open(0)) throw std::runtime_error("--driver joystick: no joystick");
  } else if (options.driver != "keyboard" && options.driver != "none") {
    throw std::invalid_argument("--driver: keyboard, joystick, pursuit or none");
  }
  if (!options.out.empty()) {
    std::filesystem::create_directories(options.out);
    csv_.open(options.out / "frames.csv");
    if (!csv_) throw std::runtime_error("cannot write " + (options.out / "frames.csv").string());
    csv_ << framesCsvHeader() << '\n';
    if (options.stills_every > 0) std::filesystem::create_directories(options.out / "stills");
  }
  waitset_.attach(states_in_.id());
  waitset_.attach(images_in_.id());
  waitset_.attach(replies_in_.id());
  start_ = toSeconds(StationClock::now());
  receiver_ = std::thread([this] { receive(); });
}

StationNode::~StationNode() {
  receiving_ = false;
  waitset_.wake();
  if (receiver_.joinable()) receiver_.join();
}

double StationNode::now() const {
  return toSeconds(StationClock::now());
}

void StationNode::receive() {
  while (receiving_) {
    waitset_.wait(0.1);
    states_in_.take([this](const nav_msgs_msg_dds__Odometry_& m) { onState(m, now()); });
    images_in_.take([this](const sensor_msgs_msg_dds__CompressedImage_& m) { onImage(m, now()); });
    replies_in_.take([this](const spir_msgs_msg_dds__ClockProbe_& m) { onReply(m, now()); });
  }
}

std::optional<ClockOffset> StationNode::arrived(Stream& stream) {
  std::lock_guard lock(mutex_);
  ++stream.received;
  return clock_.offset();
}

void StationNode::refuse(Stream& stream, const std::string& reason) {
  std::lock_guard lock(mutex_);
  ++stream.refused[reason];
}

void StationNode::stored(Stream& stream, double now, RobotTime stamp, const ClockOffset& clock) {
  std::lock_guard lock(mutex_);
  ++stream.stored;
  stream.ages.push_back(now - toSeconds(clock.toStation(stamp)));
  if (stream.first < 0.0) stream.first = now;
  stream.last = now;
}

void StationNode::onState(const nav_msgs_msg_dds__Odometry_& m, double now) {
  const Decoded<RobotState> d = decodeOdometry(m, robot_.kinematics);
  const std::optional<ClockOffset> clock = arrived(states_);
  if (!d.value) return refuse(states_, d.refused);
  if (!clock) return refuse(states_, "before_clock_sync");
  const StateInsert outcome = engine_->pushState(*d.value);
  if (outcome != StateInsert::kStored) return refuse(states_, toString(outcome));
  stored(states_, now, d.value->stamp, *clock);
}

void StationNode::onImage(const sensor_msgs_msg_dds__CompressedImage_& m, double now) {
  Decoded<ImageMessage> d = decodeImage(m, *robot_.camera, robot_.robot_T_camera);
  const std::optional<ClockOffset> clock = arrived(images_);
  if (!d.value) return refuse(images_, d.refused);
  if (!clock) return refuse(images_, "before_clock_sync");
  const RobotTime stamp = d.value->stamp;
  const RecordStore::InsertResult r = engine_->pushImage(std::move(*d.value));
  if (!r.ok()) return refuse(images_, toString(r.outcome));
  stored(images_, now, stamp, *clock);
}

void StationNode::onReply(const spir_msgs_msg_dds__ClockProbe_& m, double now) {
  const std::optional<double> t1 = fromTime(m.station_sent);
  const std::optional<double> t2 = fromTime(m.robot_received);
  const std::optional<double> t3 = fromTime(m.robot_sent);
  std::lock_guard lock(mutex_);
  if (!t1 || !t2 || !t3 || !clock_.add(m.robot_session, *t1, *t2, *t3, now)) return;
  engine_->setClockOffset(*clock_.offset());
}

void StationNode::sendProbe(double now) {
  spir_msgs_msg_dds__ClockProbe_ probe{};
  probe.seq = ++probe_seq_;
  probe.station_sent = toTime(now);
  probes_out_.write(probe);
  next_probe_ = now + options_.probe_interval;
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
  if (options_.driver == "none") return {};
  return in.keyboard.inputs();
}

void StationNode::sendCommand(double now, const DriveInputs& inputs) {
  commands_out_.write(encodeTwist(inputs, robot_.kinematics));
  engine_->pushCommand({StationTime(Seconds(now)), inputs.speed, inputs.steering});
  ++commands_sent_;
}

void StationNode::record(const FrameInfo& info, const cv::Mat& frame) {
  const std::uint64_t index = metrics_.frames();  // this frame's number, from 0
  metrics_.addEngineFrame(info, frame.size());
  if (was_stale_ && !info.stale) ++stale_recoveries_;
  was_stale_ = info.stale;
  if (info.has_background)
    shown_age_.push_back(toSeconds(engine_->clockOffset().toRobot(info.t)) -
                         toSeconds(info.record_stamp));
  if (csv_.is_open()) {
    FramesCsvRow row;
    row.set("frame", std::to_string(index));
    row.set("t", formatFixed(toSeconds(info.t) - start_, 4));
    setFrameInfo(row, info);
    row.set("frame_ms", formatFixed(info.render_ms, 3));
    csv_ << row.text() << '\n';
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
  if (!samples::parseSize(options_.size, width, height)) {
    throw std::invalid_argument("--size '" + options_.size + "': expected WIDTHxHEIGHT");
  }
  cv::Mat frame(height, width, CV_8UC3);
  const double period = 1.0 / options_.fps;
  double next = now();
  while (!stop() && !inputs_->quit &&
         (options_.duration <= 0.0 || now() - start_ < options_.duration)) {
    const double t = now();
    if (t >= next_probe_) sendProbe(t);
    const FrameInfo info = engine_->renderFrame(StationTime(Seconds(t)), frame);
    int key = -1;
    if (options_.window) {
      cv::imshow("spir_station", frame);
      key = cv::waitKeyEx(1);
    }
    sendCommand(t, operatorInputs(info, key));
    record(info, frame);
    next = std::max(next + period, now());
    std::this_thread::sleep_for(std::chrono::duration<double>(next - now()));
  }
  ran_for_ = now() - start_;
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

nlohmann::json StationNode::summary() const {
  std::lock_guard lock(mutex_);
  nlohmann::json j;
  j["condition"] = samples::conditionName(options_.condition);
  j["link"] = link_.name;
  j["ran_s"] = ran_for_;
  metrics_.writeTo(j);
  j["stale_recoveries"] = stale_recoveries_;
  j["states"] = states_.summary();
  j["images"] = images_.summary();
  j["images"]["shown_age_s"] = samples::distribution(shown_age_);
  j["commands"] = {{"sent", commands_sent_}, {"driver", options_.driver}};
  const std::optional<ClockSample> best = clock_.best();
  j["clock"] = {{"offset_s", best ? best->offset : 0.0},
                {"round_trip_s", best ? best->delay : 0.0},
                {"exchanges", clock_.accepted()},
                {"refused", clock_.refused()},
                {"robot_sessions", clock_.sessions()},
                {"note", "robot minus station; ages use the estimate current at each arrival"}};
  return j;
}

}  // namespace spir::live
