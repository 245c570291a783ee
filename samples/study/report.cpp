#include "study/report.h"
#include <spir/util/format.h>

#include <spir/log/log.h>
#include <spir/util/file.h>
#include "replay/conditions.h"
#include "sim/course.h"
#include "study/analysis.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace spir::study {

namespace fs = std::filesystem;

namespace {

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '&':
        out += "&amp;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

// A condition's path map's file name: the name itself when it is short and
// of [A-Za-z0-9_-], else each other byte as %XX; past 64 characters, the
// condition's place ("~N", which no encoded name holds). A name never
// reaches the file system or a URL as it is (a "/" made a folder; a quote
// ended the <img> attribute).
std::string pathMapFile(const std::string& condition, std::size_t place) {
  static const char* const kHex = "0123456789ABCDEF";
  std::string encoded;
  for (const char c : condition) {
    const auto byte = static_cast<unsigned char>(c);
    if (std::isalnum(byte) || c == '_' || c == '-') {
      encoded += c;
    } else {
      encoded += {'%', kHex[byte >> 4], kHex[byte & 15]};
    }
  }
  if (encoded.size() > 64) encoded = std::to_string(place + 1).insert(0, 1, '~');
  encoded.insert(0, "paths_");
  encoded.append(".svg");
  return encoded;
}

// A file name as a relative URL: '%' itself escaped.
std::string fileUrl(const std::string& file) {
  std::string url;
  for (const char c : file) url += c == '%' ? std::string("%25") : std::string(1, c);
  return url;
}

// The study's side files (protocol.yaml, operators.csv) are shown in the
// report as text, and held to a budget like every file a program opens.
constexpr std::uintmax_t kMaxSideFileBytes = 1 << 20;

std::string readText(const fs::path& file) {
  return readBoundedFile(file, kMaxSideFileBytes);
}

// A "nice" axis step for a range: 1, 2 or 5 times a power of ten.
double niceStep(double range, int ticks) {
  const double raw = range / std::max(1, ticks);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    if (m * power >= raw) return m * power;
  }
  return 10.0 * power;
}

// An SVG document's opening at its size, with a background filling it.
std::string svgOpening(double width, double height, const char* fill) {
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"" << fill << "\"/>\n";
  return s.str();
}

// A chart's title over its middle, and a grid line with its value at every
// `step` from `from` to `to`, between x = left and x = right; `y` maps a
// value to its row.
template <typename Y>
std::string chartTitleAndGrid(const std::string& title, double width, double left, double right,
                              double from, double to, double step, const Y& y) {
  std::ostringstream s;
  s << "<text x=\"" << width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">"
    << escape(title) << "</text>\n";
  for (double v = from; v <= to + step * 1e-6; v += step) {
    s << "<line x1=\"" << left << "\" x2=\"" << right << "\" y1=\"" << y(v) << "\" y2=\"" << y(v)
      << "\" stroke=\"#ddd\"/>\n";
    s << "<text x=\"" << left - 6 << "\" y=\"" << y(v) + 4
      << "\" text-anchor=\"end\" font-size=\"12\">" << formatFixed(v, step < 0.1 ? 2 : 1)
      << "</text>\n";
  }
  return s.str();
}

// A condition's whisker: the 95 % within-subject interval's half width
// (Cousineau-Morey), which suits the repeated-measures design; the standard
// error where the measure was not analysed.
double whisker(const MeasureAnalysis& a, std::size_t j) {
  return j < a.within_half_95.size() ? a.within_half_95[j] : a.summary[j].standard_error;
}

// The paper's figure: a bar per condition at its mean, the axis from zero,
// with whiskers of the 95 % within-subject interval (the paper's showed the
// between-subject standard error, which hides a within-subject effect).
std::string barChart(const MeasureAnalysis& a) {
  const double width = 480, height = 320, left = 64, right = 16, top = 40, bottom = 48;
  double high = 0.0;
  for (std::size_t j = 0; j < a.summary.size(); ++j) {
    high = std::max(high, a.summary[j].mean + whisker(a, j));
  }
  if (!(high > 0.0)) high = 1.0;
  const double step = niceStep(high, 5);
  const double axis_top = std::ceil(high / step) * step;
  const double plot_w = width - left - right, plot_h = height - top - bottom;
  const auto y = [&](double v) { return top + plot_h * (1.0 - v / axis_top); };
  std::ostringstream s;
  s << svgOpening(width, height, "white");
  s << chartTitleAndGrid(a.title, width, left, width - right, 0.0, axis_top, step, y);
  s << "<text x=\"16\" y=\"" << top + plot_h / 2 << "\" font-size=\"12\" text-anchor=\"middle\" "
    << "transform=\"rotate(-90 16 " << top + plot_h / 2 << ")\">" << escape(a.unit) << "</text>\n";
  const double slot = plot_w / std::max<std::size_t>(1, a.summary.size());
  for (std::size_t j = 0; j < a.summary.size(); ++j) {
    const ConditionSummary& c = a.summary[j];
    const double x = left + slot * (j + 0.5);
    const double bar = slot * 0.5;
    s << "<rect class=\"bar\" x=\"" << x - bar / 2 << "\" y=\"" << y(c.mean) << "\" width=\"" << bar
      << "\" height=\"" << y(0) - y(c.mean) << "\" fill=\"#7a9cc6\"/>\n";
    const double lo = y(std::max(0.0, c.mean - whisker(a, j))), hi = y(c.mean + whisker(a, j));
    s << "<path d=\"M" << x << " " << lo << "V" << hi << "M" << x - 8 << " " << lo << "h16M"
      << x - 8 << " " << hi << "h16\" stroke=\"black\" fill=\"none\"/>\n";
    s << "<text x=\"" << x << "\" y=\"" << height - bottom + 18
      << "\" text-anchor=\"middle\" font-size=\"13\">" << escape(a.conditions[j]) << "</text>\n";
  }
  s << "<line x1=\"" << left << "\" x2=\"" << width - right << "\" y1=\"" << y(0) << "\" y2=\""
    << y(0) << "\" stroke=\"black\"/>\n";
  s << "<text x=\"" << width / 2 << "\" y=\"" << height - 10
    << "\" text-anchor=\"middle\" font-size=\"11\">"
    << (a.within_half_95.empty() ? "mean and standard error over subjects"
                                 : "mean and 95 % within-subject CI (Cousineau-Morey)")
    << "</text>\n";
  s << "</svg>\n";
  return s.str();
}

// One line per subject across the conditions (each point the subject's
// mean), for the within-subject pattern the means hide.
std::string perSubjectChart(const MeasureAnalysis& a) {
  const double width = 480, height = 320, left = 64, right = 90, top = 40, bottom = 48;
  const double plot_w = width - left - right, plot_h = height - top - bottom;
  double low = 0.0, high = 0.0;
  if (a.data.size() > 0) {
    low = a.data.minCoeff();
    high = a.data.maxCoeff();
  }
  if (!(high > low)) high = low + 1.0;
  const double step = niceStep(high - low, 5);
  const double axis_low = std::floor(low / step) * step, axis_high = std::ceil(high / step) * step;
  const auto y = [&](double v) {
    return top + plot_h * (1.0 - (v - axis_low) / (axis_high - axis_low));
  };
  const std::size_t k = a.conditions.size();
  const auto x = [&](std::size_t j) {
    return left + plot_w * (j + 0.5) / std::max<std::size_t>(1, k);
  };
  std::ostringstream s;
  s << svgOpening(width, height, "white");
  s << chartTitleAndGrid(a.title + ", per subject", width, left, left + plot_w, axis_low, axis_high,
                         step, y);
  for (std::size_t j = 0; j < k; ++j) {
    s << "<text x=\"" << x(j) << "\" y=\"" << height - bottom + 18
      << "\" text-anchor=\"middle\" font-size=\"13\">" << escape(a.conditions[j]) << "</text>\n";
  }
  for (Eigen::Index i = 0; i < a.data.rows(); ++i) {
    const char* colour = kPalette[i % 8];
    s << "<polyline class=\"subject\" fill=\"none\" stroke=\"" << colour
      << "\" stroke-width=\"1.5\" points=\"";
    for (Eigen::Index j = 0; j < a.data.cols(); ++j) {
      s << (j ? " " : "") << formatFixed(x(j), 1) << "," << formatFixed(y(a.data(i, j)), 1);
    }
    s << "\"/>\n";
    if (i < 16) {
      s << "<text x=\"" << left + plot_w + 8 << "\" y=\"" << top + 14 * i + 10
        << "\" font-size=\"11\" fill=\"" << colour << "\">" << escape(a.subjects[i]) << "</text>\n";
    }
  }
  s << "<text x=\"" << width / 2 << "\" y=\"" << height - 10
    << "\" text-anchor=\"middle\" font-size=\"11\">each line one subject's means ("
    << escape(a.unit) << ")</text>\n</svg>\n";
  return s.str();
}

struct TrialPath {
  std::string subject;
  std::vector<Eigen::Vector2d> points;
};

// The course (the 4 m road, its centre line) and the trials' paths, in the
// world frame seen from above (x right, y up), 1 m = 6 px.
std::string pathMap(const samples::Course& course, const std::string& condition,
                    const std::vector<TrialPath>& paths, const std::vector<std::string>& subjects) {
  const double scale = 6.0, margin = 6.0;
  const double x0 = -60, x1 = 60, y0 = -40, y1 = 40;  // the 120 m x 80 m area
  const double width = (x1 - x0) * scale, height = (y1 - y0) * scale + 30;
  const auto pt = [&](const Eigen::Vector2d& p) {
    std::ostringstream s;
    s << formatFixed((p.x() - x0) * scale, 1) << "," << formatFixed((y1 - p.y()) * scale + 30, 1);
    return s.str();
  };
  const auto polyline = [&](const std::vector<Eigen::Vector2d>& points, bool closed) {
    std::ostringstream d;  // (string + string here trips GCC 12's -Wrestrict at -O3)
    for (std::size_t i = 0; i < points.size(); ++i) d << (i ? " " : "") << pt(points[i]);
    if (closed && !points.empty()) d << " " << pt(points.front());
    return d.str();
  };
  std::ostringstream s;
  s << svgOpening(width, height, "#e8f0e0");
  s << "<text x=\"" << margin << "\" y=\"20\" font-size=\"15\">Condition " << escape(condition)
    << ": every trial's path (the robot's true position)</text>\n";
  s << "<polyline points=\"" << polyline(course.centreLine(), true)
    << "\" fill=\"none\" stroke=\"#bbb\" stroke-width=\"" << 4.0 * scale
    << "\" stroke-linejoin=\"round\"/>\n";
  s << "<polyline points=\"" << polyline(course.centreLine(), true)
    << "\" fill=\"none\" stroke=\"white\" stroke-dasharray=\"6 6\"/>\n";
  for (const TrialPath& p : paths) {
    const auto at = std::find(subjects.begin(), subjects.end(), p.subject) - subjects.begin();
    s << "<polyline class=\"path\" points=\"" << polyline(p.points, false)
      << "\" fill=\"none\" stroke=\"" << kPalette[at % 8] << "\" stroke-width=\"1.2\"/>\n";
  }
  for (std::size_t i = 0; i < subjects.size(); ++i) {  // legend, in the infield
    const double lx = (-35 - x0) * scale, ly = (15 - y1) * -scale + 30 + 16 * i;
    s << "<rect x=\"" << lx << "\" y=\"" << ly - 9 << "\" width=\"14\" height=\"4\" fill=\""
      << kPalette[i % 8] << "\"/><text x=\"" << lx + 20 << "\" y=\"" << ly - 4
      << "\" font-size=\"11\">" << escape(subjects[i]) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

std::string htmlTable(const std::vector<std::string>& header,
                      const std::vector<std::vector<std::string>>& rows) {
  std::ostringstream s;
  s << "<table><tr>";
  for (const std::string& h : header) s << "<th>" << escape(h) << "</th>";
  s << "</tr>\n";
  for (const auto& r : rows) {
    s << "<tr>";
    for (const std::string& c : r) s << "<td>" << escape(c) << "</td>";
    s << "</tr>\n";
  }
  s << "</table>\n";
  return s.str();
}

const char* stars(double p) {
  return significanceMarks(p);
}
std::string pText(double p) {
  return formatP(p);
}

std::string range(double low, double high, int decimals) {
  if (std::isnan(low) || std::isnan(high)) return "";
  return formatFixed(low, decimals) + " to " + formatFixed(high, decimals);
}

std::string meansHtml(const MeasureAnalysis& a) {
  std::vector<std::vector<std::string>> rows;
  for (std::size_t j = 0; j < a.summary.size(); ++j) {
    const double half = j < a.within_half_95.size() ? a.within_half_95[j] : std::nan("");
    rows.push_back({a.conditions[j], formatFixed(a.summary[j].mean, 4),
                    formatFixed(a.summary[j].standard_error, 4),
                    range(a.summary[j].mean - half, a.summary[j].mean + half, 4)});
  }
  return htmlTable({"condition", "mean", "standard error", "95 % CI (within subjects)"}, rows);
}

std::string sphericityHtml(const MeasureAnalysis& a) {
  const Sphericity& p = a.sphericity;
  const EffectSize& e = a.effect;
  std::ostringstream s;
  if (a.anova.conditions > 2) {
    s << htmlTable({"Mauchly's W", "p", "GG epsilon", "p (GG)", "HF epsilon", "p (HF)"},
                   {{formatFixed(p.mauchly_w, 4), pText(p.mauchly_p), formatFixed(p.gg_epsilon, 4),
                     pText(p.gg_p) + stars(p.gg_p), formatFixed(p.hf_epsilon, 4),
                     pText(p.hf_p) + stars(p.hf_p)}});
    if (std::isnan(p.gg_epsilon)) {
      s << "<p>Sphericity not tested: fewer subjects than conditions.</p>\n";
    }
  } else {
    s << "<p>Two conditions: sphericity holds, nothing to correct.</p>\n";
  }
  s << htmlTable(
      {"partial eta squared", "95 % CI", "generalized eta squared", "95 % CI"},
      {{formatFixed(e.partial_eta2, 3), range(e.partial_eta2_low_95, e.partial_eta2_high_95, 3),
        formatFixed(e.generalized_eta2, 3),
        range(e.generalized_eta2_low_95, e.generalized_eta2_high_95, 3)}});
  s << "<p>Generalized eta squared's interval holds the subjects' spread at its observed value. "
    << escape(powerSentence(a).insert(0, "Planning: ")) << "</p>\n";
  return s.str();
}

std::string pairsHtml(const MeasureAnalysis& a) {
  std::vector<std::vector<std::string>> pairs;
  for (std::size_t i = 0; i < a.lsd.pairs.size(); ++i) {
    const PairDifference& d = a.lsd.pairs[i];
    const PairedTest& p = a.paired[i];
    const double tukey = a.tukey.p[i];
    pairs.push_back({a.conditions[d.a] + " - " + a.conditions[d.b], formatFixed(d.difference, 4),
                     formatFixed(p.t, 3), formatFixed(p.df, 0), pText(p.p),
                     pText(p.p_holm) + stars(p.p_holm), pText(tukey) + stars(tukey),
                     d.at_01   ? "** (1 %)"
                     : d.at_05 ? "* (5 %)"
                               : "n.s."});
  }
  std::ostringstream s;
  s << "<p>Pairs: paired t-tests with Holm's correction are the default; Tukey's HSD uses the "
       "ANOVA's pooled error; Fisher's LSD is the paper's test (LSD "
    << formatFixed(a.lsd.lsd_05, 4) << " " << escape(a.unit) << " at 5 %).</p>\n";
  s << htmlTable({"pair", "difference", "paired t", "df", "p", "p (Holm)", "p (Tukey)", "LSD"},
                 pairs);
  for (std::size_t i : a.disagreements) {
    s << "<p class=\"disagree\">" << escape(disagreementSentence(a, i)) << "</p>\n";
  }
  return s.str();
}

std::string analysisHtml(const MeasureAnalysis& a) {
  std::ostringstream s;
  s << "<h3>" << escape(a.title) << " (" << escape(a.unit) << ")</h3>\n";
  if (!a.dropped.empty()) {
    std::string list;
    for (const std::string& d : a.dropped) list += " " + d;
    s << "<p>Left out (a condition without a value):" << escape(list) << ".</p>\n";
  }
  s << meansHtml(a);
  if (!a.analysed) return s.str() + "<p>Not analysed: too few complete subjects.</p>\n";
  const WithinSubjectsAnova& t = a.anova;
  const auto r = [&](const char* name, const AnovaRow& row, bool f) {
    return std::vector<std::string>{name,
                                    formatFixed(row.ss, 4),
                                    formatFixed(row.df, 0),
                                    std::isnan(row.ms) ? "" : formatFixed(row.ms, 4),
                                    f ? formatFixed(row.f, 2) + stars(row.p) : "",
                                    f ? pText(row.p) : ""};
  };
  s << htmlTable({"SV", "SS", "df", "MS", "F", "p"},
                 {r("A (conditions)", t.condition, true), r("Sub (subjects)", t.subject, false),
                  r("SxA (residual)", t.residual, false), r("Total", t.total, false)});
  s << "<p>Critical F(" << t.condition.df << ", " << t.residual.df
    << ") = " << formatFixed(t.f_critical_05, 2) << " at 5 %, " << formatFixed(t.f_critical_01, 2)
    << " at 1 %.</p>\n";
  return s.str() + sphericityHtml(a) + pairsHtml(a);
}

// What each condition is, with the still the study saved of it (stills/,
// copied beside the page).
std::string conditionsHtml(const std::vector<std::string>& conditions,
                           const std::vector<std::string>& stills) {
  std::ostringstream s;
  s << "<h2>Conditions</h2>\n";
  for (const std::string& name : conditions) {
    s << "<div class=\"condition\">";
    const std::string file = "still_" + name + ".png";
    if (std::find(stills.begin(), stills.end(), file) != stills.end()) {
      s << "<img class=\"still\" src=\"" << escape(fileUrl(file)) << "\" alt=\"condition "
        << escape(name) << "\">";
    }
    const std::optional<samples::Condition> c = samples::conditionNamed(name);
    if (c) {
      s << "<p><strong>" << escape(samples::describe(*c)) << "</strong> (link "
        << samples::paperLink(*c) << ")<br>";
      for (const std::string& line : samples::explain(*c)) s << escape(line) << " ";
      s << "</p>";
    } else {
      s << "<p><strong>" << escape(name) << "</strong>: not one of spir's conditions A-D.</p>";
    }
    s << "</div>\n";
  }
  return s.str();
}

std::string questionnairesHtml(const StudyAnalysis& analysis) {
  std::ostringstream s;
  s << "<h2>Questionnaires</h2>\n";
  if (!analysis.questionnaires) {
    s << "<p>"
      << (analysis.modelled ? kNoQuestionnairesForModels : "No questionnaires.csv in this study.")
      << "</p>\n";
    return s.str();
  }
  const QuestionnaireAnalysis& q = *analysis.questionnaires;
  s << "<p>" << q.rows << " questionnaires: NASA-TLX (raw and weighted by the 15 pairwise "
    << "comparisons) and SUS, after each subject's last trial of each condition.</p>\n";
  for (const MeasureAnalysis& a : q.scores) s << analysisHtml(a);
  std::vector<std::string> header{"item", "statement"};
  if (!q.sus_items.empty()) {
    for (const std::string& c : q.sus_items.front().conditions) header.push_back("median " + c);
  }
  for (const char* h : {"Friedman chi^2", "df", "p"}) header.push_back(h);
  std::vector<std::vector<std::string>> rows;
  for (const ItemRankTest& t : q.sus_items) {
    std::vector<std::string> row{t.name, t.statement};
    for (double m : t.medians) row.push_back(formatFixed(m, 1));
    row.push_back(t.analysed ? formatFixed(t.friedman.chi2, 3) : "");
    row.push_back(t.analysed ? formatFixed(t.friedman.df, 0) : "");
    row.push_back(t.analysed ? pText(t.friedman.p) + stars(t.friedman.p) : "");
    rows.push_back(row);
  }
  s << "<h3>SUS items (Friedman's rank test)</h3>\n" << htmlTable(header, rows);
  return s.str();
}

const char* const kStyle =
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}"
    "table{border-collapse:collapse;margin:.5em 0 1em}td,th{border:1px solid #ccc;"
    "padding:2px 8px;text-align:right}th{background:#f2f2f2}"
    ".model{background:#fff3cd;border:1px solid #e0c060;padding:.6em 1em}"
    "pre{background:#f6f6f6;padding:.6em}figure{display:inline-block;margin:.5em}"
    ".condition{display:flex;gap:1em;align-items:center;margin:.5em 0}"
    ".still{width:240px;border:1px solid #999}.disagree{color:#8a4b00}";

// The study's subjects and conditions (conditions sorted), and each
// condition's paths from the measured trials' logs (5 Hz of the 50 Hz states).
struct StudyPaths {
  std::vector<std::string> subjects;
  std::vector<std::string> conditions;
  std::map<std::string, std::vector<TrialPath>> by_condition;
};

StudyPaths readPaths(const fs::path& study, const std::vector<TrialRow>& rows,
                     ReportSummary& summary) {
  StudyPaths p;
  for (const TrialRow& r : rows) {
    if (std::find(p.subjects.begin(), p.subjects.end(), r.subject) == p.subjects.end()) {
      p.subjects.push_back(r.subject);
    }
    if (std::find(p.conditions.begin(), p.conditions.end(), r.condition) == p.conditions.end()) {
      p.conditions.push_back(r.condition);
    }
    if (r.practice) continue;
    try {
      const Log log = readLog(study / r.log);
      TrialPath path{r.subject, {}};
      for (std::size_t i = 0; i < log.poses.size(); i += 10) {
        path.points.push_back(log.poses[i].world_T_robot.translation().head<2>());
      }
      p.by_condition[r.condition].push_back(std::move(path));
      ++summary.paths_drawn;
    } catch (const std::exception&) {
      ++summary.paths_missing;
    }
  }
  std::sort(p.conditions.begin(), p.conditions.end());
  return p;
}

// A still the study saved (stills/A.png), copied beside the page as
// still_A.png; only for conditions A-D, whose names are safe file names.
// Held to the side files' budget.
void copyStills(const fs::path& study, const fs::path& out,
                const std::vector<std::string>& conditions, std::vector<std::string>& figures) {
  for (const std::string& c : conditions) {
    const fs::path still = study / "stills" / (c + ".png");
    if (!samples::conditionNamed(c) || !fs::is_regular_file(still)) continue;
    const std::string file = "still_" + c + ".png";
    writeFileAtomically(out / file, readBoundedFile(still, 8 * kMaxSideFileBytes));
    figures.push_back(file);
  }
}

// The figures: a bar chart and a per-subject chart per measure, then a path
// map per condition, and the stills.
std::vector<std::string> writeFigures(const fs::path& study, const fs::path& out,
                                      const std::vector<TrialRow>& rows,
                                      const StudyAnalysis& analysis, ReportSummary& summary) {
  std::vector<std::string> figures;
  for (const MeasureAnalysis& a : analysis.measures) {
    if (a.name == "position_error_sum" || a.summary.empty()) continue;
    const std::string file = a.name == "average_speed" ? "speed" : "position_error";
    writeFileAtomically(out / (file + ".svg"), barChart(a));
    writeFileAtomically(out / (file + "_subjects.svg"), perSubjectChart(a));
    figures.push_back(file + ".svg");
    figures.push_back(file + "_subjects.svg");
  }
  const samples::Course course = samples::Course::drivingSchool();
  StudyPaths paths = readPaths(study, rows, summary);
  for (std::size_t i = 0; i < paths.conditions.size(); ++i) {
    const std::string& c = paths.conditions[i];
    const std::string file = pathMapFile(c, i);
    writeFileAtomically(out / file, pathMap(course, c, paths.by_condition[c], paths.subjects));
    figures.push_back(file);
  }
  copyStills(study, out, paths.conditions, figures);
  return figures;
}

// The <img> of each figure whose name starts with `prefix` (the bar and
// per-subject charts: any but "paths_" and "still_", for an empty prefix).
void figureTags(std::ostringstream& h, const std::vector<std::string>& figures,
                const std::string& prefix) {
  for (const std::string& f : figures) {
    const bool other = f.rfind("paths_", 0) != 0 && f.rfind("still_", 0) != 0;
    if (prefix.empty() ? !other : f.rfind(prefix, 0) != 0) continue;
    h << "<figure><img src=\"" << escape(fileUrl(f)) << "\" alt=\"" << escape(f)
      << "\"></figure>\n";
  }
}

std::string trialsTable(const std::vector<TrialRow>& rows) {
  std::vector<std::vector<std::string>> trial_rows;
  for (const TrialRow& r : rows) {
    const LapMeasures& m = r.outcome.lap;
    trial_rows.push_back({r.subject, std::to_string(r.order), r.condition,
                          r.practice ? "practice" : std::to_string(r.repetition),
                          m.completed ? formatFixed(m.lap_time, 1) : "not completed",
                          formatFixed(m.average_speed, 3), formatFixed(m.position_error_mean, 3),
                          formatFixed(m.position_error_sum, 1), formatFixed(m.off_road_time, 1),
                          std::to_string(m.off_road_count)});
  }
  return htmlTable(
      {"subject", "order", "condition", "repetition", "lap time (s)", "average speed (m/s)",
       "position error mean (m)", "sum (m)", "off road (s)", "excursions"},
      trial_rows);
}

// The page's head, the disclaimer for modelled operators and the measures.
void pageOpening(std::ostringstream& h, const StudyAnalysis& analysis, std::size_t figures) {
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
    << "<title>spir study report</title><style>" << kStyle << "</style></head>\n"
    << "<body data-figures=\"" << figures << "\">\n<h1>Study report</h1>\n";
  if (analysis.modelled)
    h << "<p class=\"model\"><strong>" << kModelDisclaimer << "</strong></p>\n";
  h << "<p>" << analysis.trials << " trials (" << analysis.practice << " practice, "
    << analysis.incomplete << " measured without a completed lap). Measures (docs/study.md): "
    << "average speed = course length (252.8 m) / lap time; position error = the distance from "
       "the robot's true position to the centre line at 50 Hz (sum and mean). Each condition's "
       "value for a subject is the mean over its completed trials.</p>\n";
}

std::string reportPage(const fs::path& study, const std::vector<TrialRow>& rows,
                       const StudyAnalysis& analysis, const std::vector<std::string>& figures,
                       const ReportSummary& summary) {
  std::ostringstream h;
  pageOpening(h, analysis, figures.size());
  // Every measure has the same conditions (those of the measured trials), sorted.
  h << conditionsHtml(analysis.measures.front().conditions, figures);
  h << "<h2>Average speed and position error</h2>\n";
  figureTags(h, figures, "");
  h << "<h2>Statistics</h2>\n";
  for (const MeasureAnalysis& a : analysis.measures) h << analysisHtml(a);
  h << questionnairesHtml(analysis);
  h << "<h2>Paths by condition</h2>\n";
  if (summary.paths_missing > 0) {
    h << "<p>" << summary.paths_missing << " trials' logs could not be read; their paths are "
      << "not drawn.</p>\n";
  }
  figureTags(h, figures, "paths_");
  h << "<h2>Protocol</h2>\n<pre>" << escape(readText(study / "protocol.yaml")) << "</pre>\n";
  h << "<h2>Trials, in the counterbalanced order</h2>\n" << trialsTable(rows);
  if (fs::exists(study / "operators.csv")) {
    h << "<h2>Modelled operators' parameters</h2>\n<pre>"
      << escape(readText(study / "operators.csv")) << "</pre>\n";
  }
  // For a headless browser: how many figures finished loading.
  h << "<script>window.addEventListener('load',function(){var n=0;"
       "document.querySelectorAll('img').forEach(function(i){if(i.complete&&i.naturalWidth>0)"
       "n++;});document.body.setAttribute('data-figures-loaded',String(n));});</script>\n"
    << "</body></html>\n";
  return h.str();
}

}  // namespace

ReportSummary writeReport(const fs::path& study, fs::path out) {
  if (out.empty()) out = study / "report";
  const std::vector<TrialRow> rows = readTrials(study / "trials.csv");
  const StudyAnalysis analysis = analyseStudy(rows, study);
  fs::create_directories(out);
  ReportSummary summary;
  summary.page = out / "index.html";
  const std::vector<std::string> figures = writeFigures(study, out, rows, analysis, summary);
  summary.figures = static_cast<int>(figures.size());
  writeFileAtomically(summary.page, reportPage(study, rows, analysis, figures, summary));
  return summary;
}

}  // namespace spir::study
