#include "web/station_server.h"

#include "replay/summary.h"

#include <spir/engine/jpeg.h>
#include <spir/log/mcap_log.h>
#include <spir/log/ros2.h>

#include <opencv2/imgproc.hpp>

#include <chrono>

namespace spir::web {

using nlohmann::json;

namespace {

// Channel ids, as advertised.
constexpr std::uint32_t kView = 1;
constexpr std::uint32_t kFrame = 2;
constexpr std::uint32_t kOdometry = 3;
constexpr std::uint32_t kLink = 4;

constexpr const char* kLinkSchema = R"json({"type":"object","title":"spir link state",
"description":"spir_station's link: STALE, the ages (s) of the newest state and image, who holds the controls (a client id, 0: nobody), the clients connected",
"properties":{"stale":{"type":"boolean"},"state_age":{"type":"number"},"image_age":{"type":"number"},
"controller":{"type":"integer"},"clients":{"type":"integer"}}})json";

std::vector<ServerChannel> stationChannels() {
  return {
      {kView, "/spir/view", "cdr", std::string(ros2::kFoxgloveCompressedImage),
       ros2::definition(ros2::kFoxgloveCompressedImage), "ros2msg"},
      {kFrame, "/spir/frame", "json", "spir/frame", frameRowSchema(), "jsonschema"},
      {kOdometry, "/odom", "cdr", std::string(ros2::kOdometry), ros2::definition(ros2::kOdometry),
       "ros2msg"},
      {kLink, "/spir/link", "json", "spir/link", kLinkSchema, "jsonschema"},
  };
}

double wallSeconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

bool isTwist(const ClientChannel& c) {
  return c.schema_name == "geometry_msgs/msg/Twist" || c.schema_name == "geometry_msgs/Twist";
}

}  // namespace

StationServer::StationServer(StationServerOptions options, OnDrive on_drive)
    : options_(std::move(options)), on_drive_(std::move(on_drive)) {
  server_ = std::make_unique<Server>(
      options_.server, stationChannels(),
      [this](std::uint64_t client, const ClientChannel& channel, std::string_view payload) {
        onMessage(client, channel, payload);
      },
      [this](std::uint64_t client) { onClose(client); });
}

StationServer::~StationServer() {
  server_.reset();  // its thread stops before the members it calls into go
}

std::string StationServer::url() const {
  return server_->url();
}

std::uint16_t StationServer::port() const {
  return server_->port();
}

void StationServer::frame(const cv::Mat& view, json facts, std::uint64_t wall_ns) {
  publishJson(kFrame, facts, wall_ns);
  if (!server_->wanted(kView)) return;
  const auto start = std::chrono::steady_clock::now();
  cv::Mat sent = view;
  if (options_.width > 0 && options_.width < view.cols) {
    const int height = std::max(1, view.rows * options_.width / view.cols);
    cv::resize(view, sent, cv::Size(options_.width, height), 0, 0, cv::INTER_AREA);
  }
  const std::vector<std::uint8_t> jpeg = encodeJpeg(sent, options_.jpeg_quality);
  ros2::FoxgloveCompressedImage m;
  m.timestamp.sec = static_cast<std::int32_t>(wall_ns / 1000000000u);
  m.timestamp.nanosec = static_cast<std::uint32_t>(wall_ns % 1000000000u);
  m.frame_id = "spir_view";
  m.data.assign(jpeg.begin(), jpeg.end());
  m.format = "jpeg";
  server_->publish(kView, wall_ns, std::make_shared<const std::string>(ros2::encode(m)));
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::lock_guard lock(mutex_);
  ++view_frames_;
  if (encode_ms_.size() < 100000) encode_ms_.push_back(ms);
}

void StationServer::odometry(std::string_view cdr, std::uint64_t wall_ns) {
  server_->publish(kOdometry, wall_ns, std::make_shared<const std::string>(cdr));
}

void StationServer::link(json state, std::uint64_t wall_ns) {
  {
    std::lock_guard lock(mutex_);
    state["controller"] = controls_.holder();
    const std::size_t clients = server_->clients().size();
    state["clients"] = clients;
    clients_most_ = std::max(clients_most_, clients);
  }
  publishJson(kLink, state, wall_ns);
}

void StationServer::publishJson(std::uint32_t channel, const json& value, std::uint64_t wall_ns) {
  server_->publish(channel, wall_ns,
                   std::make_shared<const std::string>(
                       value.dump(-1, ' ', false, json::error_handler_t::replace)));
}

std::optional<DriveRequest> StationServer::drive(double wall_s) const {
  std::lock_guard lock(mutex_);
  if (!drive_ || wall_s - drive_at_ > options_.dead_man) return std::nullopt;
  return drive_;
}

std::optional<ViewRequest> StationServer::takeViewRequest() {
  std::lock_guard lock(mutex_);
  std::optional<ViewRequest> v = std::move(view_request_);
  view_request_.reset();
  return v;
}

void StationServer::onMessage(std::uint64_t client, const ClientChannel& channel,
                              std::string_view payload) {
  if (isTwist(channel)) {
    onDrive(client, channel.encoding == "cdr" ? driveFromCdr(payload) : driveFromJson(payload));
  } else if (channel.topic == "/spir/view_settings") {
    ViewRequest v = viewFromJson(payload);
    std::lock_guard lock(mutex_);
    view_request_ = std::move(v);
  } else if (channel.topic == "/spir/control") {
    onControl(client, controlFromJson(payload));
  } else {
    throw ProtocolError("nothing here takes '" + channel.topic + "' (" + channel.schema_name + ")");
  }
}

void StationServer::onDrive(std::uint64_t client, const DriveRequest& drive) {
  const double now = wallSeconds();
  bool took = false;  // the controls were free: this drive took them
  {
    std::lock_guard lock(mutex_);
    const std::uint64_t before = controls_.holder();
    const bool allowed = options_.may_drive && controls_.mayDrive(client);
    took = allowed && before != client;
    if (!allowed) {
      ++drives_refused_;
      if (client != last_warned_ || now - warned_at_ > 1.0) {  // at most once a second
        last_warned_ = client;
        warned_at_ = now;
        server_->status(
            client, 1,
            options_.may_drive
                ? "client " + std::to_string(controls_.holder()) +
                      " holds the controls: take them (/spir/control {\"take\": true}) to drive"
                : "this station is driven by its " + options_.driver + " (--driver)");
      }
      return;
    }
    ++drives_;
    drive_ = drive;
    drive_at_ = now;
  }
  if (took) announce(client);
  if (on_drive_) on_drive_(drive);
  if (drive.key_time_ms) {
    const double ms = wallSeconds() * 1e3 - *drive.key_time_ms;
    std::lock_guard lock(mutex_);
    if (key_to_dds_ms_.size() < 100000) key_to_dds_ms_.push_back(ms);
  }
}

void StationServer::onControl(std::uint64_t client, ControlRequest request) {
  std::uint64_t holder = 0;
  bool changed = false;
  {
    std::lock_guard lock(mutex_);
    const std::uint64_t before = controls_.holder();
    if (request == ControlRequest::kTake) {
      controls_.take(client);
    } else {
      controls_.release(client);
    }
    holder = controls_.holder();
    changed = holder != before;
    if (changed) drive_.reset();  // the new holder starts from stop
  }
  if (!changed) return;
  announce(holder);
  if (on_drive_) on_drive_({});  // whoever holds the controls now starts from stop
}

// Who holds the controls, to all; the holder is told it is them.
void StationServer::announce(std::uint64_t holder) {
  if (holder != 0)
    server_->status(holder, 0, "you (client " + std::to_string(holder) + ") hold the controls");
  server_->status(0, 0,
                  holder == 0 ? "nobody holds the controls"
                              : "client " + std::to_string(holder) + " holds the controls");
}

void StationServer::onClose(std::uint64_t client) {
  bool stop = false;
  {
    std::lock_guard lock(mutex_);
    if (controls_.holder() == client) {
      controls_.release(client);
      drive_.reset();
      stop = true;
    }
  }
  if (stop) {
    if (on_drive_) on_drive_({});  // the dead-man rule: the holder's socket dropped
    announce(0);
  }
}

json StationServer::summary() const {
  const ServerStats s = server_->stats();
  std::lock_guard lock(mutex_);
  return {{"connections", s.connections},
          {"refused", s.refused},
          {"http_requests", s.http_requests},
          {"messages_sent", s.messages_sent},
          {"messages_replaced", s.messages_replaced},
          {"bytes_sent", s.bytes_sent},
          {"client_messages", s.client_messages},
          {"protocol_errors", s.protocol_errors},
          {"clients_most", clients_most_},
          {"view_frames_encoded", view_frames_},
          {"encode_ms", samples::distribution(encode_ms_)},
          {"drives", drives_},
          {"drives_refused", drives_refused_},
          {"control_changes", controls_.changes()},
          {"key_to_dds_ms", samples::distribution(key_to_dds_ms_)}};
}

}  // namespace spir::web
