// What a web client sends spir_station's server (samples/web/foxglove_ws.h,
// controls.h): the first byte picks the surface -- a text message, a binary
// Client Message Data, a Twist as JSON, a Twist as CDR, view settings or a
// control request -- and the rest is the message. Properties: a refusal is
// ProtocolError and nothing else escapes; what parses is within its limits
// (entries, names, payload size) and a decoded drive is finite and within
// the bounds a robot's command may have.
#include "fuzz_support.h"

#include "web/controls.h"
#include "web/foxglove_ws.h"

#include <cmath>
#include <variant>

namespace {

using namespace spir::web;

void text(std::string_view bytes) {
  const ProtocolLimits limits;
  const ClientText op = parseClientText(bytes, limits);
  if (const auto* s = std::get_if<Subscribe>(&op);
      s && s->subscriptions.size() > limits.max_entries) {
    spir::fuzz::fail("more subscriptions than the limit");
  }
  if (const auto* a = std::get_if<ClientAdvertise>(&op)) {
    if (a->channels.size() > limits.max_entries) spir::fuzz::fail("more channels than the limit");
    for (const ClientChannel& c : a->channels) {
      if (c.topic.size() > limits.max_name || c.schema_name.size() > limits.max_name) {
        spir::fuzz::fail("a name over the limit");
      }
    }
  }
}

void drive(const DriveRequest& d) {
  if (!std::isfinite(d.linear_x) || !std::isfinite(d.angular_z) ||
      std::abs(d.linear_x) > kMaxSpeed || std::abs(d.angular_z) > kMaxYawRate) {
    spir::fuzz::fail("a drive beyond its bounds was accepted");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    switch (data[0] % 6) {
      case 0:
        text(bytes);
        break;
      case 1: {
        const ClientData d = parseClientBinary(bytes);
        if (d.payload.size() > ProtocolLimits{}.max_payload)
          spir::fuzz::fail("payload over the limit");
        break;
      }
      case 2:
        drive(driveFromJson(bytes));
        break;
      case 3:
        drive(driveFromCdr(bytes));
        break;
      case 4:
        viewFromJson(bytes);
        break;
      default:
        controlFromJson(bytes);
        break;
    }
  } catch (const ProtocolError&) {
    // refused, as it should be
  }
  return 0;
}
