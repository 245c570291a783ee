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
#include <utility>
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

/// Tukey's HSD on the ANOVA's pooled error, like the LSD (sphericity
/// assumed): HSD = q(alpha; k, df_res) * sqrt(MS_res / n), with q the upper
/// quantile of the studentized range (studentized_range.h); a pair's
/// adjusted p is P(Q > |difference| / sqrt(MS_res / n)), as emmeans'
/// "tukey" adjustment gives it. Computed for up to kMaxTukeyConditions
/// conditions (each p is a double integral of about 10 ms); beyond, `hsd_05`
/// and every p are NaN. With MS_res = 0, a nonzero difference has p 0.
inline constexpr int kMaxTukeyConditions = 16;
struct TukeyHsd {
  double hsd_05 = 0.0;
  std::vector<double> p;  ///< per pair, in the order of Lsd::pairs (a < b)
};
TukeyHsd tukeyHsd(const std::vector<double>& means, double ms_residual, double df_residual,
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

/// Sphericity of a within-subjects factor (more than two levels; with two,
/// sphericity holds and W = epsilon = 1): Mauchly's test on the covariance of
/// orthonormal contrasts, with the chi-square approximation and its
/// second-order term as R's mauchly.test and car (and so afex) compute it; Greenhouse-Geisser's
/// and Huynh-Feldt's (with Lecoutre's correction) epsilon; and the condition
/// F's p with both degrees of freedom scaled by each epsilon (HF's taken at
/// most 1).
struct Sphericity {
  double mauchly_w = 1.0;
  double mauchly_p = 1.0;  ///< NaN when the contrasts' covariance is singular
  double gg_epsilon = 1.0;
  double hf_epsilon = 1.0;  ///< may exceed 1, as car reports it
  double gg_p = 0.0;
  double hf_p = 0.0;
};
/// From data (rows subjects, columns conditions; at least 2 x 2, finite)
/// and its ANOVA. With fewer subjects than conditions the contrasts'
/// covariance is singular: every figure is NaN then, as car reports none.
Sphericity sphericity(const Eigen::MatrixXd& data, const WithinSubjectsAnova& anova);

/// Effect sizes of the condition: partial eta squared SS_A / (SS_A + SS_SxA)
/// with its 90 % and 95 % confidence intervals from the noncentral F (the
/// noncentrality's bounds lambda turned into eta^2 = lambda / (lambda + df_A
/// + df_SxA + 1)), and generalized eta squared SS_A / (SS_A + SS_sub +
/// SS_SxA) (Olejnik and Algina; afex's "ges" for one within factor).
///
/// Generalized eta squared's interval maps the partial one's bounds p
/// through ges = p / (p + (1 - p)(1 + SS_sub / SS_SxA)), holding the
/// subjects' share at its observed value: it carries the noncentral F's
/// uncertainty about the effect, not the sampling error of the subjects'
/// spread, and is narrower than an interval that carried both.
struct EffectSize {
  double partial_eta2 = 0.0;
  double partial_eta2_low_95 = 0.0;
  double partial_eta2_high_95 = 0.0;
  double generalized_eta2 = 0.0;
  double generalized_eta2_low_95 = 0.0;
  double generalized_eta2_high_95 = 0.0;
};
EffectSize effectSize(const WithinSubjectsAnova& anova);

/// The bounds of the noncentrality lambda for which an observed F is at the
/// (1 - confidence) / 2 and (1 + confidence) / 2 quantiles of the noncentral
/// F(df1, df2, lambda); a bound is 0 where even lambda = 0 leaves F inside.
/// Both are NaN for an F with F * df1 beyond 2.5e6 (the noncentral F is not
/// summed that far out; the interval lies within 1e-6 of eta^2 = 1 there).
std::pair<double, double> noncentralityInterval(double f, double df1, double df2,
                                                double confidence);

/// Power of the condition's F test at level `alpha` with `subjects`
/// subjects and `conditions` conditions, for an effect of a given partial
/// eta squared, assuming sphericity: f^2 = eta^2 / (1 - eta^2) read as
/// lambda / (df_A + df_SxA + 1), the convention of effectSize's interval,
/// so lambda = f^2 (subjects (conditions - 1) + 1); the power is
/// P(F'(df_A, df_SxA, lambda) > F_crit(alpha)).
double anovaPower(double partial_eta2, int subjects, int conditions, double alpha);

/// The fewest subjects, from 2 up to kMaxPlannedSubjects, whose power
/// reaches `power`; 0 when none does (or the effect is 0 or not a number).
/// A pilot's partial eta squared is biased upwards: a planning figure, no
/// more.
inline constexpr int kMaxPlannedSubjects = 10000;
int subjectsForPower(double partial_eta2, int conditions, double alpha, double power);

/// Within-subject confidence intervals (Cousineau's normalisation with
/// Morey's correction): each subject's values moved to the grand mean, the
/// normalised standard error times sqrt(k / (k - 1)), times t(0.975, n - 1).
/// The half width per condition, for error bars that suit a repeated-measures
/// design (between-subject errors hide the within-subject effect).
std::vector<double> withinSubjectHalfWidths95(const Eigen::MatrixXd& data);

/// Friedman's rank test of the conditions (for ordinal answers, such as
/// one SUS item): each subject's values ranked across the conditions (ties
/// share the mean rank), chi^2 = 12 sum_j (R_j - n (k + 1) / 2)^2 divided by
/// n k (k + 1) - sum(t^3 - t) / (k - 1) over every row's tie groups t, as R's
/// friedman.test computes it, with p from chi^2(k - 1). Everything tied in
/// every row: chi^2 and p NaN.
struct FriedmanTest {
  double chi2 = 0.0;
  double df = 0.0;
  double p = 0.0;
};
FriedmanTest friedmanTest(const Eigen::MatrixXd& data);

/// Column means and standard errors (sd / sqrt(n)) of data.
struct ConditionSummary {
  double mean = 0.0;
  double standard_error = 0.0;
};
std::vector<ConditionSummary> summarise(const Eigen::MatrixXd& data);

}  // namespace spir::study
