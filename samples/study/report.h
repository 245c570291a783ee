#pragma once
// The study report (spir_report): one HTML page with SVG figures, from a
// study folder (study.h):
//   index.html            each condition defined (conditions.h's words) with
//                         the still the study saved of it; the paper's two
//                         figures (the mean per condition of average speed
//                         and of position error, whiskers the 95 %
//                         within-subject interval); a per-subject plot of
//                         each; each trial's path over the course by
//                         condition; per measure the means with intervals,
//                         the ANOVA, sphericity, effect-size and pairs (Holm,
//                         Tukey, LSD) tables with a sentence where the LSD
//                         and Holm disagree; the questionnaires (or why
//                         there are none); the protocol and every trial's row
//   speed.svg, position_error.svg, speed_subjects.svg,
//   position_error_subjects.svg, still_A.png ... still_D.png (copied from
//                         the study's stills/, conditions A-D only),
//   paths_A.svg ... paths_D.svg (a condition
//                         named other than by [A-Za-z0-9_-]: its bytes as
//                         %XX, or past 64 characters paths_~N.svg, N its place)
// Every text the page and its figures show (names, the protocol, the
// operators' parameters, questionnaire subjects) is escaped for HTML and SVG.
// The page counts its figures once they have loaded (body attribute
// data-figures-loaded, for a headless browser to check). Modelled operators'
// reports say that they are a model at the top of the page.

#include <filesystem>

namespace spir::study {

struct ReportSummary {
  std::filesystem::path page;
  int figures = 0;        ///< SVG files written and referenced by the page
  int paths_drawn = 0;    ///< trial paths read from their logs
  int paths_missing = 0;  ///< trials whose log could not be read
};

/// Writes the report into `out` (default: study/report). Throws
/// std::runtime_error for a study folder without trials.csv or an output that
/// cannot be written.
ReportSummary writeReport(const std::filesystem::path& study, std::filesystem::path out = {});

}  // namespace spir::study
