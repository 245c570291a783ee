#pragma once
// Plays a session log back as the operator station received it: the robot's
// images and states through a link model (when each arrives, which are lost
// or repeated, the images re-encoded at the link's JPEG quality), and the
// operator's commands at the times they were sent (station clock, no link).
//
// Drive it with the display clock: next(now) yields, in arrival order, what
// has arrived by `now` and was not yet yielded; pushArrived() pushes all of it
// into a spir::Engine. Stamps are the robot's; a scenario's clock jump
// (ClockJump) is applied to what is yielded.
//
// The player refers to the Log it was built from, which must outlive it. Not
// thread-safe: one thread drives one player.

#include "spir/log/log.h"

#include <spir/engine/engine.h>
#include <spir/log/link_model.h>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace spir {

/// One thing that reached the station.
struct PlaybackEvent {
  enum class Kind { kCommand, kState, kImage };
  Kind kind = Kind::kState;
  OperatorCommand command;          ///< kCommand: as the operator sent it
  RobotState state;                 ///< kState: as received (stamp after any clock jump)
  const LogImage* image = nullptr;  ///< kImage: the log's row (id, capture pose)
  RobotTime image_stamp;            ///< kImage: the stamp as received (after any clock jump)
  /// kImage: the JPEG as the link delivered it. Empty when the log could not
  /// supply the image (an unreadable file or a JPEG that does not decode,
  /// counted in LogPlayer::refusedFromLog()).
  std::vector<std::uint8_t> jpeg;
};

/// What pushArrived() did, added up over calls. Reasons are the engine's
/// toString() texts.
struct PlaybackCounts {
  std::uint64_t commands = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t states = 0;
  std::map<std::string, std::uint64_t> states_rejected;
  std::uint64_t images = 0;
  std::map<std::string, std::uint64_t> images_rejected;
};

class LogPlayer {
 public:
  /// Schedules every state and image of `log` through `link` (which is
  /// consumed: its random draws decide the losses). With a bit rate the
  /// images are re-encoded now, since their sizes decide when they arrive;
  /// else each on arrival.
  LogPlayer(const Log& log, LinkModel link, std::optional<ClockJump> clock_jump = std::nullopt);

  /// The next event that has arrived by `now`, or none. Commands whose send
  /// stamp is <= now come first, then the link's arrivals at <= now.
  std::optional<PlaybackEvent> next(StationTime now);

  /// Pushes every event that has arrived by `now` into `engine`; images carry
  /// the log's camera and the given camera mount (usually log.robot's).
  void pushArrived(Engine& engine, StationTime now, const Pose3& robot_T_camera,
                   PlaybackCounts& counts);

  const LinkSettings& link() const { return link_.settings(); }
  /// The link model after scheduling: its channels' statistics.
  const LinkModel& linkModel() const { return link_; }
  const std::optional<ClockJump>& clockJump() const { return clock_jump_; }
  /// Arrivals of `stream` not yet yielded (after the last frame, at the end).
  std::size_t pending(Stream stream) const;
  /// Images the log could not supply, by reason ("unreadable file", or the
  /// JPEG decoder's reason).
  const std::map<std::string, std::uint64_t>& refusedFromLog() const { return refused_from_log_; }

 private:
  std::vector<std::uint8_t> jpegAtLinkQuality(const LogImage& image);

  const Log& log_;
  LinkModel link_;
  std::optional<ClockJump> clock_jump_;
  std::vector<Arrival> arrivals_;
  std::vector<std::vector<std::uint8_t>> sized_jpegs_;  // re-encoded up front (bit-rate links)
  std::size_t next_arrival_ = 0;
  std::size_t next_command_ = 0;
  std::map<std::string, std::uint64_t> refused_from_log_;
};

}  // namespace spir
