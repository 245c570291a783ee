#pragma once
// The robot side of the live link (spir_robot): a RobotBody (robot_body.h;
// the simulated robot, or a real one), the link shaping (shaper.h) and the
// DDS endpoints, in one loop.
//
// Each controller tick (the body's period, 20 ms) the robot steps, offers
// its state to the uplink, and acts on the commands and clock probes whose
// downlink delay has passed. A camera frame is rendered and JPEG-encoded on a
// worker thread whenever the link would take an image, stamped with the
// capture time; the loop never waits for it. Stamps on the wire are the
// robot's wall clock (system_clock, seconds since 1970) plus clock_offset.
// Like a ROS 2 robot, it describes itself: the camera mount on /tf_static
// and its model as a URDF on /robot_description (both latched), and a
// camera_info with each image.
//
// Not thread-safe: run() drives everything from the calling thread (plus the
// one camera worker it owns).
#include "live/clock_sync.h"
#include "live/dds.h"
#include "live/messages.h"
#include "live/shaper.h"
#include "live/wire.h"

#include "live/robot_body.h"

#include <spir/log/link_model.h>
#include <spir/log/log.h>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>

namespace spir::live {

struct RobotOptions {
  std::string link = "paper-spir";  ///< preset name or scenario file
  double duration = 0.0;            ///< s; 0: until stopped
  std::optional<int> jpeg_quality;  ///< default: the link's
  double command_timeout = 1.0;     ///< s; stop when commands stop (0: never)
  /// The robot's own limits on a command: |speed| (m/s), and |steering|
  /// (rad, Ackermann: the description's max_steering) or |yaw rate| (rad/s,
  /// skid steer). A command beyond them is clamped and counted.
  double max_speed = 5.0;
  double max_yaw_rate = 3.0;
  double clock_offset = 0.0;  ///< s added to the wire stamps
  std::optional<std::uint32_t> domain;
  std::string ros_namespace;
  std::filesystem::path security;  ///< identity folder (scripts/live-keys); empty: plain DDS
  std::uint64_t seed = 7;
  std::filesystem::path out;
};

class RobotNode {
 public:
  /// Throws for bad options, a link the model refuses, or DDS failing to start.
  RobotNode(const RobotOptions& options, std::unique_ptr<RobotBody> body);
  ~RobotNode();

  /// Runs in real time until the duration has passed or stop() returns true.
  void run(const std::function<bool()>& stop);
  nlohmann::json summary() const;

  const std::string& linkName() const { return link_.name; }
  std::uint64_t session() const { return session_; }
  const Topics& topics() const { return topics_; }

 private:
  struct Capture {
    double t = 0.0;  // run time of the capture
    RobotState state;
    std::vector<std::uint8_t> jpeg;
  };

  double wire(double t) const { return epoch_ + t + options_.clock_offset; }
  void tick(double t);
  void takeInbound(double t);
  DriveInputs withinLimits(const DriveInputs& asked);
  void applyCommand(double t, const DriveInputs& inputs);
  void answerProbe(double t, spir_msgs_msg_dds__ClockProbe_ probe);
  void capture(double t);
  void publishState(const RobotState& state);
  void publishImage(const Capture& capture);
  void describeItself(const RobotDescription& robot);
  void watchdog(double t);

  RobotOptions options_;
  std::unique_ptr<RobotBody> body_;
  LinkSettings link_;
  std::uint64_t session_;
  Topics topics_;
  Uplink uplink_;
  Downlink downlink_;
  double epoch_ = 0.0;  // wall clock at run time 0, s since 1970

  Participant participant_;
  Writer<nav_msgs_msg_dds__Odometry_> states_out_;
  Writer<sensor_msgs_msg_dds__CompressedImage_> images_out_;
  Writer<spir_msgs_msg_dds__ClockProbe_> replies_out_;
  Writer<sensor_msgs_msg_dds__CameraInfo_> camera_info_out_;
  Writer<tf2_msgs_msg_dds__TFMessage_> tf_static_out_;
  Writer<std_msgs_msg_dds__String_> description_out_;
  Reader<geometry_msgs_msg_dds__Twist_> commands_in_;
  Reader<spir_msgs_msg_dds__ClockProbe_> probes_in_;

  RobotState state_;                              // the newest tick's
  std::future<std::shared_ptr<Capture>> camera_;  // the frame being rendered
  std::unique_ptr<LogWriter> log_;
  double last_command_t_ = -1.0;
  double last_logged_command_ = -1.0;
  double last_steering_ = 0.0;
  bool stopped_by_watchdog_ = false;

  // Counts for the summary.
  double ran_for_ = 0.0;
  std::uint64_t states_published_ = 0;
  std::uint64_t images_published_ = 0;
  std::uint64_t captures_ = 0;
  std::vector<double> capture_to_offer_s_;  // per image offered
  std::uint64_t commands_received_ = 0;
  std::uint64_t commands_applied_ = 0;
  std::uint64_t commands_refused_ = 0;
  std::uint64_t commands_clamped_ = 0;
  std::uint64_t probes_answered_ = 0;
  std::uint64_t watchdog_stops_ = 0;
};

}  // namespace spir::live
