#pragma once
// The study report (spir_report): one HTML page with SVG figures, from a
// study folder (study.h):
//   index.html            the protocol, the order, the paper's two figures
//                         (mean and standard error per condition of average
//                         speed and of position error), each trial's path over
//                         the course by condition, the ANOVA, LSD and paired
//                         tables, and every trial's row
//   speed.svg, position_error.svg, paths_A.svg ... paths_D.svg (a condition
//                         named other than by [A-Za-z0-9_-]: its bytes as
//                         %XX, or past 64 characters paths_~N.svg, N its place)
// Every text the page and its figures show (names, the protocol, the
// operators' parameters) is escaped for HTML and SVG.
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
