// The link scenario parser (config.h). Properties: a refusal is a
// ConfigError (nothing else escapes), and a scenario it accepts builds a
// LinkModel (the parser's checks are the model's) that takes a few offers.
#include "fuzz_support.h"

#include <spir/engine/config.h>
#include <spir/log/link_scenario.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir;
  std::optional<LinkScenario> scenario;
  try {
    scenario = parseLinkScenario(fuzz::asText({data, size}), "fuzz");
  } catch (const ConfigError&) {
    return 0;
  }
  try {
    LinkModel link(scenario->link, 1);
    for (int i = 0; i < 20; ++i) {
      link.channel(Stream::kPoses).offer(robotTime(0.1 * i), 100);
      link.channel(Stream::kImages).offer(robotTime(0.1 * i), 5000);
    }
  } catch (const std::exception& error) {
    fuzz::fail(std::string("an accepted scenario does not make a link: ") + error.what());
  }
  if (scenario->clock_jump && !isFinite(scenario->clock_jump->apply(robotTime(1e9)))) {
    fuzz::fail("a clock jump makes a non-finite stamp");
  }
  return 0;
}
