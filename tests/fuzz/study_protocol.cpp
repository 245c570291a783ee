// The study protocol parser (samples/study/protocol.h). Properties: a
// refusal is std::invalid_argument (nothing else escapes); an accepted
// protocol writes YAML that reads back to the same protocol, and plans a
// study in which every subject drives every condition the protocol's number
// of times.
#include "fuzz_support.h"

#include "study/protocol.h"

#include <map>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir::study;
  Protocol p;
  try {
    p = parseProtocol(spir::fuzz::asText({data, size}));
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const std::string yaml = toYaml(p);
  try {
    if (toYaml(parseProtocol(yaml)) != yaml)
      spir::fuzz::fail("the protocol changed on a round trip");
  } catch (const std::invalid_argument& e) {
    spir::fuzz::fail(std::string("its own YAML is refused: ") + e.what());
  }
  if (static_cast<long>(p.subjects) * (p.practice_laps + p.trials_per_condition * 4) > 200'000) {
    return 0;  // a plan too long to check quickly
  }
  std::map<std::pair<int, Condition>, int> count;
  for (const PlannedTrial& t : planStudy(p)) {
    if (!t.practice) ++count[{t.subject, t.condition}];
  }
  for (int s = 0; s < p.subjects; ++s) {
    for (Condition c : p.conditions) {
      if (count[{s, c}] != p.trials_per_condition)
        spir::fuzz::fail("a condition is not driven as often as planned");
    }
  }
  return 0;
}
