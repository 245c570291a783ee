#include "spir/util/percentile.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spir {

std::uint64_t nearestRank(std::uint64_t n, double p) {
  if (n == 0) throw std::invalid_argument("percentile of no values");
  if (!(p >= 0.0 && p <= 1.0)) throw std::invalid_argument("percentile: p must lie in [0, 1]");
  const double exact = p * static_cast<double>(n);
  const double nearest = std::round(exact);
  const double rank = std::abs(exact - nearest) <= 1e-9 ? nearest : std::ceil(exact);
  return std::clamp<std::uint64_t>(static_cast<std::uint64_t>(rank), 1, n);
}

double percentile(std::vector<double> values, double p) {
  const std::uint64_t rank = nearestRank(values.size(), p);
  const auto at = values.begin() + static_cast<std::ptrdiff_t>(rank - 1);
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

}  // namespace spir
