#pragma once
// The one percentile every summary reports (frame times, truth errors, ages).
//
// Definition (nearest rank): of n values sorted ascending x_1 <= ... <= x_n,
// the p-th percentile (p in [0, 1]) is x_r with r = max(1, ceil(p n)): the
// smallest value such that at least a fraction p of the values are at most
// it. It is always one of the values (never interpolated); p = 0 gives the
// minimum, p = 1 the maximum, p = 0.5 of an even count the lower middle.
// p n is taken as the integer it lies within 1e-9 of, so that 0.95 * 100
// gives rank 95 whatever the rounding of 0.95.
//
// Pure functions, thread-safe.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace spir {

/// The 1-based rank r above for n >= 1 values; throws std::invalid_argument
/// for n = 0 or p outside [0, 1].
std::uint64_t nearestRank(std::uint64_t n, double p);

/// The p-th percentile of `values` (any order; taken by value and reordered).
/// Throws std::invalid_argument for an empty set or p outside [0, 1].
double percentile(std::vector<double> values, double p);

}  // namespace spir
