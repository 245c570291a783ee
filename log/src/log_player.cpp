#include "spir/log/log_player.h"

#include <spir/engine/jpeg.h>

#include <algorithm>
#include <filesystem>

namespace spir {

LogPlayer::LogPlayer(const Log& log, LinkModel link, std::optional<ClockJump> clock_jump)
    : log_(log), link_(std::move(link)), clock_jump_(clock_jump) {
  std::vector<RobotTime> pose_stamps;
  pose_stamps.reserve(log.poses.size());
  for (const RobotState& s : log.poses) pose_stamps.push_back(s.stamp);
  std::vector<RobotTime> image_stamps;
  std::vector<std::size_t> image_bytes;
  // With a bit rate the re-encoded size matters (and the bytes are kept for
  // the arrival); else the logged size will do.
  const bool sized = link_.settings().images.bit_rate > 0.0;
  for (const LogImage& image : log.images) {
    image_stamps.push_back(image.stamp);
    if (sized) {
      sized_jpegs_.push_back(jpegAtLinkQuality(image));
      image_bytes.push_back(sized_jpegs_.back().size());
    } else if (image.load) {
      image_bytes.push_back(image.bytes);
    } else {
      std::error_code ec;
      const std::uintmax_t bytes = std::filesystem::file_size(image.file, ec);
      image_bytes.push_back(ec ? 0 : static_cast<std::size_t>(bytes));
    }
  }
  arrivals_ = simulateLink(link_, pose_stamps, image_stamps, image_bytes);
}

std::vector<std::uint8_t> LogPlayer::jpegAtLinkQuality(const LogImage& image) {
  std::vector<std::uint8_t> bytes;
  try {
    bytes = readImageBytes(image);
  } catch (const LogError&) {
    ++refused_from_log_["unreadable file"];
    return {};
  }
  const JpegDecodeResult decoded = decodeJpeg(bytes, JpegLimits{});
  if (!decoded.ok()) {
    ++refused_from_log_[toString(decoded.error)];
    return {};
  }
  return link_.encodeImage(decoded.image);
}

std::size_t LogPlayer::pending(Stream stream) const {
  return static_cast<std::size_t>(
      std::count_if(arrivals_.begin() + static_cast<std::ptrdiff_t>(next_arrival_), arrivals_.end(),
                    [stream](const Arrival& a) { return a.stream == stream; }));
}

std::optional<PlaybackEvent> LogPlayer::next(StationTime now) {
  PlaybackEvent event;
  if (next_command_ < log_.commands.size() && log_.commands[next_command_].stamp <= now) {
    event.kind = PlaybackEvent::Kind::kCommand;
    event.command = log_.commands[next_command_++];
    return event;
  }
  if (next_arrival_ >= arrivals_.size() || arrivals_[next_arrival_].at > now) return std::nullopt;
  const Arrival& a = arrivals_[next_arrival_++];
  const auto received = [&](RobotTime stamp) {
    return clock_jump_ ? clock_jump_->apply(stamp) : stamp;
  };
  if (a.stream == Stream::kPoses) {
    event.kind = PlaybackEvent::Kind::kState;
    event.state = log_.poses[a.index];
    event.state.stamp = received(event.state.stamp);
    return event;
  }
  event.kind = PlaybackEvent::Kind::kImage;
  event.image = &log_.images[a.index];
  event.image_stamp = received(event.image->stamp);
  event.jpeg = sized_jpegs_.empty() ? jpegAtLinkQuality(*event.image) : sized_jpegs_[a.index];
  return event;
}

void LogPlayer::pushArrived(Engine& engine, StationTime now, const Pose3& robot_T_camera,
                            PlaybackCounts& counts) {
  while (std::optional<PlaybackEvent> e = next(now)) {
    switch (e->kind) {
      case PlaybackEvent::Kind::kCommand:
        ++counts.commands;
        if (engine.pushCommand(e->command) != CommandInsert::kStored) ++counts.commands_rejected;
        break;
      case PlaybackEvent::Kind::kState: {
        ++counts.states;
        const StateInsert outcome = engine.pushState(e->state);
        if (outcome != StateInsert::kStored) ++counts.states_rejected[toString(outcome)];
        break;
      }
      case PlaybackEvent::Kind::kImage: {
        ++counts.images;
        if (e->jpeg.empty()) break;  // refused from the log (counted there)
        const RecordStore::InsertResult r =
            engine.pushImage({e->image_stamp, std::move(e->jpeg), log_.camera, robot_T_camera,
                              e->image->world_T_robot});
        if (!r.ok()) ++counts.images_rejected[toString(r.outcome)];
        break;
      }
    }
  }
}

}  // namespace spir
