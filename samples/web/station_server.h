#pragma once
// spir_station's side of the web (spir_station --serve): what the station
// offers over the Foxglove WebSocket protocol, and what it takes back.
//
// Channels offered (docs/browser.md):
//   /spir/view   foxglove_msgs/msg/CompressedImage (CDR): the composed view
//                as JPEG, encoded only while a client watches
//   /spir/frame  JSON: the frame's facts (frames.csv's columns, the ages of
//                the drawn image and state, the condition)
//   /odom        nav_msgs/msg/Odometry (CDR): the robot's, as it arrived
//   /spir/link   JSON: STALE, ages, who holds the controls, clients
// Taken from clients: geometry_msgs/msg/Twist on any topic (JSON or CDR; the
// Teleop panel's), spir's view settings on /spir/view_settings and control
// requests on /spir/control (JSON; controls.h).
//
// A drive request from the client that holds the controls goes to the
// station's handler at once, on the server's thread (it writes DDS there).
// The dead-man rule on this side: a drive is current for `dead_man` s; when
// the holder's newest drive is older, or the holder's socket closes, drive()
// says stop.
//
// Thread-safe: frame(), odometry(), link(), drive(), takeViewRequest() and
// summary() from any thread; the handler runs on the server's thread.
#include "web/controls.h"
#include "web/server.h"

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace spir::web {

struct StationServerOptions {
  ServerOptions server;
  int jpeg_quality = 80;  ///< 1..100
  int width = 0;          ///< px of the view sent; 0: the view's own
  double dead_man = 0.5;  ///< s a drive request stays current
  bool may_drive = true;  ///< false: the station has another driver; drives are refused
  std::string driver;     ///< the other driver's name, for the refusal
};

class StationServer {
 public:
  /// Called on the server's thread with the holder's drive request.
  using OnDrive = std::function<void(const DriveRequest&)>;
  StationServer(StationServerOptions options, OnDrive on_drive);
  ~StationServer();

  std::string url() const;
  std::uint16_t port() const;
  /// One composed frame (BGR) and its facts, composed at `wall_ns` (ns since
  /// the epoch): the facts always, the view when a client watches it.
  void frame(const cv::Mat& view, nlohmann::json facts, std::uint64_t wall_ns);
  /// An Odometry message's CDR bytes as they arrived.
  void odometry(std::string_view cdr, std::uint64_t wall_ns);
  /// The link's state; the server adds who holds the controls.
  void link(nlohmann::json state, std::uint64_t wall_ns);
  /// The holder's newest drive while it is current (wall clock, s since the
  /// epoch); nullopt: stop.
  std::optional<DriveRequest> drive(double wall_s) const;
  /// The newest view request not yet taken.
  std::optional<ViewRequest> takeViewRequest();
  nlohmann::json summary() const;

 private:
  void onMessage(std::uint64_t client, const ClientChannel& channel, std::string_view payload);
  void onDrive(std::uint64_t client, const DriveRequest& drive);
  void onControl(std::uint64_t client, ControlRequest request);
  void onClose(std::uint64_t client);
  void announce(std::uint64_t holder);
  void publishJson(std::uint32_t channel, const nlohmann::json& value, std::uint64_t wall_ns);

  StationServerOptions options_;
  OnDrive on_drive_;
  mutable std::mutex mutex_;  // guards what follows
  Controls controls_;
  std::optional<DriveRequest> drive_;
  double drive_at_ = 0.0;  // wall s of drive_'s arrival
  std::optional<ViewRequest> view_request_;
  std::uint64_t drives_ = 0;
  std::uint64_t drives_refused_ = 0;
  std::uint64_t view_frames_ = 0;
  std::uint64_t last_warned_ = 0;  // client last told it does not hold the controls
  double warned_at_ = 0.0;
  std::vector<double> key_to_dds_ms_;
  std::vector<double> encode_ms_;
  std::size_t clients_most_ = 0;
  std::unique_ptr<Server> server_;  // last: its thread stops first
};

}  // namespace spir::web
