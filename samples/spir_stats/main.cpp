// spir_stats: the paper's analysis of a study's trials.csv -- the
// within-subjects ANOVA, Fisher's LSD at 5 % and 1 % and paired t-tests with
// Holm's correction, for average speed and position error (docs/study.md).
//
//   spir_stats STUDY_FOLDER | trials.csv [--out DIR]
//
// Writes stats.md and stats.json into DIR (default: the study folder) and
// prints the Markdown; with --power, only the subjects a study would need
// for 80 % and 90 % power, from this (pilot) study's effect sizes.

#include "study/analysis.h"

#include <spir/util/file.h>

#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{"spir_stats: ANOVA, LSD and paired t-tests of a study's trials.csv"};
  std::string input;
  std::string out;
  app.add_option("input", input, "study folder or its trials.csv")->required();
  app.add_option("--out", out, "folder for stats.md and stats.json (default: the study's)");
  bool power = false;
  app.add_flag("--power", power,
               "print only the subjects a study needs for 80 % and 90 % power at 5 %, from this "
               "(pilot) study's effect sizes");
  CLI11_PARSE(app, argc, argv);
  try {
    const fs::path csv = fs::is_directory(input) ? fs::path(input) / "trials.csv" : fs::path(input);
    const fs::path dir = out.empty() ? csv.parent_path() : fs::path(out);
    const spir::study::StudyAnalysis analysis =
        spir::study::analyseStudy(spir::study::readTrials(csv), csv.parent_path());
    const std::string markdown = spir::study::toMarkdown(analysis);
    if (!dir.empty()) fs::create_directories(dir);
    // Each file whole or not at all: a failed write (no permission, the
    // disk full) exits 1 and leaves the earlier file as it was.
    spir::writeFileAtomically(dir / "stats.md", markdown);
    spir::writeFileAtomically(dir / "stats.json", spir::study::toJson(analysis).dump(2) + "\n");
    if (!power) {
      std::fputs(markdown.c_str(), stdout);
      return 0;
    }
    if (analysis.modelled) std::printf("%s\n\n", spir::study::kModelDisclaimer);
    for (const spir::study::MeasureAnalysis& m : analysis.measures) {
      if (!m.analysed) continue;
      std::printf("%s: %s\n", m.title.c_str(), spir::study::powerSentence(m).c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_stats: %s\n", e.what());
    return 1;
  }
  return 0;
}
