#include "study/studentized_range.h"

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/quadrature/gauss.hpp>
#include <boost/math/tools/roots.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace spir::study {

namespace {

constexpr int kOuterPanels = 12;  // over the integrand's window in s

// A composite 20-point Gauss-Legendre rule over `panels` equal panels.
template <typename F>
double compositeGauss(const F& f, double from, double to, int panels) {
  if (!(to > from)) return 0.0;
  const double width = (to - from) / panels;
  double total = 0.0;
  for (int i = 0; i < panels; ++i) {
    const double lo = from + i * width;
    total += boost::math::quadrature::gauss<double, 20>::integrate(f, lo, lo + width);
  }
  return total;
}

double normalCdf(double x) {
  return 0.5 * std::erfc(-x / std::sqrt(2.0));
}
double normalUpper(double x) {
  return 0.5 * std::erfc(x / std::sqrt(2.0));
}
double normalPdf(double x) {
  return std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI);
}

// k phi(z) (Phi(z)^m - (Phi(z) - Phi(z - w))^m), m = k - 1, as
// k phi(z) b sum_j a^j c^(m-1-j) with a = Phi(z), b = Phi(z - w), c = a - b.
double rangeIntegrand(double z, double w, int k) {
  const int m = k - 1;
  const double a = normalCdf(z);
  const double b = normalCdf(z - w);
  if (b <= 0.0) return 0.0;
  // a - b without cancellation where both are near 1.
  const double c = z - w > 0.0 ? normalUpper(z - w) - normalUpper(z) : a - b;
  double sum = 0.0;
  if (c > 0.0) {
    const double ratio = a / c;  // >= 1
    double term = std::pow(c, m - 1);
    for (int j = 0; j < m; ++j, term *= ratio) sum += term;
  } else {
    sum = std::pow(a, m - 1);  // only the j = m - 1 term survives c = 0
  }
  return k * normalPdf(z) * b * sum;
}

// P(W > w), the range of k standard normals above w > 0. The integrand's
// mass lies within 9 of 0 (phi) and, far in the tail, within 7 of w / 2
// (phi(z) Phi(z - w) ~ exp(-(z - w/2)^2 - w^2/4)): a composite 20-point
// Gauss-Legendre rule on unit panels over both covers it to about 1e-15
// relative.
double rangeUpperTail(double w, int k) {
  if (w > 60.0) return 0.0;  // below 1e-390: beyond double
  const double from = std::min(-9.0, w / 2.0 - 7.0);
  const double to = std::max(9.0, w / 2.0 + 7.0);
  const int panels = static_cast<int>(std::ceil(to - from));
  return compositeGauss([&](double z) { return rangeIntegrand(z, w, k); }, from, to, panels);
}

void checkArguments(int k, double df) {
  if (k < 2 || k > 1000 || !(df >= 1.0) || std::isinf(df)) {
    throw std::invalid_argument(
        "the studentized range needs 2 <= k <= 1000 and finite df >= 1, got k " +
        std::to_string(k) + ", df " + std::to_string(df));
  }
}

}  // namespace

double studentizedRangeUpperTail(double q, int k, double df) {
  checkArguments(k, df);
  if (std::isnan(q)) throw std::invalid_argument("the studentized range's q is not a number");
  if (q <= 0.0) return 1.0;
  if (std::isinf(q)) return 0.0;
  const boost::math::chi_squared chi(df);
  // S = sqrt(X / df), X ~ chi^2(df): f_S(s) = f_X(df s^2) 2 df s.
  const auto integrand = [&](double s) {
    if (s <= 0.0) return 0.0;
    const double density = boost::math::pdf(chi, df * s * s) * 2.0 * df * s;
    if (density == 0.0) return 0.0;
    return density * rangeUpperTail(q * s, k);
  };
  // The integrand is log-concave in s and peaks where the derivative of
  // log f_S(s) - (q s)^2 / 4 vanishes (the range's tail falls about as
  // exp(-w^2 / 4)), at s* <= 1, with a width about 1 / sqrt(2 df + q^2): 16
  // times sqrt(2) that width either side holds all but ~1e-50 of it. S's own
  // density lies within 13 / sqrt(df) of 1.
  const double peak = std::sqrt(std::max(0.0, df - 1.0) / (df + q * q / 2.0));
  const double width = 1.0 / std::sqrt(df + q * q / 2.0);
  const double from = std::max(0.0, peak - 16.0 * width);
  const double to = std::min(1.0 + 13.0 / std::sqrt(df), peak + 16.0 * width);
  // A fixed composite rule, not an adaptive one: the inner integral's last
  // bits are noise that an adaptive rule at this tolerance would chase.
  return compositeGauss(integrand, from, peak, kOuterPanels / 2) +
         compositeGauss(integrand, peak, to, kOuterPanels / 2);
}

double studentizedRangeQuantile(double alpha, int k, double df) {
  checkArguments(k, df);
  if (!(alpha > 0.0 && alpha < 1.0)) {
    throw std::invalid_argument("the studentized range's alpha must lie in (0, 1)");
  }
  const auto excess = [&](double q) { return studentizedRangeUpperTail(q, k, df) - alpha; };
  double high = 4.0;
  double at_high = excess(high);  // each evaluation is a double integral
  while (at_high > 0.0) at_high = excess(high *= 2.0);
  boost::math::tools::eps_tolerance<double> tolerance(45);
  std::uintmax_t iterations = 100;
  const auto [low_end, high_end] = boost::math::tools::toms748_solve(
      excess, 0.0, high, 1.0 - alpha, at_high, tolerance, iterations);
  return 0.5 * (low_end + high_end);
}

}  // namespace spir::study
