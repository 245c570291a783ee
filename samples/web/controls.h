#pragma once
// What a web client may ask of the station, decoded from what it published,
// and who holds the controls.
//
// A drive request is a geometry_msgs/msg/Twist: linear.x the speed (m/s),
// angular.z the yaw rate (rad/s, counter-clockwise), in the robot's frame.
// Foxglove's and Lichtblick's Teleop panel publishes it on a topic it names,
// as JSON ({"linear": {"x": ..}, "angular": {"z": ..}}) or CDR; the station's
// own page adds "key_time_ms", the wall-clock time (ms since the epoch) of the
// key or gamepad input that made it, so the station can measure the input's
// way to DDS. A view request ({"condition": "D", "prediction": true,
// "ghost": false}, each optional) changes what the station draws; a control
// request ({"take": true} or {"release": true}) takes or gives up the
// controls.
//
// Decoders read data from the network and throw ProtocolError for anything
// malformed, not finite or out of range. Controls is not thread-safe (the
// server's thread owns it).
#include "web/foxglove_ws.h"

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace spir::web {

/// Larger speeds and rates are refused as not a robot's.
inline constexpr double kMaxSpeed = 50.0;    ///< m/s
inline constexpr double kMaxYawRate = 20.0;  ///< rad/s

struct DriveRequest {
  double linear_x = 0.0;   ///< m/s
  double angular_z = 0.0;  ///< rad/s
  std::optional<double> key_time_ms;
};

/// From a Twist as JSON or as CDR (the channel's encoding says which).
DriveRequest driveFromJson(std::string_view json);
DriveRequest driveFromCdr(std::string_view cdr);

struct ViewRequest {
  std::optional<std::string> condition;  ///< "B", "C" or "D"
  std::optional<bool> prediction;
  std::optional<bool> ghost;
};
ViewRequest viewFromJson(std::string_view json);

enum class ControlRequest { kTake, kRelease };
ControlRequest controlFromJson(std::string_view json);

/// One client at a time holds the controls. A client may drive when it holds
/// them, or when nobody does (its first command takes them: what Foxglove's
/// Teleop panel, which knows nothing of taking, needs); taking is explicit
/// when another holds them.
class Controls {
 public:
  /// True when `client` may drive now (and then it holds the controls).
  bool mayDrive(std::uint64_t client);
  void take(std::uint64_t client);
  /// Gives the controls up if `client` holds them.
  void release(std::uint64_t client);
  /// 0: nobody.
  std::uint64_t holder() const { return holder_; }
  std::uint64_t changes() const { return changes_; }

 private:
  std::uint64_t holder_ = 0;
  std::uint64_t changes_ = 0;
};

}  // namespace spir::web
