// spir_report's inputs (samples/study/report.h): a study folder whose
// trials.csv, protocol.yaml and operators.csv come from the bytes (three
// parts, split at 0xFF bytes; the logs are missing, as a copied study's may
// be). Properties: a refusal is std::runtime_error or std::invalid_argument
// and writes no page; an accepted study's page and figures hold only the
// tags spir_report writes (nothing from the input became markup), one
// script, and every figure the page names is a file in the report folder.
#include "fuzz_support.h"

#include "study/report.h"

#include <cctype>
#include <filesystem>
#include <set>
#include <string>

namespace {

namespace fs = std::filesystem;

// The tags spir_report writes in the page and its SVG figures.
const std::set<std::string> kTags = {
    "!DOCTYPE", "html",   "head",  "meta", "title",    "style", "body",   "h1",     "h2",  "h3",
    "p",        "strong", "table", "tr",   "th",       "td",    "pre",    "figure", "img", "script",
    "svg",      "rect",   "line",  "text", "polyline", "path",  "circle", "g",      "div", "br"};

void checkMarkup(const fs::path& file, const std::string& text, int& scripts) {
  for (std::size_t at = text.find('<'); at != std::string::npos; at = text.find('<', at + 1)) {
    std::size_t end = at + 1;
    if (end < text.size() && text[end] == '/') ++end;
    const std::size_t start = end;
    while (end < text.size() && (std::isalnum(static_cast<unsigned char>(text[end])) ||
                                 text[end] == '!' || text[end] == '-')) {
      ++end;
    }
    const std::string tag = text.substr(start, end - start);
    if (!kTags.count(tag)) {
      // Appended, not chained with +: GCC 12's -Wrestrict misfires on the chain.
      std::string what = file.filename().string();
      what.append(": a tag spir_report does not write: <").append(tag);
      what.append(" at byte ").append(std::to_string(at));
      spir::fuzz::fail(what);
    }
    if (tag == "script" && text[at + 1] != '/') ++scripts;
  }
}

// The figures the page names (src="..." with %25 for %) exist beside it.
void checkFigures(const fs::path& dir, const std::string& page) {
  const std::string key = "src=\"";
  for (std::size_t at = page.find(key); at != std::string::npos; at = page.find(key, at + 1)) {
    const std::size_t end = page.find('"', at + key.size());
    const std::string url = page.substr(at + key.size(), end - at - key.size());
    std::string name;  // "%25" back to "%", byte by byte
    for (std::size_t i = 0; i < url.size(); ++i) {
      name.push_back(url[i]);
      if (url.compare(i, 3, "%25") == 0) i += 2;
    }
    if (name.find('/') != std::string::npos || !fs::is_regular_file(dir / name)) {
      name.insert(0, "the page names a figure that is not a file beside it: ");
      spir::fuzz::fail(name);
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path study = spir::fuzz::scratchDir() / "study";
  fs::remove_all(study);
  fs::create_directories(study);
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::size_t first = bytes.find('\xFF');
  const std::size_t second = first == std::string::npos ? first : bytes.find('\xFF', first + 1);
  spir::fuzz::writeFile(study / "trials.csv", bytes.substr(0, first));
  if (first != std::string::npos) {
    spir::fuzz::writeFile(study / "protocol.yaml", bytes.substr(first + 1, second - first - 1));
  }
  if (second != std::string::npos) {
    spir::fuzz::writeFile(study / "operators.csv", bytes.substr(second + 1));
  }
  spir::study::ReportSummary summary;
  try {
    summary = spir::study::writeReport(study);
  } catch (const std::runtime_error&) {
    if (fs::exists(study / "report" / "index.html")) spir::fuzz::fail("a refused study has a page");
    return 0;
  } catch (const std::invalid_argument&) {
    if (fs::exists(study / "report" / "index.html")) spir::fuzz::fail("a refused study has a page");
    return 0;
  }
  int scripts = 0;
  const std::string page = spir::fuzz::readAll(summary.page);
  checkMarkup(summary.page, page, scripts);
  if (scripts != 1) spir::fuzz::fail("the page has " + std::to_string(scripts) + " scripts");
  checkFigures(study / "report", page);
  for (const auto& entry : fs::directory_iterator(study / "report")) {
    if (entry.path().extension() != ".svg") continue;
    int none = 0;
    checkMarkup(entry.path(), spir::fuzz::readAll(entry.path()), none);
    if (none != 0) spir::fuzz::fail(entry.path().filename().string().append(" has a script"));
  }
  return 0;
}
