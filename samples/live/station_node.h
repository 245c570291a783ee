#pragma once
// The operator's side of the live link (spir_station): DDS in, a spir::Engine,
// the view in a window or offscreen, the operator's commands out.
//
// A receiver thread waits on the readers (odometry, images, camera_info,
// /tf_static, /robot_description, clock replies) and pushes what arrives
// into the engine at once (the engine is thread-safe for pushes), stamping
// each with its arrival on the station clock. The calling thread runs the
// display at a fixed rate: a clock probe every probe_interval (unless the
// clock policy is synced), the operator's inputs (keyboard, a joystick
// through SDL2, or the samples' pure-pursuit driver on the drawn pose), a
// command published (Twist or TwistStamped) and pushed into the engine each
// frame, a frame rendered, shown and logged.
//
// The robot describes itself (self_description.h): the engine is built once
// its model, intrinsics and camera mount are known, from files or topics;
// until then each frame says what the station waits for, and what arrives
// is refused as "before_description". Until the clock policy can place robot
// stamps on the station clock (clock_sync.h), images are refused as
// "before_clock_sync". States that come before either are held (the last
// 10 s) and pushed once both are known, so that the first images find their
// capture poses.
//
// Outputs in `out` (when given): frames.csv (docs/log-format.md) and
// summary.json; stills and a video when asked.
//
// Not thread-safe: run() from one thread; summary() after it returns.
#include "live/clock_sync.h"
#include "live/dds.h"
#include "live/messages.h"
#include "live/recorder.h"
#include "live/self_description.h"
#include "replay/conditions.h"
#include "replay/summary.h"
#include "web/station_server.h"

#include <spir/engine/engine.h>
#include <spir/log/link_model.h>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>

#include <atomic>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace spir::live {

struct StationOptions {
  samples::Condition condition = samples::Condition::kSpir;  ///< B, C or D
  std::string link = "paper-spir";  ///< the link the operator is told of: its command delay
  std::string size = "640x480";
  double fps = 15.0;
  double duration = 0.0;            ///< s; 0: until stopped
  bool window = true;               ///< false: offscreen
  std::string driver = "keyboard";  ///< keyboard, joystick, pursuit, web or none
  double speed = 1.0;               ///< m/s, the pursuit driver
  std::optional<std::uint32_t> domain;
  std::string ros_namespace;
  std::filesystem::path security;     ///< identity folder (scripts/live-keys); empty: plain DDS
  std::filesystem::path robot;        ///< description file; empty: /robot_description
  std::filesystem::path camera_info;  ///< camera_info YAML; empty: the camera_info topic
  std::vector<std::filesystem::path> package_path;  ///< folders holding ROS packages
  TopicRemap topics;                                ///< --topic KEY:=NAME
  std::string command_type = "twist";               ///< twist or twist-stamped
  ClockPolicy clock = ClockPolicy::kAuto;
  double clock_max_delay = 3.0;  ///< s; a lowest state delay beyond it is flagged
  std::filesystem::path out;
  /// An MCAP file: what the station received, as it arrived, and the frames
  /// it drew (live/recorder.h); empty: none.
  std::filesystem::path record;
  /// --serve: the view and the controls in a browser and in Foxglove
  /// (web/station_server.h); none when empty. 0: a free port.
  std::optional<std::uint16_t> serve_port;
  std::string serve_bind = "127.0.0.1";
  /// Needed in the URL when set; off loopback one is made when none is given.
  std::string serve_token;
  std::filesystem::path serve_certificate;  ///< PEM; with the key, https and wss
  std::filesystem::path serve_key;
  int serve_quality = 80;  ///< JPEG quality of the view sent
  int serve_width = 0;     ///< px; 0: the view's own width
  /// MiB of JPEGs the station keeps, and as much decoded; 0: the engine's
  /// defaults (RecordStore::Options).
  int store_mb = 0;
  int stills_every = 0;         ///< a PNG every N frames into out/stills
  std::filesystem::path video;  ///< a video file to write
  double probe_interval = 0.2;  ///< s
};

class StationNode {
 public:
  /// Throws for bad options or when DDS cannot start.
  explicit StationNode(const StationOptions& options);
  ~StationNode();

  /// Runs until the duration has passed, the operator quits, or stop() is true.
  void run(const std::function<bool()>& stop);
  nlohmann::json summary() const;
  const Topics& topics() const { return topics_; }

 private:
  // What arrived on one stream (states or images), guarded by mutex_.
  struct Stream {
    std::uint64_t received = 0;
    std::uint64_t stored = 0;
    std::map<std::string, std::uint64_t> refused;  // by reason
    std::vector<double> ages;  // s at arrival: station time - stamp on the station clock
    double first = -1.0;       // station time of the first and last stored
    double last = -1.0;
    nlohmann::json summary() const;
  };

  void openInputs();
  void openOutputs();
  void openRecording();
  void openWeb();
  // The taps on the readers: the recording's and the web's odometry.
  void setTaps();
  // A drive request from the web client holding the controls (the server's
  // thread): sent on DDS at once.
  void onWebDrive(const web::DriveRequest& drive);
  DriveInputs webInputs(const web::DriveRequest& drive) const;
  void applyViewRequest();
  void publishWeb(const FrameInfo& info, const cv::Mat& frame, const FramesCsvRow& row, double t);
  void receive();
  void onState(const nav_msgs_msg_dds__Odometry_& m, double now);
  void onImage(const sensor_msgs_msg_dds__CompressedImage_& m, double now);
  void onReply(const spir_msgs_msg_dds__ClockProbe_& m, double now);
  void onCameraInfo(const sensor_msgs_msg_dds__CameraInfo_& m);
  void onTransforms(const tf2_msgs_msg_dds__TFMessage_& m);
  void onRobotDescription(const std_msgs_msg_dds__String_& m);
  // Under mutex_: the engine once the robot is described; the clock as the
  // policy places robot stamps now (empty: not yet).
  Engine* buildEngineWhenDescribed();
  std::optional<ClockOffset> currentClock(double now);
  void useClock(ClockOffset clock);
  // Counts an arrival; the engine and the clock estimate when both are ready
  // (else the arrival is refused and counted, and `engine` is null).
  struct Ready {
    Engine* engine = nullptr;  // null before the robot is described
    ClockOffset clock;
    bool ready = false;  // engine and clock both known
  };
  Ready arrived(Stream& stream, double now);
  void refuse(Stream& stream, const std::string& reason);
  void stored(Stream& stream, double now, RobotTime stamp, const ClockOffset& clock);
  void storedLocked(Stream& stream, double now, RobotTime stamp, const ClockOffset& clock);
  // States that came before the description or the clock, held (the last
  // kHeldStates s) so that the first images find their capture poses; pushed
  // once both are known.
  void hold(double now, const RobotState& state);
  void pushHeldStates(const ClockOffset& clock);
  void sendProbe(double now);
  DriveInputs operatorInputs(const FrameInfo& info, int key);
  void sendCommand(double now, const DriveInputs& inputs);
  FrameInfo waitingFrame(double now, cv::Mat& frame);
  void updateClockNotice();
  void record(const FrameInfo& info, const cv::Mat& frame, double t);
  double now() const;

  StationOptions options_;
  LinkSettings link_;
  Topics topics_;
  ViewSettings view_;
  // The samples' robot's, for commands before the robot is described (set up once).
  Kinematics fallback_kinematics_;
  double start_ = 0.0;       // station clock at construction
  double start_wall_ = 0.0;  // the same instant on the station's wall clock

  Participant participant_;
  Reader<nav_msgs_msg_dds__Odometry_> states_in_;
  Reader<sensor_msgs_msg_dds__CompressedImage_> images_in_;
  Reader<sensor_msgs_msg_dds__CameraInfo_> camera_info_in_;
  Reader<tf2_msgs_msg_dds__TFMessage_> tf_in_;
  Reader<std_msgs_msg_dds__String_> description_in_;
  Reader<spir_msgs_msg_dds__ClockProbe_> replies_in_;
  std::optional<Writer<geometry_msgs_msg_dds__Twist_>> twist_out_;
  std::optional<Writer<geometry_msgs_msg_dds__TwistStamped_>> twist_stamped_out_;
  Writer<spir_msgs_msg_dds__ClockProbe_> probes_out_;
  WaitSet waitset_;

  mutable std::mutex mutex_;  // guards what the receiver writes below
  SelfDescription self_;
  std::unique_ptr<Engine> engine_;  // built once; read through ready_engine_
  std::atomic<Engine*> ready_engine_{nullptr};
  RobotDescription robot_;  // the engine's robot, once built
  ClockSync clock_;
  enum class ClockMode { kNone, kSynced, kProbe } clock_mode_ = ClockMode::kNone;
  double auto_decides_at_ = -1.0;  // station time; auto's wait for a reply ends
  std::optional<ClockOffset> clock_in_use_;
  DelayEnvelope envelope_;
  Stream states_;
  Stream images_;
  struct HeldState {
    double arrival;
    RobotState state;
  };
  std::deque<HeldState> held_states_;
  std::atomic<bool> receiving_{true};
  std::thread receiver_;

  // The display thread's own.
  struct Inputs;
  std::unique_ptr<Inputs> inputs_;
  samples::Condition shown_condition_;  // the view's condition now (the web may change it)
  std::uint32_t probe_seq_ = 0;
  double next_probe_ = 0.0;
  std::mutex command_mutex_;  // one command written at a time (display and web threads)
  std::atomic<std::uint64_t> commands_sent_{0};
  std::ofstream csv_;
  std::unique_ptr<SessionRecorder> recorder_;  // --record; closed once the receiver has stopped
  cv::VideoWriter video_;
  int stale_recoveries_ = 0;
  bool was_stale_ = false;
  samples::FrameMetrics metrics_;
  std::vector<double> shown_age_;
  double ran_for_ = 0.0;
  std::string clock_notice_;
  double next_notice_check_ = 0.0;
  double next_link_ = 0.0;
  std::atomic<bool> web_driving_{true};  // false once run() has left the robot stopped
  nlohmann::json web_summary_;
  // Last: its thread, which calls onWebDrive, stops before the writers go.
  std::unique_ptr<web::StationServer> web_;
};

}  // namespace spir::live
