#include "study/stats.h"

#include <boost/math/distributions/fisher_f.hpp>
#include <boost/math/distributions/students_t.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace spir::study {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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
