// questionnaires.csv as spir_stats and spir_report read it
// (samples/study/questionnaire.h). Properties: a refusal is an InputError
// naming the file; every accepted answer lies in its range (answersProblem
// empty); accepted rows analyse without an exception; and they write back to
// a file that reads to the same rows (written the same again).
#include "fuzz_support.h"

#include "study/analysis.h"
#include "study/questionnaire.h"

#include <spir/util/input_error.h>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace spir::study;
  const std::filesystem::path file = spir::fuzz::scratchDir() / "questionnaires.csv";
  spir::fuzz::writeFile(file, std::span<const std::uint8_t>(data, size));
  std::vector<QuestionnaireAnswers> rows;
  try {
    rows = readQuestionnaires(file);
  } catch (const spir::InputError& e) {
    if (std::string(e.what()).find("questionnaires.csv") == std::string::npos) {
      spir::fuzz::fail(std::string("an error that does not name the file: ") + e.what());
    }
    return 0;
  }
  for (const QuestionnaireAnswers& a : rows) {
    if (const std::string problem = answersProblem(a); !problem.empty()) {
      spir::fuzz::fail("an accepted answer out of range: " + problem);
    }
  }
  try {
    const StudyAnalysis a = analyse({}, rows);
    (void)toMarkdown(a);
    (void)toJson(a).dump();
  } catch (const std::exception& e) {
    spir::fuzz::fail(std::string("accepted answers do not analyse: ") + e.what());
  }
  for (const QuestionnaireAnswers& a :
       rows) {  // cells with commas or line breaks cannot be written back
    for (const std::string* cell : {&a.subject, &a.condition}) {
      if (cell->find_first_of(",\r\n") != std::string::npos) return 0;
    }
  }
  const std::filesystem::path again = spir::fuzz::scratchDir() / "again.csv";
  writeQuestionnaires(again, rows);
  const std::string first = spir::fuzz::readAll(again);
  writeQuestionnaires(again, readQuestionnaires(again));
  if (spir::fuzz::readAll(again) != first) {
    spir::fuzz::fail("questionnaires.csv changed on a round trip");
  }
  return 0;
}
