// The statistics against the paper's tables (docs/spec.md §8) and against results
// known independently of Boost: closed forms of the F and t distributions
// for small degrees of freedom, and a data set whose sums of squares were
// worked out by hand in exact fractions (cell residuals), and data whose
// subjects differ by up to 1e12 times the residual, against sums of squares
// computed in exact rational arithmetic from the same doubles.

#include "study/stats.h"
#include "study/studentized_range.h"

#include <gtest/gtest.h>

#include <boost/math/distributions/students_t.hpp>
#include <boost/multiprecision/cpp_int.hpp>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace {

using spir::study::anovaFromSums;
using spir::study::fisherLsd;
using spir::study::withinSubjectsAnova;

TEST(Stats, ThePapersSpeedTableAndWhatItsRoundingAllows) {
  // Speeds: SS_A 0.4453 (2), SS_sub 0.1402 (7), SS_SxA 0.0959 (14).
  const auto a = anovaFromSums(0.4453, 0.1402, 0.0959, 8, 3);
  EXPECT_EQ(a.condition.df, 2);
  EXPECT_EQ(a.subject.df, 7);
  EXPECT_EQ(a.residual.df, 14);
  EXPECT_EQ(a.total.df, 23);
  EXPECT_NEAR(a.total.ss, 0.6814, 1e-4);  // the paper prints 0.6815 (its rounding)
  EXPECT_NEAR(a.condition.ms, 0.2226, 1e-4);
  EXPECT_NEAR(a.residual.ms, 0.0068, 1e-4);
  // The printed sums give F = 32.50 and an LSD of 0.0888. The paper prints
  // 32.47 and 0.088, which no sums that round to its printed ones give:
  // the rounding allows F in [32.48, 32.53] and an LSD in [0.08873, 0.08878].
  EXPECT_NEAR(a.condition.f, 32.5036, 1e-4);
  const double f_low = anovaFromSums(0.44525, 0.1402, 0.09595, 8, 3).condition.f;
  const double f_high = anovaFromSums(0.44535, 0.1402, 0.09585, 8, 3).condition.f;
  EXPECT_NEAR(f_low, 32.4831, 1e-4);
  EXPECT_NEAR(f_high, 32.5243, 1e-4);
  EXPECT_LT(32.47, f_low) << "the paper's F lies outside what its rounding allows";
  EXPECT_NEAR(a.f_critical_01, 6.51, 0.005);
  EXPECT_LT(a.condition.p, 0.01);
  const auto lsd = fisherLsd({0.5, 0.7, 0.9}, a.residual.ms, a.residual.df, 8);
  EXPECT_NEAR(lsd.lsd_05, 0.08876, 1e-5);
  EXPECT_GT(fisherLsd({}, 0.09585 / 14, 14, 8).lsd_05, 0.0885) << "0.088 is not a rounding of it";
}

TEST(Stats, ReproducesThePapersPositionErrorTable) {
  const auto a = anovaFromSums(0.2834, 0.3901, 0.2704, 8, 3);
  // 7.3365 from the printed sums; the paper's 7.33 is within their rounding
  // (F in [7.3339, 7.3392]).
  EXPECT_NEAR(a.condition.f, 7.3365, 1e-4);
  EXPECT_LT(anovaFromSums(0.28335, 0.3901, 0.27045, 8, 3).condition.f, 7.335);
  EXPECT_NEAR(a.total.ss, 0.9439, 1e-4);
  EXPECT_NEAR(a.f_critical_01, 6.51, 0.005);
  EXPECT_LT(a.condition.p, 0.01);
  const auto lsd = fisherLsd({0.3, 0.5, 0.6}, a.residual.ms, a.residual.df, 8);
  EXPECT_NEAR(lsd.lsd_05, 0.149, 0.0005);
  // The paper's comparisons: A differs from B and C, B and C do not differ.
  ASSERT_EQ(lsd.pairs.size(), 3u);
  EXPECT_TRUE(lsd.pairs[0].at_05);   // 0.3 - 0.5
  EXPECT_TRUE(lsd.pairs[1].at_05);   // 0.3 - 0.6
  EXPECT_FALSE(lsd.pairs[2].at_05);  // 0.5 - 0.6 < 0.149
}

TEST(Stats, QuantilesMatchPrintedTables) {
  EXPECT_NEAR(spir::study::tCritical(0.05, 14), 2.1448, 1e-4);
  EXPECT_NEAR(spir::study::tCritical(0.01, 14), 2.9768, 1e-4);
  EXPECT_NEAR(spir::study::tCritical(0.05, 7), 2.3646, 1e-4);
  EXPECT_NEAR(spir::study::fCritical(0.05, 2, 14), 3.7389, 1e-4);
  EXPECT_NEAR(spir::study::fCritical(0.01, 3, 21), 4.8740, 1e-4);
}

TEST(Stats, FpMatchesTheClosedFormForTwoNumeratorDegrees) {
  // With df1 = 2, P(F > f) = (1 + 2 f / df2)^(-df2 / 2) exactly.
  for (double ss_a : {0.01, 0.1, 0.4453, 2.0}) {
    const auto a = anovaFromSums(ss_a, 0.1402, 0.0959, 8, 3);
    EXPECT_NEAR(a.condition.p, std::pow(1.0 + 2.0 * a.condition.f / 14.0, -7.0), 1e-12)
        << "SS_A " << ss_a;
  }
}

// 4 subjects x 3 conditions; by hand (exact): SS_A 81/2, SS_sub 65/4,
// SS_SxA 3/2, F = 81 on (2, 6), p = (1 + 2 * 81 / 6)^-3.
const Eigen::MatrixXd kHandData =
    (Eigen::MatrixXd(4, 3) << 3, 5, 7, 4, 6, 9, 2, 5, 6, 5, 7, 10).finished();

TEST(Stats, WithinSubjectsAnovaMatchesAHandWorkedExample) {
  const auto a = withinSubjectsAnova(kHandData);
  EXPECT_NEAR(a.condition.ss, 40.5, 1e-12);
  EXPECT_NEAR(a.subject.ss, 16.25, 1e-12);
  EXPECT_NEAR(a.residual.ss, 1.5, 1e-12);
  EXPECT_NEAR(a.total.ss, 58.25, 1e-12);
  EXPECT_NEAR(a.condition.f, 81.0, 1e-9);
  EXPECT_NEAR(a.condition.p, std::pow(1.0 + 2.0 * 81.0 / 6.0, -3.0), 1e-12);
}

// The exact sums of squares of data (each double an exact rational):
// conditions, subjects, residual (the double-centred cells), in that order.
std::array<double, 3> exactSums(const Eigen::MatrixXd& data) {
  using Rational = boost::multiprecision::cpp_rational;
  const auto exact = [](double x) -> Rational {
    int exponent = 0;
    const double mantissa = std::frexp(x, &exponent);
    Rational r(static_cast<std::int64_t>(std::ldexp(mantissa, 53)));
    const int shift = exponent - 53;
    const Rational power = Rational(boost::multiprecision::cpp_int(1) << std::abs(shift));
    return shift >= 0 ? Rational(r * power) : Rational(r / power);
  };
  const Eigen::Index n = data.rows(), k = data.cols();
  std::vector<Rational> row(n), column(k);
  Rational grand = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < k; ++j) {
      const Rational x = exact(data(i, j));
      row[i] += x / k;
      column[j] += x / n;
      grand += x / (n * k);
    }
  }
  Rational conditions = 0, subjects = 0, residual = 0;
  for (Eigen::Index j = 0; j < k; ++j) conditions += n * (column[j] - grand) * (column[j] - grand);
  for (Eigen::Index i = 0; i < n; ++i) subjects += k * (row[i] - grand) * (row[i] - grand);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < k; ++j) {
      const Rational r = exact(data(i, j)) - row[i] - column[j] + grand;
      residual += r * r;
    }
  }
  return {conditions.convert_to<double>(), subjects.convert_to<double>(),
          residual.convert_to<double>()};
}

// Subjects far apart and conditions that do not differ: the old residual,
// total - conditions - subjects clamped at 0, lost every digit from a spread
// of about 1e10 times the residual and printed F = inf, p < 0.0001 on data
// whose true F is below 1. Now every sum, F and p agree with exact
// arithmetic on the same doubles, up to a spread of 1e12.
TEST(Stats, SumsOfSquaresStayExactWhenSubjectsDifferByFarMore) {
  std::uint64_t state = 12345;
  const auto noise = [&state] {  // small values, no condition effect
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 40) / static_cast<double>(1ull << 24) - 0.5;
  };
  for (const double spread : {1.0, 1e4, 1e8, 1e10, 1e11, 1e12}) {
    Eigen::MatrixXd data(8, 3);
    for (int i = 0; i < 8; ++i) {
      const double subject = spread * (1.0 + 0.37 * i);
      for (int j = 0; j < 3; ++j) data(i, j) = subject + noise();
    }
    const std::array<double, 3> truth = exactSums(data);
    const auto a = withinSubjectsAnova(data);
    EXPECT_NEAR(a.condition.ss, truth[0], 1e-9 * truth[0]) << "spread " << spread;
    EXPECT_NEAR(a.subject.ss, truth[1], 1e-12 * truth[1]) << "spread " << spread;
    EXPECT_NEAR(a.residual.ss, truth[2], 1e-9 * truth[2]) << "spread " << spread;
    const auto exact = anovaFromSums(truth[0], truth[1], truth[2], 8, 3);
    EXPECT_NEAR(a.condition.f, exact.condition.f, 1e-8 * exact.condition.f) << "spread " << spread;
    EXPECT_NEAR(a.condition.p, exact.condition.p, 1e-8) << "spread " << spread;
    EXPECT_GT(a.condition.p, 0.01) << "no condition effect, spread " << spread;
  }
}

// 6 subjects x 4 conditions, against R 4.2 (afex 1.2's aov_ez, whose
// sphericity test and corrections are car's; the eta^2 interval by uniroot
// on pf with ncp):
//   Mauchly W 0.255784350136, p 0.421100992435636
//   GG eps 0.717251939976876, p 9.06557557347176e-06
//   HF eps 1.27687260756766, p 2.27406424367058e-07 (HF taken as 1)
//   pes 0.888017656966951 [0.682573165014640, 0.923381290346734], ges 0.73992159899337
TEST(Stats, SphericityAndEffectSizesMatchR) {
  Eigen::MatrixXd d(6, 4);
  d << 5.1, 4.2, 6.3, 7.0, 4.8, 4.9, 6.1, 6.2, 6.0, 5.2, 7.4, 8.9, 5.5, 4.1, 6.0, 6.6, 4.9, 5.3,
      7.1, 7.9, 5.8, 4.4, 6.9, 7.2;
  const auto a = withinSubjectsAnova(d);
  EXPECT_NEAR(a.condition.f, 39.649896265560066, 1e-10);
  const auto s = spir::study::sphericity(d, a);
  const auto near = [](double got, double want) {
    return std::abs(got - want) <= 1e-9 * std::abs(want);
  };
  EXPECT_PRED2(near, s.mauchly_w, 0.255784350136);
  EXPECT_PRED2(near, s.mauchly_p, 0.421100992435636);
  EXPECT_PRED2(near, s.gg_epsilon, 0.717251939976876);
  EXPECT_PRED2(near, s.gg_p, 9.06557557347176e-06);
  EXPECT_PRED2(near, s.hf_epsilon, 1.27687260756766);
  EXPECT_PRED2(near, s.hf_p, 2.27406424367058e-07);
  const auto e = spir::study::effectSize(a);
  EXPECT_PRED2(near, e.partial_eta2, 0.888017656966951);
  EXPECT_PRED2(near, e.generalized_eta2, 0.73992159899337);
  EXPECT_NEAR(e.partial_eta2_low_95, 0.682573165014640, 1e-8);
  EXPECT_NEAR(e.partial_eta2_high_95, 0.923381290346734, 1e-8);
  // Generalized eta^2's bounds: the partial bounds with SS_sub / SS_SxA held.
  const double share = a.subject.ss / a.residual.ss;
  const auto ges = [&](double p) { return p / (p + (1 - p) * (1 + share)); };
  EXPECT_NEAR(ges(e.partial_eta2), e.generalized_eta2, 1e-12);
  EXPECT_NEAR(e.generalized_eta2_low_95, ges(0.682573165014640), 1e-8);
  EXPECT_NEAR(e.generalized_eta2_high_95, ges(0.923381290346734), 1e-8);
  EXPECT_LT(e.generalized_eta2_low_95, e.generalized_eta2);
  EXPECT_GT(e.generalized_eta2_high_95, e.generalized_eta2);
  // Cousineau-Morey half widths; R: y <- d - rowMeans(d) + mean(d),
  // qt(0.975, 5) * sqrt(4 / 3) * apply(y, 2, sd) / sqrt(6).
  const std::vector<double> half = spir::study::withinSubjectHalfWidths95(d);
  ASSERT_EQ(half.size(), 4u);
  EXPECT_PRED2(near, half[0], 0.575012421942255);
  EXPECT_PRED2(near, half[1], 0.515779793969522);
  EXPECT_PRED2(near, half[2], 0.180416134153953);
  EXPECT_PRED2(near, half[3], 0.560791104608244);
  // Two conditions: sphericity holds, nothing is corrected.
  const auto two = spir::study::sphericity(d.leftCols(2), withinSubjectsAnova(d.leftCols(2)));
  EXPECT_EQ(two.gg_epsilon, 1.0);
  EXPECT_EQ(two.mauchly_w, 1.0);
  EXPECT_EQ(two.gg_p, withinSubjectsAnova(d.leftCols(2)).condition.p);
}

// Power and the subjects a study needs, against R:
//   pw <- function(e, n, k, a = 0.05) { df1 <- k - 1; df2 <- (n - 1) * df1;
//     l <- e / (1 - e) * (df1 + df2 + 1); 1 - pf(qf(1 - a, df1, df2), df1, df2, ncp = l) }
TEST(Stats, PowerAndSubjectsNeededMatchR) {
  using spir::study::anovaPower;
  using spir::study::subjectsForPower;
  EXPECT_NEAR(anovaPower(0.2, 10, 3, 0.05), 0.455099799457994, 1e-9);
  EXPECT_NEAR(anovaPower(0.5, 4, 4, 0.05), 0.678924657071791, 1e-9);
  EXPECT_NEAR(anovaPower(0.05, 30, 2, 0.05), 0.235014146953600, 1e-9);
  // The fewest n with pw(e, n, 3) >= power, by R's while loop.
  EXPECT_EQ(subjectsForPower(0.2, 3, 0.05, 0.8), 21);
  EXPECT_EQ(subjectsForPower(0.2, 3, 0.05, 0.9), 27);
  EXPECT_EQ(subjectsForPower(0.05, 3, 0.05, 0.8), 93);
  EXPECT_EQ(subjectsForPower(0.05, 3, 0.05, 0.9), 122);
  EXPECT_EQ(subjectsForPower(0.0, 3, 0.05, 0.8), 0);   // no effect: no number helps
  EXPECT_EQ(subjectsForPower(1e-7, 3, 0.05, 0.8), 0);  // beyond 10 000 subjects
}

// Two-sided p of Student's t with 3 degrees of freedom, in closed form.
double studentP3(double t) {
  const double u = std::abs(t) / std::sqrt(3.0);
  return 1.0 - 2.0 / M_PI * (u / (1.0 + u * u) + std::atan(u));
}

TEST(Stats, PairedTestsMatchTheClosedFormAndHolm) {
  const auto tests = spir::study::pairedTests(kHandData);
  ASSERT_EQ(tests.size(), 3u);
  // Differences by hand: A-B (-2,-2,-3,-2): mean -2.25, sd 0.5, t = -9.
  EXPECT_NEAR(tests[0].mean_difference, -2.25, 1e-12);
  EXPECT_NEAR(tests[0].t, -9.0, 1e-9);
  EXPECT_EQ(tests[0].df, 3);
  EXPECT_NEAR(tests[0].t, -9.0, 1e-9);
  EXPECT_NEAR(tests[1].t, -4.5 / (std::sqrt(1.0 / 3.0) / 2.0), 1e-9);
  for (const auto& t : tests) EXPECT_NEAR(t.p, studentP3(t.t), 1e-10) << t.a << "-" << t.b;
  // Holm by hand on those p values.
  std::vector<double> p{tests[0].p, tests[1].p, tests[2].p};
  const auto h = spir::study::holmAdjust(p);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(tests[i].p_holm, h[i]);
}

// The studentized range against what is known of it without spir's
// integral: with k = 2 it is sqrt(2) |t|; printed tables of q(0.05) and
// q(0.01) (3 decimals); and values integrated by mpmath at 25 digits
// (tests/study/tukey_reference.py, the same double integral), which R's
// ptukey misses by up to 1e-4 relative.
TEST(Stats, TheStudentizedRangeMatchesClosedFormsTablesAndAPreciseIntegral) {
  using spir::study::studentizedRangeQuantile;
  using spir::study::studentizedRangeUpperTail;
  for (const double df : {1.0, 3.0, 17.0, 400.0}) {
    for (const double q : {0.3, 2.0, 5.0, 11.0}) {
      const double t = 2.0 * boost::math::cdf(boost::math::complement(boost::math::students_t(df),
                                                                      q / std::sqrt(2.0)));
      EXPECT_NEAR(studentizedRangeUpperTail(q, 2, df), t, 1e-12 * t) << q << " " << df;
    }
  }
  const struct {
    int k;
    double df, q05, q01;
  } table[] = {
      {3, 10, 3.877, 5.270}, {4, 20, 3.958, 5.018}, {5, 60, 3.977, 4.818}, {10, 120, 4.560, 5.299}};
  for (const auto& row : table) {
    EXPECT_NEAR(studentizedRangeQuantile(0.05, row.k, row.df), row.q05, 5e-4) << row.k;
    EXPECT_NEAR(studentizedRangeQuantile(0.01, row.k, row.df), row.q01, 5e-4) << row.k;
  }
  const struct {
    double q;
    int k;
    double df, p;
  } precise[] = {{8.0, 4, 21, 7.1527960948472501e-5},
                 {20.0, 4, 21, 1.9342922041641845e-11},
                 {12.0, 10, 3, 0.025807847059401637},
                 {12.519015927721485, 4, 57, 1.6118635094119571e-11}};
  for (const auto& c : precise) {
    EXPECT_NEAR(studentizedRangeUpperTail(c.q, c.k, c.df), c.p, 1e-12 * c.p) << c.q;
  }
  const double q = studentizedRangeQuantile(0.05, 4, 21);
  EXPECT_NEAR(studentizedRangeUpperTail(q, 4, 21), 0.05, 1e-13);
  EXPECT_EQ(studentizedRangeUpperTail(0.0, 4, 21), 1.0);
  EXPECT_EQ(studentizedRangeUpperTail(std::numeric_limits<double>::infinity(), 4, 21), 0.0);
  EXPECT_THROW(studentizedRangeUpperTail(1.0, 1, 21), std::invalid_argument);
  EXPECT_THROW(studentizedRangeUpperTail(1.0, 4, 0.5), std::invalid_argument);
  EXPECT_THROW(studentizedRangeUpperTail(std::nan(""), 4, 21), std::invalid_argument);
}

// Tukey's HSD on the pooled error: the critical difference is q(0.05) times
// sqrt(MS / n), a pair at exactly the HSD has p 0.05, and with two means it
// is Fisher's LSD; past kMaxTukeyConditions nothing is computed.
TEST(Stats, TukeysHsdUsesThePooledErrorAndTheRange) {
  const std::vector<double> means{1.0, 1.5, 3.0, 3.2};
  const auto hsd = spir::study::tukeyHsd(means, 0.8, 21.0, 8);
  const double se = std::sqrt(0.8 / 8);
  EXPECT_NEAR(hsd.hsd_05, spir::study::studentizedRangeQuantile(0.05, 4, 21.0) * se, 1e-12);
  ASSERT_EQ(hsd.p.size(), 6u);
  EXPECT_NEAR(hsd.p[0], spir::study::studentizedRangeUpperTail(0.5 / se, 4, 21.0), 1e-15);
  const auto at = spir::study::tukeyHsd({0.0, hsd.hsd_05, hsd.hsd_05 / 2, 0.0}, 0.8, 21.0, 8);
  EXPECT_NEAR(at.p[0], 0.05, 1e-12);
  const auto two = spir::study::tukeyHsd({1.0, 1.5}, 0.8, 7.0, 8);
  EXPECT_NEAR(two.hsd_05, fisherLsd({1.0, 1.5}, 0.8, 7.0, 8).lsd_05, 1e-9);
  const auto none = spir::study::tukeyHsd({2.0, 2.0, 5.0}, 0.0, 4.0, 3);
  EXPECT_EQ(none.p[0], 1.0);
  EXPECT_EQ(none.p[1], 0.0);
  const auto many = spir::study::tukeyHsd(
      std::vector<double>(spir::study::kMaxTukeyConditions + 1, 1.0), 1.0, 30.0, 3);
  EXPECT_TRUE(std::isnan(many.hsd_05));
  EXPECT_TRUE(std::isnan(many.p.front()));
}

TEST(Stats, HolmStepsDownAndStaysMonotone) {
  // p sorted 0.01, 0.03, 0.04 -> 0.03, 0.06, max(0.06, 0.04) = 0.06.
  const auto h = spir::study::holmAdjust({0.01, 0.04, 0.03});
  EXPECT_NEAR(h[0], 0.03, 1e-15);
  EXPECT_NEAR(h[1], 0.06, 1e-15);
  EXPECT_NEAR(h[2], 0.06, 1e-15);
  EXPECT_DOUBLE_EQ(spir::study::holmAdjust({0.6, 0.7})[1], 1.0);  // capped at 1
}

TEST(Stats, DegenerateDataIsRefusedOrFlagged) {
  EXPECT_THROW(withinSubjectsAnova(Eigen::MatrixXd::Ones(1, 3)), std::invalid_argument);
  EXPECT_THROW(withinSubjectsAnova(Eigen::MatrixXd::Ones(3, 1)), std::invalid_argument);
  Eigen::MatrixXd nan = Eigen::MatrixXd::Ones(3, 3);
  nan(1, 1) = std::nan("");
  EXPECT_THROW(withinSubjectsAnova(nan), std::invalid_argument);
  EXPECT_THROW(anovaFromSums(-1.0, 0.1, 0.1, 8, 3), std::invalid_argument);
  // No variation at all: F undefined; conditions differing without residual: F infinite.
  EXPECT_TRUE(std::isnan(withinSubjectsAnova(Eigen::MatrixXd::Ones(3, 3)).condition.f));
  const Eigen::MatrixXd additive = (Eigen::MatrixXd(2, 2) << 1, 2, 3, 4).finished();
  const auto a = withinSubjectsAnova(additive);
  EXPECT_TRUE(std::isinf(a.condition.f));
  EXPECT_EQ(a.condition.p, 0.0);
}

TEST(Stats, SummaryHasMeansAndStandardErrors) {
  const auto s = spir::study::summarise(kHandData);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_NEAR(s[0].mean, 3.5, 1e-12);
  // Condition A: 3, 4, 2, 5: sd sqrt(5/3), se sqrt(5/3) / 2.
  EXPECT_NEAR(s[0].standard_error, std::sqrt(5.0 / 3.0) / 2.0, 1e-12);
}

}  // namespace
