#include "study/stats.h"
#include "study/studentized_range.h"

#include <Eigen/LU>

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/non_central_f.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <boost/math/tools/roots.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace spir::study {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMaxNoncentrality = 1e7;

// p of F under F(df1, df2), upper tail; F = inf gives 0.
double fUpperTail(double f, double df1, double df2) {
  if (std::isnan(f)) return kNaN;
  if (std::isinf(f)) return 0.0;
  return boost::math::cdf(boost::math::complement(boost::math::fisher_f(df1, df2), f));
}

double ratio(double ms_effect, double ms_residual) {
  if (ms_residual > 0.0) return ms_effect / ms_residual;
  return ms_effect > 0.0 ? std::numeric_limits<double>::infinity() : kNaN;
}

void checkShape(int subjects, int conditions) {
  if (subjects < 2 || conditions < 2) {
    throw std::invalid_argument(
        "a within-subjects ANOVA needs at least 2 subjects and 2 "
        "conditions, got " +
        std::to_string(subjects) + " x " + std::to_string(conditions));
  }
}

}  // namespace

double tCritical(double alpha, double df) {
  return boost::math::quantile(boost::math::complement(boost::math::students_t(df), alpha / 2.0));
}

double fCritical(double alpha, double df1, double df2) {
  return boost::math::quantile(boost::math::complement(boost::math::fisher_f(df1, df2), alpha));
}

WithinSubjectsAnova anovaFromSums(double ss_conditions, double ss_subjects, double ss_residual,
                                  int subjects, int conditions) {
  checkShape(subjects, conditions);
  for (double ss : {ss_conditions, ss_subjects, ss_residual}) {
    if (!std::isfinite(ss) || ss < 0.0) {
      throw std::invalid_argument("sums of squares must be finite and >= 0");
    }
  }
  WithinSubjectsAnova a;
  a.subjects = subjects;
  a.conditions = conditions;
  const auto row = [](double ss, double df) { return AnovaRow{ss, df, ss / df, kNaN, kNaN}; };
  a.condition = row(ss_conditions, conditions - 1);
  a.subject = row(ss_subjects, subjects - 1);
  a.residual = row(ss_residual, double(conditions - 1) * (subjects - 1));
  a.total = {ss_conditions + ss_subjects + ss_residual, double(subjects) * conditions - 1, kNaN,
             kNaN, kNaN};
  a.condition.f = ratio(a.condition.ms, a.residual.ms);
  a.condition.p = fUpperTail(a.condition.f, a.condition.df, a.residual.df);
  a.f_critical_05 = fCritical(0.05, a.condition.df, a.residual.df);
  a.f_critical_01 = fCritical(0.01, a.condition.df, a.residual.df);
  return a;
}

namespace {

// The mean of `values`, corrected by a second pass over what the first left
// (the mean of the deviations, which rounding makes nonzero): accurate to a
// few ulps of the spread, not of the values' size.
template <typename Values>
double accurateMean(const Values& values) {
  const double first = values.mean();
  return first + (values.array() - first).mean();
}

}  // namespace

// Every sum of squares from centred data, never one by difference: each row
// (subject) is centred on its own mean first, so a spread between subjects
// of 1e12 times the residual costs the residual no digits. With the rows
// centred, the column (condition) means are the condition effects and the
// double-centred data are the residuals.
WithinSubjectsAnova withinSubjectsAnova(const Eigen::MatrixXd& data) {
  const int n = static_cast<int>(data.rows());
  const int k = static_cast<int>(data.cols());
  checkShape(n, k);
  if (!data.allFinite()) throw std::invalid_argument("ANOVA data must be finite");
  Eigen::VectorXd subject_means(n);
  Eigen::MatrixXd centred(n, k);
  for (int i = 0; i < n; ++i) {
    subject_means(i) = accurateMean(data.row(i));
    centred.row(i) = data.row(i).array() - subject_means(i);
    centred.row(i).array() -= centred.row(i).mean();  // what rounding left in the row
  }
  const Eigen::RowVectorXd effects = centred.colwise().mean();
  const double effect_mean = effects.mean();  // zero but for rounding
  const double ss_conditions = n * (effects.array() - effect_mean).square().sum();
  const double grand = accurateMean(subject_means);
  const double ss_subjects = k * (subject_means.array() - grand).square().sum();
  const Eigen::RowVectorXd column_effects = effects.array() - effect_mean;
  const double ss_residual = (centred.rowwise() - column_effects).array().square().sum();
  return anovaFromSums(ss_conditions, ss_subjects, ss_residual, n, k);
}

Lsd fisherLsd(const std::vector<double>& means, double ms_residual, double df_residual,
              int subjects) {
  if (subjects < 1 || df_residual <= 0.0 || !(ms_residual >= 0.0)) {
    throw std::invalid_argument("LSD needs subjects >= 1, df > 0 and MS >= 0");
  }
  Lsd lsd;
  const double se = std::sqrt(2.0 * ms_residual / subjects);
  lsd.lsd_05 = tCritical(0.05, df_residual) * se;
  lsd.lsd_01 = tCritical(0.01, df_residual) * se;
  for (int a = 0; a < static_cast<int>(means.size()); ++a) {
    for (int b = a + 1; b < static_cast<int>(means.size()); ++b) {
      const double d = means[a] - means[b];
      lsd.pairs.push_back({a, b, d, std::abs(d) > lsd.lsd_05, std::abs(d) > lsd.lsd_01});
    }
  }
  return lsd;
}

TukeyHsd tukeyHsd(const std::vector<double>& means, double ms_residual, double df_residual,
                  int subjects) {
  if (subjects < 1 || df_residual < 1.0 || !(ms_residual >= 0.0) || means.size() < 2) {
    throw std::invalid_argument("Tukey's HSD needs 2 means, subjects >= 1, df >= 1 and MS >= 0");
  }
  const int k = static_cast<int>(means.size());
  TukeyHsd hsd;
  const std::size_t pairs = means.size() * (means.size() - 1) / 2;
  if (k > kMaxTukeyConditions) {
    hsd.hsd_05 = kNaN;
    hsd.p.assign(pairs, kNaN);
    return hsd;
  }
  const double se = std::sqrt(ms_residual / subjects);
  hsd.hsd_05 = studentizedRangeQuantile(0.05, k, df_residual) * se;
  for (int a = 0; a < k; ++a) {
    for (int b = a + 1; b < k; ++b) {
      const double d = std::abs(means[a] - means[b]);
      const double q = se > 0.0 ? d / se : d > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
      hsd.p.push_back(studentizedRangeUpperTail(q, k, df_residual));
    }
  }
  return hsd;
}

std::vector<double> holmAdjust(const std::vector<double>& p) {
  const std::size_t m = p.size();
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
  std::vector<double> adjusted(m);
  double running = 0.0;  // step-down: an adjusted p never falls below the one before
  for (std::size_t rank = 0; rank < m; ++rank) {
    const double value = std::min(1.0, double(m - rank) * p[order[rank]]);
    running = std::max(running, value);
    adjusted[order[rank]] = running;
  }
  return adjusted;
}

std::vector<PairedTest> pairedTests(const Eigen::MatrixXd& data) {
  const int n = static_cast<int>(data.rows());
  const int k = static_cast<int>(data.cols());
  checkShape(n, k);
  if (!data.allFinite()) throw std::invalid_argument("paired-test data must be finite");
  std::vector<PairedTest> tests;
  for (int a = 0; a < k; ++a) {
    for (int b = a + 1; b < k; ++b) {
      const Eigen::VectorXd d = data.col(a) - data.col(b);
      const double mean = d.mean();
      const double sd = std::sqrt((d.array() - mean).square().sum() / (n - 1));
      PairedTest t{a, b, mean, 0.0, double(n - 1), 0.0, 0.0};
      if (sd > 0.0) {
        t.t = mean / (sd / std::sqrt(double(n)));
        t.p = 2.0 * boost::math::cdf(
                        boost::math::complement(boost::math::students_t(t.df), std::abs(t.t)));
      } else {
        t.t = mean == 0.0 ? kNaN : std::copysign(std::numeric_limits<double>::infinity(), mean);
        t.p = mean == 0.0 ? 1.0 : 0.0;
      }
      tests.push_back(t);
    }
  }
  std::vector<double> p;
  for (const PairedTest& t : tests) p.push_back(t.p);
  const std::vector<double> adjusted = holmAdjust(p);
  for (std::size_t i = 0; i < tests.size(); ++i) tests[i].p_holm = adjusted[i];
  return tests;
}

namespace {

// k x (k - 1) orthonormal contrasts (normalised Helmert): each column sums
// to 0, the columns are orthogonal and of unit length.
Eigen::MatrixXd orthonormalContrasts(int k) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(k, k - 1);
  for (int j = 0; j < k - 1; ++j) {
    for (int i = 0; i <= j; ++i) c(i, j) = 1.0;
    c(j + 1, j) = -(j + 1.0);
    c.col(j).normalize();
  }
  return c;
}

double chiSquaredUpperTail(double x, double df) {
  if (!(x >= 0.0)) return kNaN;
  return boost::math::cdf(boost::math::complement(boost::math::chi_squared(df), x));
}

}  // namespace

Sphericity sphericity(const Eigen::MatrixXd& data, const WithinSubjectsAnova& anova) {
  const int n = static_cast<int>(data.rows());
  const int k = static_cast<int>(data.cols());
  checkShape(n, k);
  Sphericity s;
  s.gg_p = s.hf_p = anova.condition.p;
  if (k == 2) return s;  // one contrast: sphericity holds
  if (n - 1 < k - 1) {   // the contrasts' covariance is singular: no test, no epsilon
    s.mauchly_w = s.mauchly_p = s.gg_epsilon = s.hf_epsilon = s.gg_p = s.hf_p = kNaN;
    return s;
  }
  const double p = k - 1.0;
  const double df = n - 1.0;  // the contrasts' error degrees of freedom
  const Eigen::MatrixXd z = data * orthonormalContrasts(k);
  const Eigen::MatrixXd centred = z.rowwise() - z.colwise().mean();
  const Eigen::MatrixXd cov = centred.transpose() * centred / df;
  const double trace = cov.trace();
  s.gg_epsilon = trace * trace / (p * (cov * cov).trace());
  s.hf_epsilon = ((df + 1.0) * p * s.gg_epsilon - 2.0) / (p * (df - p * s.gg_epsilon));
  const auto correctedP = [&](double epsilon) {
    const double e = std::min(1.0, epsilon);
    return fUpperTail(anova.condition.f, e * anova.condition.df, e * anova.residual.df);
  };
  s.gg_p = correctedP(s.gg_epsilon);
  s.hf_p = correctedP(s.hf_epsilon);
  const double determinant = cov.determinant();
  if (!(determinant > 0.0)) {
    s.mauchly_w = 0.0;
    s.mauchly_p = kNaN;
    return s;
  }
  const double log_w = std::log(determinant) - p * std::log(trace / p);
  const double rho = 1.0 - (2.0 * p * p + p + 2.0) / (6.0 * p * df);
  // The second-order term as R's mauchly.test and car write it, whose "3 p"
  // counts the levels (k), not the contrasts (p = k - 1); kept so that the
  // p values agree with theirs.
  const double w2 = (p + 2.0) * (p - 1.0) * (p - 2.0) *
                    (2.0 * p * p * p + 6.0 * p * p + 3.0 * k + 2.0) /
                    (288.0 * (df * p * rho) * (df * p * rho));
  const double z_statistic = -df * rho * log_w;
  const double f = p * (p + 1.0) / 2.0 - 1.0;
  const double pr1 = chiSquaredUpperTail(z_statistic, f);
  const double pr2 = chiSquaredUpperTail(z_statistic, f + 4.0);
  s.mauchly_w = std::exp(log_w);
  s.mauchly_p = pr1 + w2 * (pr2 - pr1);
  return s;
}

std::pair<double, double> noncentralityInterval(double f, double df1, double df2,
                                                double confidence) {
  // Beyond this the noncentral F's series (Boost's and R's alike) cannot be
  // summed: an F of 1e12 wants a lambda near 1e12.
  if (!(f >= 0.0) || !std::isfinite(f) || f * df1 > kMaxNoncentrality / 4.0) return {kNaN, kNaN};
  // P(F' <= f) falls as lambda grows: find the lambda where it equals each
  // tail's share.
  const auto lambdaFor = [&](double cdf_target) {
    const auto cdfAt = [&](double lambda) {
      if (lambda <= 0.0) return boost::math::cdf(boost::math::fisher_f(df1, df2), f);
      return boost::math::cdf(boost::math::non_central_f(df1, df2, lambda), f);
    };
    if (cdfAt(0.0) <= cdf_target) return 0.0;
    double high = std::max(1.0, f * df1);
    while (cdfAt(high) > cdf_target) high *= 2.0;
    boost::math::tools::eps_tolerance<double> tolerance(50);
    std::uintmax_t iterations = 200;
    const auto [low_end, high_end] =
        boost::math::tools::toms748_solve([&](double lambda) { return cdfAt(lambda) - cdf_target; },
                                          0.0, high, tolerance, iterations);
    return 0.5 * (low_end + high_end);
  };
  const double tail = (1.0 - confidence) / 2.0;
  return {lambdaFor(1.0 - tail), lambdaFor(tail)};
}

EffectSize effectSize(const WithinSubjectsAnova& a) {
  EffectSize e;
  const double effect_and_error = a.condition.ss + a.residual.ss;
  e.partial_eta2 = effect_and_error > 0.0 ? a.condition.ss / effect_and_error : kNaN;
  const double all = a.condition.ss + a.subject.ss + a.residual.ss;
  e.generalized_eta2 = all > 0.0 ? a.condition.ss / all : kNaN;
  const auto [low, high] =
      noncentralityInterval(a.condition.f, a.condition.df, a.residual.df, 0.95);
  const double n = a.condition.df + a.residual.df + 1.0;
  e.partial_eta2_low_95 = low / (low + n);
  e.partial_eta2_high_95 = high / (high + n);
  // The subjects' spread per unit of residual, held at its observed value.
  const double subjects_share = a.residual.ss > 0.0 ? a.subject.ss / a.residual.ss : kNaN;
  const auto generalized = [&](double partial) {
    return partial / (partial + (1.0 - partial) * (1.0 + subjects_share));
  };
  e.generalized_eta2_low_95 = generalized(e.partial_eta2_low_95);
  e.generalized_eta2_high_95 = generalized(e.partial_eta2_high_95);
  return e;
}

double anovaPower(double partial_eta2, int subjects, int conditions, double alpha) {
  checkShape(subjects, conditions);
  if (!(partial_eta2 >= 0.0 && partial_eta2 < 1.0)) return kNaN;
  const double df1 = conditions - 1.0;
  const double df2 = (subjects - 1.0) * df1;
  const double lambda = partial_eta2 / (1.0 - partial_eta2) * (df1 + df2 + 1.0);
  const double critical = fCritical(alpha, df1, df2);
  if (lambda <= 0.0) return alpha;
  if (lambda > kMaxNoncentrality) return 1.0;
  return boost::math::cdf(
      boost::math::complement(boost::math::non_central_f(df1, df2, lambda), critical));
}

int subjectsForPower(double partial_eta2, int conditions, double alpha, double power) {
  if (!(partial_eta2 > 0.0 && partial_eta2 < 1.0)) return 0;
  // Power grows with the subjects: bisect between 2 and the bound.
  if (anovaPower(partial_eta2, kMaxPlannedSubjects, conditions, alpha) < power) return 0;
  int low = 2, high = kMaxPlannedSubjects;
  if (anovaPower(partial_eta2, low, conditions, alpha) >= power) return low;
  while (high - low > 1) {
    const int mid = low + (high - low) / 2;
    (anovaPower(partial_eta2, mid, conditions, alpha) >= power ? high : low) = mid;
  }
  return high;
}

std::vector<double> withinSubjectHalfWidths95(const Eigen::MatrixXd& data) {
  const int n = static_cast<int>(data.rows());
  const int k = static_cast<int>(data.cols());
  checkShape(n, k);
  // Each subject moved to the grand mean: what is left varies within subjects.
  const Eigen::VectorXd subject_means = data.rowwise().mean();
  const Eigen::MatrixXd normalised = data.colwise() - subject_means;
  const double t = tCritical(0.05, n - 1.0);
  const double morey = std::sqrt(k / (k - 1.0));
  std::vector<double> half;
  for (int c = 0; c < k; ++c) {
    const Eigen::VectorXd column = normalised.col(c);
    const double mean = column.mean();
    const double sd = std::sqrt((column.array() - mean).square().sum() / (n - 1.0));
    half.push_back(t * morey * sd / std::sqrt(double(n)));
  }
  return half;
}

FriedmanTest friedmanTest(const Eigen::MatrixXd& data) {
  const int n = static_cast<int>(data.rows());
  const int k = static_cast<int>(data.cols());
  checkShape(n, k);
  if (!data.allFinite()) throw std::invalid_argument("Friedman data must be finite");
  Eigen::VectorXd rank_sums = Eigen::VectorXd::Zero(k);
  double ties = 0.0;  // sum of t^3 - t over every row's tie groups
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      int below = 0, equal = 0;
      for (int other = 0; other < k; ++other) {
        below += data(i, other) < data(i, j);
        equal += data(i, other) == data(i, j);
      }
      rank_sums(j) += below + (equal + 1) / 2.0;
      ties += double(equal) * equal - 1.0;  // each of a group of t adds (t^3 - t) / t
    }
  }
  FriedmanTest f;
  f.df = k - 1.0;
  const double expected = n * (k + 1) / 2.0;
  const double denominator = double(n) * k * (k + 1) - ties / (k - 1.0);
  if (!(denominator > 0.0)) {
    f.chi2 = f.p = kNaN;
    return f;
  }
  f.chi2 = 12.0 * (rank_sums.array() - expected).square().sum() / denominator;
  f.p = chiSquaredUpperTail(f.chi2, f.df);
  return f;
}

std::vector<ConditionSummary> summarise(const Eigen::MatrixXd& data) {
  std::vector<ConditionSummary> out;
  const double n = static_cast<double>(data.rows());
  for (Eigen::Index c = 0; c < data.cols(); ++c) {
    const double mean = data.col(c).mean();
    const double var = n > 1 ? (data.col(c).array() - mean).square().sum() / (n - 1) : 0.0;
    out.push_back({mean, std::sqrt(var / n)});
  }
  return out;
}

}  // namespace spir::study
