#include "study/csv_table.h"

#include <spir/util/csv.h>
#include <spir/util/file.h>
#include <spir/util/utf8.h>

#include <cmath>

namespace spir::study {

namespace fs = std::filesystem;

CsvCells::CsvCells(const fs::path& file, int line, const std::map<std::string, std::size_t>& index,
                   std::vector<std::string> cells)
    : file_(file), line_(line), index_(index), cells_(std::move(cells)) {}

void CsvCells::fail(const std::string& problem) const {
  throw InputError(file_.string(), line_, "", problem);
}

std::string CsvCells::text(const std::string& column) const {
  const auto it = index_.find(column);
  if (it == index_.end()) return "";
  if (it->second >= cells_.size()) fail("column '" + column + "' missing");
  return cells_[it->second];
}

double CsvCells::number(const std::string& column) const {
  const std::string t = text(column);
  if (t.empty()) return 0.0;
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != t.size() || !std::isfinite(v) || std::abs(v) > kMaxCsvValue) {
    fail("column '" + column + "': not a number within +-1e12: '" + t + "'");
  }
  return v;
}

int CsvCells::count(const std::string& column) const {
  return integer(column, 0, 1'000'000'000);
}

int CsvCells::integer(const std::string& column, int low, int high) const {
  const double v = number(column);
  if (v < low || v > high || v != std::floor(v)) {
    fail("column '" + column + "': not a whole number in [" + std::to_string(low) + ", " +
         (high == 1'000'000'000 ? std::string("1e9") : std::to_string(high)) + "]");
  }
  return static_cast<int>(v);
}

std::string CsvCells::name(const std::string& column) const {
  const std::string t = text(column);
  if (t.size() > 200 || !isWellFormedUtf8(t, false)) {
    fail("column '" + column + "': not UTF-8 text of at most 200 bytes without control characters");
  }
  return t;
}

CsvTable::CsvTable(fs::path file, std::uintmax_t max_bytes,
                   const std::vector<std::string>& required)
    : file_(std::move(file)) {
  checkBoundedFile(file_, max_bytes);
  in_.open(file_);
  if (!in_) throw InputError(file_.string(), 0, "", "cannot read");
  skipByteOrderMark(in_);
  std::string line;
  if (!std::getline(in_, line)) throw InputError(file_.string(), 0, "", "empty");
  const std::vector<std::string> header = splitCsvLine(line);
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (!index_.emplace(header[i], i).second) {  // which copy would count is anyone's guess
      throw InputError(file_.string(), 1, header[i], "column given twice");
    }
  }
  for (const std::string& needed : required) {
    if (!index_.count(needed))
      throw InputError(file_.string(), 1, "", "no column '" + needed + "'");
  }
}

bool CsvTable::next() {
  while (std::getline(in_, row_)) {
    ++line_;
    if (!row_.empty()) return true;
  }
  return false;
}

CsvCells CsvTable::cells() const {
  return CsvCells(file_, line_, index_, splitCsvLine(row_));
}

}  // namespace spir::study
