// spir_report: a study folder as one HTML page with SVG figures -- the
// paper's two figures, each trial's path by condition, the ANOVA and LSD
// tables, the protocol and the trials (samples/study/report.h).
//
//   spir_report STUDY_FOLDER [--out DIR]     (default DIR: STUDY_FOLDER/report)

#include "study/report.h"

#include <CLI/CLI.hpp>

#include <cstdio>

int main(int argc, char** argv) {
  CLI::App app{"spir_report: an HTML report of a study folder"};
  std::string study;
  std::string out;
  app.add_option("study", study, "study folder (spir_study --out)")->required();
  app.add_option("--out", out, "report folder (default: STUDY/report)");
  CLI11_PARSE(app, argc, argv);
  try {
    const spir::study::ReportSummary r = spir::study::writeReport(study, out);
    std::printf("spir_report: %s, %d figures, %d paths drawn, %d logs unreadable\n", r.page.c_str(),
                r.figures, r.paths_drawn, r.paths_missing);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spir_report: %s\n", e.what());
    return 1;
  }
  return 0;
}
