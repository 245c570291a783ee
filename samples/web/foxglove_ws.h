#pragma once
// The Foxglove WebSocket protocol, v1 (subprotocol "foxglove.websocket.v1"),
// as spir_station's server speaks it: the server's JSON messages (serverInfo,
// advertise, status), the binary Message Data header, and what a client sends
// (subscribe, unsubscribe, client advertise and unadvertise as JSON; Client
// Message Data as binary), parsed from bytes a browser sent.
//
// Parsing reads data from the network: a text message is at most
// ProtocolLimits::max_text bytes of JSON, arrays and strings within their
// limits, ids unsigned 32-bit integers; anything else throws ProtocolError
// with what was wrong ("subscribe: subscriptions[2].channelId: expected an
// unsigned 32-bit integer"). Pure functions and plain values; thread-safe.
#include <array>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace spir::web {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

/// A malformed or over-long message from a client.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a client message may be, at most.
struct ProtocolLimits {
  std::size_t max_text = 64 * 1024;     ///< bytes of one JSON message
  std::size_t max_entries = 256;        ///< subscriptions, ids or channels in one message
  std::size_t max_name = 256;           ///< bytes of a topic, encoding or schema name
  std::size_t max_schema = 16 * 1024;   ///< bytes of a client channel's schema
  std::size_t max_payload = 64 * 1024;  ///< bytes of one Client Message Data payload
};

/// A channel the server offers.
struct ServerChannel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         ///< "cdr" or "json"
  std::string schema_name;      ///< e.g. "foxglove_msgs/msg/CompressedImage"
  std::string schema;           ///< the ros2msg text or the JSON schema
  std::string schema_encoding;  ///< "ros2msg" or "jsonschema"
};

/// What the server says first: its name, capabilities (clientPublish, time),
/// the encodings a client may publish in, and a session id that tells a
/// reconnecting client whether the server is the same process.
std::string serverInfoJson(std::string_view name, std::string_view session_id,
                           const std::vector<std::string>& supported_encodings);
std::string advertiseJson(const std::vector<ServerChannel>& channels);
/// level: 0 info, 1 warning, 2 error.
std::string statusJson(int level, std::string_view message);

/// The 13-byte header of a Message Data frame (opcode 0x01, subscription id,
/// the time in ns, little endian); the payload follows it.
std::array<unsigned char, 13> messageDataHeader(std::uint32_t subscription, std::uint64_t time_ns);

/// A client's subscriptions: (subscription id, channel id) pairs.
struct Subscribe {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscriptions;
};
struct Unsubscribe {
  std::vector<std::uint32_t> subscription_ids;
};
/// A channel a client publishes on.
struct ClientChannel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;
  std::string schema_name;
};
struct ClientAdvertise {
  std::vector<ClientChannel> channels;
};
struct ClientUnadvertise {
  std::vector<std::uint32_t> channel_ids;
};
/// An op this server does not offer (parameters, services, ...): named, so
/// that the server can say it is not supported.
struct UnsupportedOp {
  std::string op;
};
using ClientText =
    std::variant<Subscribe, Unsubscribe, ClientAdvertise, ClientUnadvertise, UnsupportedOp>;

ClientText parseClientText(std::string_view text, const ProtocolLimits& limits = {});

/// Client Message Data: the client channel and the payload (a view into the
/// message).
struct ClientData {
  std::uint32_t channel = 0;
  std::string_view payload;
};
/// Throws ProtocolError for another opcode, a short frame or a payload over
/// the limit.
ClientData parseClientBinary(std::string_view bytes, const ProtocolLimits& limits = {});

}  // namespace spir::web
