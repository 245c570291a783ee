#include "web/controls.h"

#include <spir/log/ros2.h>

#include <nlohmann/json.hpp>

#include <cmath>

namespace spir::web {

using nlohmann::json;

namespace {

// A small JSON object from a client (at most 4 KiB, no deeper than 4).
json object(std::string_view text, const char* what) {
  if (text.size() > 4096) throw ProtocolError(std::string(what) + ": more than 4096 bytes");
  std::size_t depth = 0;
  for (char c : text) {
    if (c == '{' || c == '[') {
      if (++depth > 4) throw ProtocolError(std::string(what) + ": nested deeper than 4 levels");
    } else if ((c == '}' || c == ']') && depth > 0) {
      --depth;
    }
  }
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object())
    throw ProtocolError(std::string(what) + ": not a JSON object");
  return j;
}

double bounded(double v, double limit, const std::string& what) {
  if (!std::isfinite(v) || std::abs(v) > limit) {
    throw ProtocolError(what + ": " + std::to_string(v) + " is not finite or beyond " +
                        std::to_string(limit));
  }
  return v;
}

// A number member of `parent` ("linear"/"angular"), 0 when absent.
double component(const json& j, const char* parent, const char* axis) {
  const auto p = j.find(parent);
  if (p == j.end()) return 0.0;
  if (!p->is_object())
    throw ProtocolError(std::string("Twist: ") + parent + ": expected an object");
  const auto v = p->find(axis);
  if (v == p->end()) return 0.0;
  if (!v->is_number())
    throw ProtocolError(std::string("Twist: ") + parent + "." + axis + ": expected a number");
  return v->get<double>();
}

std::optional<bool> flag(const json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) return std::nullopt;
  if (!it->is_boolean())
    throw ProtocolError(std::string("view: ") + name + ": expected true or false");
  return it->get<bool>();
}

}  // namespace

DriveRequest driveFromJson(std::string_view text) {
  const json j = object(text, "Twist");
  DriveRequest d;
  d.linear_x = bounded(component(j, "linear", "x"), kMaxSpeed, "Twist: linear.x");
  d.angular_z = bounded(component(j, "angular", "z"), kMaxYawRate, "Twist: angular.z");
  const auto key = j.find("key_time_ms");
  if (key != j.end()) {
    if (!key->is_number()) throw ProtocolError("Twist: key_time_ms: expected a number");
    d.key_time_ms = bounded(key->get<double>(), 1e14, "Twist: key_time_ms");
  }
  return d;
}

DriveRequest driveFromCdr(std::string_view cdr) {
  ros2::Twist t;
  try {
    t = ros2::decodeTwist(cdr);
  } catch (const std::exception& e) {
    throw ProtocolError(e.what());
  }
  DriveRequest d;
  d.linear_x = bounded(t.linear[0], kMaxSpeed, "Twist: linear.x");
  d.angular_z = bounded(t.angular[2], kMaxYawRate, "Twist: angular.z");
  return d;
}

ViewRequest viewFromJson(std::string_view text) {
  const json j = object(text, "view");
  ViewRequest v;
  const auto c = j.find("condition");
  if (c != j.end()) {
    if (!c->is_string() || (*c != "B" && *c != "C" && *c != "D")) {
      throw ProtocolError("view: condition: expected \"B\", \"C\" or \"D\"");
    }
    v.condition = c->get<std::string>();
  }
  v.prediction = flag(j, "prediction");
  v.ghost = flag(j, "ghost");
  return v;
}

ControlRequest controlFromJson(std::string_view text) {
  const json j = object(text, "control");
  const auto yes = [&](const char* name) {
    const auto it = j.find(name);
    return it != j.end() && it->is_boolean() && it->get<bool>();
  };
  const bool take = yes("take");
  const bool release = yes("release");
  if (take == release)
    throw ProtocolError("control: expected {\"take\": true} or {\"release\": true}");
  return take ? ControlRequest::kTake : ControlRequest::kRelease;
}

bool Controls::mayDrive(std::uint64_t client) {
  if (holder_ == 0) take(client);
  return holder_ == client;
}

void Controls::take(std::uint64_t client) {
  if (holder_ == client) return;
  holder_ = client;
  ++changes_;
}

void Controls::release(std::uint64_t client) {
  if (holder_ != client) return;
  holder_ = 0;
  ++changes_;
}

}  // namespace spir::web
