#pragma once
// The paper's analysis (docs/spec.md §8, §10): a within-subjects one-way ANOVA over
// subjects x conditions, Fisher's LSD with the residual mean square, and
// paired t-tests with Holm's correction. Distribution functions come from
// Boost.Math. Plain values and pure functions; thread-safe.
//
// Data are one value per subject and condition (a subject's mean over the
// trials of that condition): rows are subjects, columns conditions.

#include <Eigen/Core>

#include <string>
#include <vector>

namespace spir::study {

/// One line of an ANOVA table. `f` and `p` are NaN where the table has none.
struct AnovaRow {
  double ss = 0.0;
  double df = 0.0;
  double ms = 0.0;
  double f = 0.0;
  double p = 0.0;
};

/// A within-subjects one-way ANOVA: conditions (A), subjects (Sub) and the
/// residual, which is the subject x condition interaction (SxA).
struct WithinSubjectsAnova {
  int subjects = 0;
  int conditions = 0;
  AnovaRow condition;
  AnovaRow subject;
  AnovaRow residual;
  AnovaRow total;
  double f_critical_05 = 0.0;  ///< F(df_A, df_SxA) at the 5 % level
  double f_critical_01 = 0.0;  ///< and at 1 %
};

/// From data (rows subjects, columns conditions; at least 2 x 2, finite).
/// Throws std::invalid_argument otherwise. With no residual variance F is
/// +inf (p 0) when the conditions differ and NaN when nothing varies.
WithinSubjectsAnova withinSubjectsAnova(const Eigen::MatrixXd& data);

/// From the sums of squares alone, as a paper's table gives them.
WithinSubjectsAnova anovaFromSums(double ss_conditions, double ss_subjects, double ss_residual,
                                  int subjects, int conditions);

/// The two-sided Student t quantile t(alpha/2, df) and the upper F quantile.
double tCritical(double alpha, double df);
double fCritical(double alpha, double df1, double df2);

/// One pair of conditions in a multiple comparison.
struct PairDifference {
  int a = 0;
  int b = 0;
  double difference = 0.0;  ///< mean of a minus mean of b
  bool at_05 = false;       ///< |difference| > LSD at 5 %
  bool at_01 = false;       ///< |difference| > LSD at 1 %
};

/// Fisher's LSD: LSD = t(alpha/2, df_res) * sqrt(2 MS_res / n).
struct Lsd {
  double lsd_05 = 0.0;
  double lsd_01 = 0.0;
  std::vector<PairDifference> pairs;  ///< every pair a < b
};
Lsd fisherLsd(const std::vector<double>& means, double ms_residual, double df_residual,
              int subjects);

/// A paired t-test of two conditions over the subjects, with the p value
/// Holm-adjusted over all the pairs tested together.
struct PairedTest {
  int a = 0;
  int b = 0;
  double mean_difference = 0.0;  ///< a - b
  double t = 0.0;
  double df = 0.0;
  double p = 0.0;       ///< two-sided, unadjusted
  double p_holm = 0.0;  ///< Holm-adjusted (step-down, monotone, at most 1)
};
std::vector<PairedTest> pairedTests(const Eigen::MatrixXd& data);

/// Holm's step-down adjustment of p values (same order as given).
std::vector<double> holmAdjust(const std::vector<double>& p);

/// Column means and standard errors (sd / sqrt(n)) of data.
struct ConditionSummary {
  double mean = 0.0;
  double standard_error = 0.0;
};
std::vector<ConditionSummary> summarise(const Eigen::MatrixXd& data);

}  // namespace spir::study
