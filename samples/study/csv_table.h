#pragma once
// The study's CSV files (trials.csv, questionnaires.csv) read by column
// name, with one set of rules: a file of bounded size; a UTF-8 byte-order
// mark skipped and CRLF read as LF; a header whose columns are each named
// once and hold the ones needed; blank lines skipped; and cells read as
// text, names (UTF-8 of at most 200 bytes, no control characters), numbers
// (finite, within +-1e12) or whole counts. Every refusal is an InputError
// naming the file, the line and the column. Plain values; one thread.

#include <spir/util/input_error.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace spir::study {

/// Numbers in the study's CSV files lie within +-this (so that sums over a
/// study stay finite).
inline constexpr double kMaxCsvValue = 1e12;

/// One row's cells, by column name.
class CsvCells {
 public:
  CsvCells(const std::filesystem::path& file, int line,
           const std::map<std::string, std::size_t>& index, std::vector<std::string> cells);

  [[noreturn]] void fail(const std::string& problem) const;
  /// The cell as written; "" for a column the file does not have.
  std::string text(const std::string& column) const;
  /// A number within +-kMaxCsvValue; 0 for an empty cell.
  double number(const std::string& column) const;
  /// A whole number in [0, 1e9].
  int count(const std::string& column) const;
  /// A whole number in [low, high].
  int integer(const std::string& column, int low, int high) const;
  /// Text that goes into reports.
  std::string name(const std::string& column) const;

 private:
  const std::filesystem::path& file_;
  int line_;
  const std::map<std::string, std::size_t>& index_;
  std::vector<std::string> cells_;
};

/// A CSV file opened by its header.
class CsvTable {
 public:
  /// Throws InputError for a file beyond `max_bytes`, unreadable, empty,
  /// with a column named twice or without one of `required`.
  CsvTable(std::filesystem::path file, std::uintmax_t max_bytes,
           const std::vector<std::string>& required);
  /// The next non-blank row; false at the end.
  bool next();
  CsvCells cells() const;
  int line() const { return line_; }
  const std::filesystem::path& file() const { return file_; }

 private:
  std::filesystem::path file_;
  std::ifstream in_;
  std::map<std::string, std::size_t> index_;
  std::string row_;
  int line_ = 1;
};

}  // namespace spir::study
