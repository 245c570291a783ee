#include "live/recorder.h"

#include <spir/log/ros2.h>

#include <chrono>

namespace spir::live {

namespace {
mcap::WriterOptions recordingOptions() {
  mcap::WriterOptions o;
  o.profile = "ros2";
  o.library = "spir_station";
  return o;
}

std::uint64_t wallNanoseconds() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}
}  // namespace

std::string rosTopicName(const std::string& dds_topic) {
  return dds_topic.rfind("rt/", 0) == 0 ? dds_topic.substr(2) : "/" + dds_topic;
}

SessionRecorder::SessionRecorder(const std::filesystem::path& file)
    : out_(file, recordingOptions()), frames_(out_) {}

std::function<void(std::string_view)> SessionRecorder::tap(const std::string& ros_topic,
                                                           std::string_view type, bool reliable,
                                                           bool latched) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::uint16_t schema = out_.addSchema(std::string(type), "ros2msg", ros2::definition(type));
  const std::uint16_t channel = out_.addChannel(
      schema, ros_topic, "cdr",
      {{"offered_qos_profiles", ros2::offeredQosYaml(reliable, latched, latched ? 1 : 10)}});
  if (type == ros2::kCompressedImage) out_.giveOwnChunks(channel);
  return [this, channel, ros_topic](std::string_view bytes) { write(channel, ros_topic, bytes); };
}

void SessionRecorder::write(std::uint16_t channel, const std::string& topic,
                            std::string_view bytes) {
  const std::uint64_t t = wallNanoseconds();
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return;
  out_.write(channel, t, t, bytes, static_cast<std::uint32_t>(counts_[topic]++));
}

void SessionRecorder::frame(double wall_seconds, const FramesCsvRow& row) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return;
  frames_.add(wall_seconds, row);
  ++counts_["/spir/frame"];
}

void SessionRecorder::close() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return;
  closed_ = true;
  out_.close();
}

std::map<std::string, std::uint64_t> SessionRecorder::counts() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return counts_;
}

}  // namespace spir::live
