#pragma once
// The operator's side of the live link (spir_station): DDS in, a spir::Engine,
// the view in a window or offscreen, the operator's commands out.
//
// A receiver thread waits on the image, state and clock-reply readers and
// pushes what arrives into the engine at once (the engine is thread-safe for
// pushes), stamping each with its arrival on the station clock. The calling
// thread runs the display at a fixed rate: a clock probe every
// probe_interval, the operator's inputs (keyboard, a joystick through SDL2,
// or the samples' pure-pursuit driver on the drawn pose), a command published
// and pushed into the engine each frame, a frame rendered, shown and logged.
//
// Until the first clock reply the station cannot place robot stamps on its
// clock, so what arrives before it is dropped (counted "before_clock_sync").
//
// Outputs in `out` (when given): frames.csv (docs/log-format.md) and
// summary.json; stills and a video when asked.
//
// Not thread-safe: run() from one thread; summary() after it returns.
#include "live/clock_sync.h"
#include "live/dds.h"
#include "live/messages.h"
#include "replay/conditions.h"
#include "replay/summary.h"

#include <spir/engine/engine.h>
#include <spir/log/link_model.h>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <opencv2/videoio.hpp>

#include <atomic>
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
  std::string driver = "keyboard";  ///< keyboard, joystick, pursuit or none
  double speed = 1.0;               ///< m/s, the pursuit driver
  std::optional<std::uint32_t> domain;
  std::string ros_namespace;
  std::filesystem::path robot;  ///< description file; default: spir_robot's robot
  std::filesystem::path out;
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

  void receive();
  void onState(const nav_msgs_msg_dds__Odometry_& m, double now);
  void onImage(const sensor_msgs_msg_dds__CompressedImage_& m, double now);
  void onReply(const spir_msgs_msg_dds__ClockProbe_& m, double now);
  // Counts an arrival; the clock estimate (empty before the first exchange).
  std::optional<ClockOffset> arrived(Stream& stream);
  void refuse(Stream& stream, const std::string& reason);
  void stored(Stream& stream, double now, RobotTime stamp, const ClockOffset& clock);
  void sendProbe(double now);
  DriveInputs operatorInputs(const FrameInfo& info, int key);
  void sendCommand(double now, const DriveInputs& inputs);
  void record(const FrameInfo& info, const cv::Mat& frame);
  double now() const;

  StationOptions options_;
  LinkSettings link_;
  Topics topics_;
  RobotDescription robot_;
  std::unique_ptr<Engine> engine_;
  double start_ = 0.0;  // station clock at construction

  Participant participant_;
  Reader<nav_msgs_msg_dds__Odometry_> states_in_;
  Reader<sensor_msgs_msg_dds__CompressedImage_> images_in_;
  Reader<spir_msgs_msg_dds__ClockProbe_> replies_in_;
  Writer<geometry_msgs_msg_dds__Twist_> commands_out_;
  Writer<spir_msgs_msg_dds__ClockProbe_> probes_out_;
  WaitSet waitset_;
  std::atomic<bool> receiving_{true};
  std::thread receiver_;

  mutable std::mutex mutex_;  // guards what the receiver writes below
  ClockSync clock_;
  Stream states_;
  Stream images_;

  // The display thread's own.
  struct Inputs;
  std::unique_ptr<Inputs> inputs_;
  std::uint32_t probe_seq_ = 0;
  double next_probe_ = 0.0;
  std::uint64_t commands_sent_ = 0;
  std::ofstream csv_;
  cv::VideoWriter video_;
  int stale_recoveries_ = 0;
  bool was_stale_ = false;
  samples::FrameMetrics metrics_;
  std::vector<double> shown_age_;
  double ran_for_ = 0.0;
};

}  // namespace spir::live
