#include "web/foxglove_ws.h"

#include <nlohmann/json.hpp>

#include <array>
#include <limits>

namespace spir::web {

using nlohmann::json;

std::string serverInfoJson(std::string_view name, std::string_view session_id,
                           const std::vector<std::string>& supported_encodings) {
  json j = {{"op", "serverInfo"},
            {"name", name},
            {"capabilities", json::array({"clientPublish"})},
            {"supportedEncodings", supported_encodings},
            {"metadata", json::object()},
            {"sessionId", session_id}};
  return j.dump();
}

std::string advertiseJson(const std::vector<ServerChannel>& channels) {
  json list = json::array();
  for (const ServerChannel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

std::string statusJson(int level, std::string_view message) {
  // dump() escapes the message; what it cannot encode as UTF-8 is replaced.
  return json{{"op", "status"}, {"level", level}, {"message", message}}.dump(
      -1, ' ', false, json::error_handler_t::replace);
}

std::array<unsigned char, 13> messageDataHeader(std::uint32_t subscription, std::uint64_t time_ns) {
  std::array<unsigned char, 13> h{};
  h[0] = 0x01;
  for (int i = 0; i < 4; ++i) h[1 + i] = static_cast<unsigned char>(subscription >> (8 * i));
  for (int i = 0; i < 8; ++i) h[5 + i] = static_cast<unsigned char>(time_ns >> (8 * i));
  return h;
}

namespace {

// Field access with the op's name and the field's path in every error.
class Fields {
 public:
  Fields(const json& j, std::string context, const ProtocolLimits& limits)
      : j_(j), context_(std::move(context)), limits_(limits) {}

  std::uint32_t id(const char* name) const {
    const json& v = at(name);
    if (!v.is_number_unsigned() ||
        v.get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max()) {
      fail(name, "expected an unsigned 32-bit integer");
    }
    return v.get<std::uint32_t>();
  }
  std::string text(const char* name, std::size_t max) const {
    const json& v = at(name);
    if (!v.is_string()) fail(name, "expected a string");
    const std::string& s = v.get_ref<const std::string&>();
    if (s.size() > max) fail(name, "longer than " + std::to_string(max) + " bytes");
    return s;
  }
  const json& array(const char* name) const {
    const json& v = at(name);
    if (!v.is_array()) fail(name, "expected an array");
    if (v.size() > limits_.max_entries) {
      fail(name, "more than " + std::to_string(limits_.max_entries) + " entries");
    }
    return v;
  }
  Fields element(const char* name, std::size_t i) const {
    const json& e = j_.at(name).at(i);
    const std::string where = context_ + ": " + name + "[" + std::to_string(i) + "]";
    if (!e.is_object()) throw ProtocolError(where + ": expected an object");
    return Fields(e, where, limits_);
  }
  std::uint32_t idAt(const char* name, std::size_t i) const {
    const json& e = j_.at(name).at(i);
    if (!e.is_number_unsigned() ||
        e.get<std::uint64_t>() > std::numeric_limits<std::uint32_t>::max()) {
      fail(name, "entry " + std::to_string(i) + ": expected an unsigned 32-bit integer");
    }
    return e.get<std::uint32_t>();
  }

 private:
  const json& at(const char* name) const {
    const auto it = j_.find(name);
    if (it == j_.end()) fail(name, "missing");
    return *it;
  }
  [[noreturn]] void fail(const char* name, const std::string& problem) const {
    throw ProtocolError(context_ + ": " + name + ": " + problem);
  }
  const json& j_;
  std::string context_;
  const ProtocolLimits& limits_;
};

ClientAdvertise parseAdvertise(const Fields& f, const ProtocolLimits& limits) {
  ClientAdvertise a;
  const json& list = f.array("channels");
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Fields c = f.element("channels", i);
    ClientChannel channel;
    channel.id = c.id("id");
    channel.topic = c.text("topic", limits.max_name);
    channel.encoding = c.text("encoding", limits.max_name);
    channel.schema_name = c.text("schemaName", limits.max_name);
    if (list[i].contains("schema")) c.text("schema", limits.max_schema);  // checked, not kept
    a.channels.push_back(std::move(channel));
  }
  return a;
}

}  // namespace

ClientText parseClientText(std::string_view text, const ProtocolLimits& limits) {
  if (text.size() > limits.max_text) {
    throw ProtocolError("a text message of " + std::to_string(text.size()) + " bytes (at most " +
                        std::to_string(limits.max_text) + ")");
  }
  // Depth is bounded by the size; nlohmann's parser recurses, so a message of
  // only brackets is refused before parsing.
  std::size_t depth = 0, deepest = 0;
  for (char c : text) {
    if (c == '[' || c == '{') deepest = std::max(deepest, ++depth);
    if ((c == ']' || c == '}') && depth > 0) --depth;
  }
  if (deepest > 16) throw ProtocolError("JSON nested deeper than 16 levels");
  const json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw ProtocolError("not a JSON object");
  const auto op = j.find("op");
  if (op == j.end() || !op->is_string()) throw ProtocolError("no \"op\" string");
  const std::string& name = op->get_ref<const std::string&>();
  const Fields f(j, name.substr(0, limits.max_name), limits);
  if (name == "subscribe") {
    Subscribe s;
    const json& list = f.array("subscriptions");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Fields e = f.element("subscriptions", i);
      s.subscriptions.emplace_back(e.id("id"), e.id("channelId"));
    }
    return s;
  }
  if (name == "unsubscribe") {
    Unsubscribe u;
    const json& list = f.array("subscriptionIds");
    for (std::size_t i = 0; i < list.size(); ++i)
      u.subscription_ids.push_back(f.idAt("subscriptionIds", i));
    return u;
  }
  if (name == "advertise") return parseAdvertise(f, limits);
  if (name == "unadvertise") {
    ClientUnadvertise u;
    const json& list = f.array("channelIds");
    for (std::size_t i = 0; i < list.size(); ++i) u.channel_ids.push_back(f.idAt("channelIds", i));
    return u;
  }
  return UnsupportedOp{name.substr(0, limits.max_name)};
}

ClientData parseClientBinary(std::string_view bytes, const ProtocolLimits& limits) {
  if (bytes.empty()) throw ProtocolError("an empty binary message");
  if (static_cast<unsigned char>(bytes[0]) != 0x01) {
    throw ProtocolError("binary opcode " + std::to_string(static_cast<unsigned char>(bytes[0])) +
                        " (this server takes 1, Client Message Data)");
  }
  if (bytes.size() < 5)
    throw ProtocolError("a Client Message Data of " + std::to_string(bytes.size()) + " bytes");
  ClientData d;
  for (int i = 0; i < 4; ++i) {
    d.channel |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[1 + i])) << (8 * i);
  }
  d.payload = bytes.substr(5);
  if (d.payload.size() > limits.max_payload) {
    throw ProtocolError("a payload of " + std::to_string(d.payload.size()) + " bytes (at most " +
                        std::to_string(limits.max_payload) + ")");
  }
  return d;
}

}  // namespace spir::web
