#pragma once
// CSV lines as spir's files hold them (the log's CSV files, frames.csv,
// trials.csv): fields separated by commas, no quoting, so a field never holds
// a comma or a line break. Pure functions, thread-safe.

#include <string>
#include <string_view>
#include <vector>

namespace spir {

/// The fields of one line (without its line break): n commas give n + 1
/// fields, so "" is one empty field and "a," is "a" and "". A trailing '\r'
/// (a CRLF file read by lines) is not part of the last field.
std::vector<std::string> splitCsvLine(std::string_view line);

/// The line splitCsvLine reads back as `fields` (none may hold a comma).
std::string joinCsvLine(const std::vector<std::string>& fields);

}  // namespace spir
