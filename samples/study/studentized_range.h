#pragma once
// The studentized range distribution, for Tukey's HSD (stats.h): the range
// of k independent standard normal values divided by an independent
// sqrt(chi^2_df / df). Boost.Math has no such distribution; this one
// integrates its definition numerically (composite Gauss-Legendre):
//
//   P(W > w)      = k * integral phi(z) (Phi(z)^(k-1) - (Phi(z) - Phi(z-w))^(k-1)) dz
//   P(Q > q; df)  = integral f_S(s) P(W > q s) ds,   S = sqrt(chi^2_df / df)
//
// The upper tail is integrated directly (never 1 - the lower tail), so small
// p values keep their relative accuracy; the difference of powers is summed
// as b * sum a^j c^(m-1-j) with b = Phi(z - w). Pure functions; thread-safe.

namespace spir::study {

/// P(Q > q) for the studentized range of `k` means (2 <= k <= 1000) with
/// `df` >= 1 degrees of freedom for the error; q <= 0 gives 1, q = inf 0.
/// Throws std::invalid_argument for k or df out of range, or q NaN.
double studentizedRangeUpperTail(double q, int k, double df);

/// The upper `alpha` quantile: the q with P(Q > q) = alpha (0 < alpha < 1).
double studentizedRangeQuantile(double alpha, int k, double df);

}  // namespace spir::study
