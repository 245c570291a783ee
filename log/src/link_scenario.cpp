#include "spir/log/link_scenario.h"

#include "spir/engine/yaml_field.h"
#include "spir/util/utf8.h"

#include <cmath>
#include <filesystem>

namespace spir {
namespace {

using detail::Field;

constexpr double kMaxOffset = 1e9;  // s, clock offsets and jumps

Seconds time(const Field& f) {
  const double value = f.number();
  if (!(value >= 0.0 && value <= kMaxLinkSeconds)) f.fail("must lie in [0, 86400] s");
  return Seconds(value);
}

double probability(const Field& f) {
  const double value = f.number();
  if (!(value >= 0.0 && value <= 1.0)) f.fail("must lie in [0, 1]");
  return value;
}

double offset(const Field& f) {
  const double value = f.number();
  if (!(std::abs(value) <= kMaxOffset)) f.fail("must lie within 1e9 s");
  return value;
}

std::vector<OutageWindow> outages(const Field& f) {
  if (!f.node.IsSequence()) f.fail("expected a list of [begin, end] windows");
  std::vector<OutageWindow> windows;
  for (std::size_t i = 0; i < f.node.size(); ++i) {
    const Field window{f.source, f.node[i], f.key + "[" + std::to_string(i) + "]"};
    const std::vector<double> v = window.numbers(2, 2);
    if (!(v[0] < v[1])) window.fail("needs begin < end");
    windows.push_back({robotTime(v[0]), robotTime(v[1])});
  }
  return windows;
}

void readStream(const Field& f, StreamSettings& s) {
  f.onlyKeys({"interval", "latency", "bit_rate", "jitter", "loss", "burst", "reorder",
              "reorder_delay", "duplicate", "duplicate_delay", "outages"});
  if (f.has("interval")) s.interval = time(f.child("interval"));
  if (f.has("latency")) s.latency = time(f.child("latency"));
  if (f.has("bit_rate")) {
    const Field rate = f.child("bit_rate");
    s.bit_rate = rate.number();
    if (s.bit_rate < 0.0) rate.fail("must not be negative");
  }
  if (f.has("jitter")) s.jitter = time(f.child("jitter"));
  if (f.has("loss")) s.loss = probability(f.child("loss"));
  if (f.has("burst")) {
    const Field burst = f.child("burst");
    burst.onlyKeys({"p_enter", "p_leave"});
    if (burst.has("p_enter")) s.burst.p_enter = probability(burst.child("p_enter"));
    if (burst.has("p_leave")) s.burst.p_leave = probability(burst.child("p_leave"));
  }
  if (f.has("reorder")) s.reorder = probability(f.child("reorder"));
  if (f.has("reorder_delay")) s.reorder_delay = time(f.child("reorder_delay"));
  if (f.has("duplicate")) s.duplicate = probability(f.child("duplicate"));
  if (f.has("duplicate_delay")) s.duplicate_delay = time(f.child("duplicate_delay"));
  if (f.has("outages")) s.outages = outages(f.child("outages"));
}

}  // namespace

LinkScenario parseLinkScenario(const std::string& yaml_text, const std::string& source) {
  const Field root{source, detail::parseYaml(yaml_text, source), ""};
  root.onlyKeys({"name", "base", "jpeg_quality", "clock_offset", "command_delay", "images", "poses",
                 "clock_jump"});
  LinkScenario scenario;
  const std::string base = root.has("base") ? root.child("base").text() : "ideal";
  try {
    scenario.link = linkPreset(base);
  } catch (const std::invalid_argument& e) {
    root.child("base").fail(e.what());
  }
  LinkSettings& link = scenario.link;
  link.name = root.has("name") ? root.child("name").text() : base;
  // The name is drawn on every frame's HUD: short, printable text.
  if (link.name.empty() || link.name.size() > kMaxLinkNameBytes ||
      !isWellFormedUtf8(link.name, false)) {
    root.child("name").fail("must be 1 to " + std::to_string(kMaxLinkNameBytes) +
                            " bytes of UTF-8 text without control characters");
  }
  if (root.has("jpeg_quality")) {
    const Field q = root.child("jpeg_quality");
    link.jpeg_quality = q.positiveInt();
    if (link.jpeg_quality > 100) q.fail("must lie in 1..100");
  }
  if (root.has("clock_offset"))
    link.clock = ClockOffset(Seconds(offset(root.child("clock_offset"))));
  if (root.has("command_delay")) link.command_delay = time(root.child("command_delay"));
  if (root.has("images")) readStream(root.child("images"), link.images);
  if (root.has("poses")) readStream(root.child("poses"), link.poses);
  if (root.has("clock_jump")) {
    const Field jump = root.child("clock_jump");
    jump.onlyKeys({"at", "by"});
    scenario.clock_jump =
        ClockJump{robotTime(offset(jump.child("at"))), Seconds(offset(jump.child("by")))};
  }
  return scenario;
}

LinkScenario loadLinkScenario(const std::filesystem::path& path) {
  return parseLinkScenario(readConfigFile(path), path.string());
}

LinkScenario linkNamed(const std::string& preset_or_file) {
  for (const std::string& name : linkPresetNames()) {
    if (name == preset_or_file) return LinkScenario{linkPreset(name), std::nullopt};
  }
  if (std::filesystem::exists(preset_or_file)) return loadLinkScenario(preset_or_file);
  return LinkScenario{linkPreset(preset_or_file), std::nullopt};  // throws, naming the presets
}

}  // namespace spir
