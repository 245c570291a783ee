// trials.csv as spir_stats and spir_report read it (samples/study/study.h).
// Properties: a refusal is std::runtime_error naming the file; accepted rows
// analyse without an exception, and write back to a file that reads to the
// same rows (written the same again).
#include "fuzz_support.h"

#include "study/analysis.h"
#include "study/study.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir::study;
  const std::filesystem::path file = spir::fuzz::scratchDir() / "trials.csv";
  spir::fuzz::writeFile(file, std::span<const std::uint8_t>(data, size));
  std::vector<TrialRow> rows;
  try {
    rows = readTrials(file);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find("trials.csv") == std::string::npos) {
      spir::fuzz::fail(std::string("an error that does not name the file: ") + e.what());
    }
    return 0;
  }
  try {
    const StudyAnalysis a = analyse(rows);
    (void)toMarkdown(a);
    (void)toJson(a).dump();
  } catch (const std::exception& e) {
    spir::fuzz::fail(std::string("accepted rows do not analyse: ") + e.what());
  }
  for (TrialRow& r : rows) {  // cells with commas or line breaks cannot be written back
    for (const std::string* cell : {&r.subject, &r.condition, &r.operator_kind, &r.log}) {
      if (cell->find_first_of(",\r\n") != std::string::npos) return 0;
    }
  }
  const std::filesystem::path again = spir::fuzz::scratchDir() / "again.csv";
  writeTrials(again, rows);
  const std::string first = spir::fuzz::readAll(again);
  writeTrials(again, readTrials(again));
  if (spir::fuzz::readAll(again) != first) spir::fuzz::fail("trials.csv changed on a round trip");
  return 0;
}
