#pragma once
// The number formats of every file spir writes for people and tables
// (frames.csv, summary.json's derived figures, trials.csv, stats.md, the
// report), and the one for files read back exactly (YAML it writes).
// Pure functions, thread-safe, independent of the C++ locale.

#include <string>

namespace spir {

/// `value` with exactly `decimals` digits after the point, as "%.*f" writes
/// it (the exact binary value rounded, an exact tie to even); NaN as "" (an
/// empty field means "not applicable"), infinities as "inf" and "-inf".
std::string formatFixed(double value, int decimals);

/// The shortest decimal text that reads back as the same double (std::to_chars);
/// NaN and infinities as formatFixed writes them.
std::string formatExact(double value);

}  // namespace spir
