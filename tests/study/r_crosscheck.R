# The study's statistics checked by an implementation that is not spir's:
# R with afex (the ANOVA, car's sphericity test and corrections, eta^2),
# emmeans (the pairwise comparisons with the ANOVA's pooled error, which is
# Fisher's LSD), t.test and p.adjust (paired t-tests with Holm), and pf with
# a noncentrality for the eta^2 interval; Tukey's HSD from emmeans and from
# the studentized range integrated by R's own quadrature (integrate).
#
#   Rscript r_crosscheck.R TRIALS_CSV STATS_JSON
#
# Reads the trials spir_stats read and the stats.json it wrote; exits 1,
# naming each figure, when any differs by more than 1e-8 relative.
suppressMessages({
  library(afex)
  library(emmeans)
  library(jsonlite)
})
args <- commandArgs(trailingOnly = TRUE)
trials <- read.csv(args[1], stringsAsFactors = FALSE)
stats <- fromJSON(args[2], simplifyVector = FALSE)
tolerance <- 1e-8
failures <- 0
checked <- 0

# Relative agreement; `absolute` for figures whose R reference is itself
# only that good in absolute terms.
agree <- function(what, spir, r, absolute = FALSE) {
  checked <<- checked + 1
  spir <- if (is.null(spir)) NA else as.numeric(spir)
  bound <- if (absolute) tolerance else tolerance * abs(r)
  ok <- if (is.na(r)) is.na(spir) else
    !is.na(spir) && (abs(spir - r) <= bound || (abs(r) < 1e-12 && abs(spir) < 1e-12))
  if (!ok) {
    failures <<- failures + 1
    cat(sprintf("DIFFERS %s: spir %.17g, R %.17g\n", what, spir, r))
  }
}

# Noncentrality bounds of F(df1, df2) at the 2.5 % and 97.5 % points.
lambda_for <- function(f, df1, df2, target) {
  g <- function(l) pf(f, df1, df2, ncp = l) - target
  if (g(0) <= 0) return(0)
  high <- max(1, f * df1)
  while (g(high) > 0) high <- high * 2
  uniroot(g, c(0, high), tol = 1e-15)$root
}

# P(Q > q) of the studentized range, integrated from its definition by R's
# integrate (QUADPACK), each piece to 1e-13 relative with no absolute
# tolerance (the default abs.tol let tails of 1e-11 go 1e-8 wrong). R's
# ptukey, which emmeans uses, is less exact: at q = 12, k = 10, df = 3 it gives
# 0.0258059 where this integral, spir and mpmath at 25 digits give 0.02580785,
# and its upper tail is 1 - the lower, wrong by up to 1e-11 absolute. spir's
# p values are held to this integral at 1e-8, to emmeans at 1e-4 relative or
# 5e-11 absolute.
range_upper <- function(w, k) {
  g <- function(z) {
    a <- pnorm(z)
    b <- pnorm(z - w)
    c <- ifelse(z - w > 0, pnorm(z - w, lower.tail = FALSE) - pnorm(z, lower.tail = FALSE), a - b)
    s <- 0  # a^(k-1) - c^(k-1) as b * sum a^j c^(k-2-j), without cancellation
    for (j in 0:(k - 2)) s <- s + a^j * c^(k - 2 - j)
    k * dnorm(z) * b * s
  }
  cuts <- c(-Inf, min(-9, w / 2 - 7), w / 2 - 2, w / 2, w / 2 + 2, max(9, w / 2 + 7), Inf)
  total <- 0
  for (i in seq_len(length(cuts) - 1)) {
    total <- total + integrate(g, cuts[i], cuts[i + 1], rel.tol = 1e-13, abs.tol = 0,
                               subdivisions = 1000)$value
  }
  total
}
tukey_upper <- function(q, k, df) {
  if (!is.finite(q)) return(0)
  h <- function(s) {
    sapply(s, function(x) {
      density <- dchisq(df * x * x, df) * 2 * df * x
      if (!is.finite(x) || density == 0 || q * x > 60) 0 else density * range_upper(q * x, k)
    })
  }
  peak <- sqrt(max(0, df - 1) / (df + q * q / 2))
  width <- 1 / sqrt(df + q * q / 2)
  cuts <- unique(c(0, max(0, peak - 20 * width), peak, peak + 20 * width, Inf))
  total <- 0
  for (i in seq_len(length(cuts) - 1)) {
    total <- total + integrate(h, cuts[i], cuts[i + 1], rel.tol = 1e-12, abs.tol = 0,
                               subdivisions = 1000)$value
  }
  total
}

measured <- trials[trials$practice == 0 & trials$completed == 1, ]
# One measure's figures (m, from stats.json) against R's on the data d
# (id, cond, y: one row per trial or answer).
check_measure <- function(name, m, d) {
  # A subject without every condition is left out, as spir leaves it out.
  complete <- names(which(tapply(d$cond, d$id, function(x) length(unique(x))) ==
                          nlevels(droplevels(d$cond))))
  d <- droplevels(d[d$id %in% complete, ])
  a <- suppressWarnings(suppressMessages(aov_ez("id", "y", d, within = "cond",
                                                fun_aggregate = mean, include_aov = TRUE,
                                                anova_table = list(correction = "none",
                                                                   es = c("pes", "ges")))))
  s <- suppressWarnings(summary(a$Anova, multivariate = FALSE))
  u <- s$univariate.tests
  where <- function(what) paste0(name, ": ", what)
  agree(where("SS conditions"), m$anova$conditions$ss, u["cond", "Sum Sq"])
  agree(where("SS subjects"), m$anova$subjects$ss, u["(Intercept)", "Error SS"])
  agree(where("SS residual"), m$anova$residual$ss, u["cond", "Error SS"])
  agree(where("F"), m$anova$conditions$f, u["cond", "F value"])
  agree(where("p"), m$anova$conditions$p, u["cond", "Pr(>F)"])
  agree(where("partial eta2"), m$effect_size$partial_eta2, a$anova_table["cond", "pes"])
  agree(where("generalized eta2"), m$effect_size$generalized_eta2, a$anova_table["cond", "ges"])
  f <- u["cond", "F value"]
  df1 <- u["cond", "num Df"]
  df2 <- u["cond", "den Df"]
  n_all <- df1 + df2 + 1
  if (f * df1 <= 2.5e6) {
    low <- lambda_for(f, df1, df2, 0.975)
    high <- lambda_for(f, df1, df2, 0.025)
  } else {
    low <- high <- NA  # spir gives no interval so far out (stats.h)
  }
  # R's noncentral F (pnbeta) sums its series to 1e-9, so near lambda = 0
  # the bounds it gives are good to about 1e-8 absolute, not relative.
  agree(where("partial eta2 95 % low"), m$effect_size$partial_eta2_ci95[[1]], low / (low + n_all),
        absolute = TRUE)
  agree(where("partial eta2 95 % high"), m$effect_size$partial_eta2_ci95[[2]],
        high / (high + n_all), absolute = TRUE)
  # Generalized eta^2's interval: the partial bounds with the subjects' share
  # of the error held at its observed value (stats.h).
  share <- u["(Intercept)", "Error SS"] / u["cond", "Error SS"]
  ges_of <- function(p) p / (p + (1 - p) * (1 + share))
  agree(where("generalized eta2 95 % low"), m$effect_size$generalized_eta2_ci95[[1]],
        ges_of(low / (low + n_all)), absolute = TRUE)
  agree(where("generalized eta2 95 % high"), m$effect_size$generalized_eta2_ci95[[2]],
        ges_of(high / (high + n_all)), absolute = TRUE)
  car_tested <- "cond" %in% rownames(s$sphericity.tests)
  if (nlevels(d$cond) > 2 && nlevels(d$id) - 1 >= nlevels(d$cond) - 1 && !car_tested) {
    # car declines when its rank check finds the error matrix near singular
    # (a residual a thousandth of the effects did): nothing to compare.
    cat(sprintf("%s: car gives no sphericity test (near-singular error matrix); not compared\n",
                name))
  } else if (nlevels(d$cond) > 2 && nlevels(d$id) - 1 >= nlevels(d$cond) - 1) {
    agree(where("Mauchly W"), m$sphericity$mauchly_w, s$sphericity.tests["cond", "Test statistic"])
    agree(where("Mauchly p"), m$sphericity$mauchly_p, s$sphericity.tests["cond", "p-value"])
    agree(where("GG epsilon"), m$sphericity$gg_epsilon, s$pval.adjustments["cond", "GG eps"])
    agree(where("GG p"), m$sphericity$gg_p, s$pval.adjustments["cond", "Pr(>F[GG])"])
    agree(where("HF epsilon"), m$sphericity$hf_epsilon, s$pval.adjustments["cond", "HF eps"])
    agree(where("HF p"), m$sphericity$hf_p, s$pval.adjustments["cond", "Pr(>F[HF])"])
  } else if (nlevels(d$cond) > 2) {
    # Fewer subjects than contrasts: the contrasts' covariance is singular,
    # and neither car nor spir gives a sphericity test or an epsilon.
    agree(where("GG epsilon (none)"), m$sphericity$gg_epsilon, NA)
    agree(where("Mauchly W (none)"), m$sphericity$mauchly_w, NA)
  }
  # The subjects for 80 % and 90 % power, by R's pf with a noncentrality.
  power <- function(e, n, k) {
    df1 <- k - 1
    df2 <- (n - 1) * df1
    1 - pf(qf(0.95, df1, df2), df1, df2, ncp = e / (1 - e) * (df1 + df2 + 1))
  }
  pes <- a$anova_table["cond", "pes"]
  for (target in c(80, 90)) {
    n <- 2
    while (n <= 10000 && power(pes, n, nlevels(d$cond)) < target / 100) n <- n + 1
    agree(where(paste0("subjects for ", target, " % power")),
          m$power[[paste0("subjects_for_", target)]], if (n > 10000) 0 else n)
  }
  # The cells spir analysed: subject means per condition, in spir's order.
  wide <- tapply(d$y, list(d$id, d$cond), mean)
  wide <- wide[unlist(m$subjects), unlist(m$conditions), drop = FALSE]
  normalised <- wide - rowMeans(wide) + mean(wide)
  n <- nrow(wide)
  k <- ncol(wide)
  half <- qt(0.975, n - 1) * sqrt(k / (k - 1)) * apply(normalised, 2, sd) / sqrt(n)
  for (j in seq_len(k)) {
    agree(where(paste("within-subject CI half width", colnames(wide)[j])),
          m$summary[[j]]$within_ci95_half_width, half[[j]])
  }
  # Fisher's LSD is emmeans' pairwise comparison on the ANOVA's pooled error,
  # unadjusted; its p < 0.05 exactly when |difference| > LSD at 5 %.
  lsd_pairs <- summary(pairs(emmeans(a, ~cond, model = "univariate"), adjust = "none"))
  agree(where("LSD 5 %"), m$lsd$lsd_05, qt(0.975, df2) * sqrt(2 * u["cond", "Error SS"] / df2 / n))
  paired_p <- c()
  for (pair in m$lsd$pairs) {
    x <- wide[, pair$a]
    y <- wide[, pair$b]
    t <- t.test(x, y, paired = TRUE)
    agree(where(paste("paired t", pair$a, "-", pair$b)), pair$t, unname(t$statistic))
    agree(where(paste("paired p", pair$a, "-", pair$b)), pair$p, t$p.value)
    paired_p <- c(paired_p, t$p.value)
    label <- paste(pair$a, "-", pair$b)
    row <- lsd_pairs[lsd_pairs$contrast == label, ]
    agree(where(paste("difference", label)), pair$difference, row$estimate)
    checked <<- checked + 1
    if (isTRUE(pair$lsd_05) != (row$p.value < 0.05)) {
      failures <<- failures + 1
      cat(sprintf("DIFFERS %s: spir's LSD says %s at 5 %%, emmeans' p is %.6g\n", where(label),
                  pair$lsd_05, row$p.value))
    }
  }
  # Tukey's HSD on the pooled error: emmeans' "tukey" adjustment (ptukey) and
  # the integral above.
  tukey_pairs <- summary(pairs(emmeans(a, ~cond, model = "univariate"), adjust = "tukey"))
  se <- sqrt(u["cond", "Error SS"] / df2 / n)
  k_means <- nlevels(d$cond)
  agree(where("Tukey HSD's level"), tukey_upper(m$tukey_hsd_05 / se, k_means, df2), 0.05)
  for (pair in m$lsd$pairs) {
    label <- paste(pair$a, "-", pair$b)
    reference <- tukey_upper(abs(pair$difference) / se, k_means, df2)
    if (Sys.getenv("SPIR_TUKEY_TRACE") != "") {
      cat(sprintf("tukey q %.17g k %d df %.17g: R %.17g\n", abs(pair$difference) / se, k_means,
                  df2, reference))
    }
    agree(where(paste("Tukey p", label)), pair$p_tukey, reference)
    row <- tukey_pairs[tukey_pairs$contrast == label, ]
    checked <<- checked + 1
    if (abs(pair$p_tukey - row$p.value) > max(1e-4 * row$p.value, 5e-11)) {
      failures <<- failures + 1
      cat(sprintf("DIFFERS %s: spir's Tukey p %.10g, emmeans' %.10g\n", where(label),
                  pair$p_tukey, row$p.value))
    }
  }
  holm <- p.adjust(paired_p, method = "holm")
  for (i in seq_along(m$lsd$pairs)) {
    pair <- m$lsd$pairs[[i]]
    agree(where(paste("Holm p", pair$a, "-", pair$b)), pair$p_holm, holm[[i]])
  }
}

for (name in names(stats$measures)) {
  m <- stats$measures[[name]]
  if (!isTRUE(m$analysed)) next
  check_measure(name, m, data.frame(id = factor(measured$subject),
                                    cond = factor(measured$condition), y = measured[[name]]))
}

# The questionnaires, when the study has them: the scores recomputed here by
# their published rules, through the same checks; each SUS item by
# friedman.test.
answers_file <- file.path(dirname(args[1]), "questionnaires.csv")
if (file.exists(answers_file)) {
  q <- read.csv(answers_file, stringsAsFactors = FALSE)
  scales <- c("mental", "physical", "temporal", "performance", "effort", "frustration")
  tlx <- as.matrix(q[, paste0("tlx_", scales)])
  weights <- as.matrix(q[, paste0("weight_", scales)])
  sus <- as.matrix(q[, paste0("sus_", 1:10)])
  odd <- c(1, 3, 5, 7, 9)
  scores <- list(tlx_raw = rowMeans(tlx), tlx_weighted = rowSums(tlx * weights) / 15,
                 sus_score = 2.5 * (rowSums(sus[, odd] - 1) + rowSums(5 - sus[, -odd])))
  for (name in names(scores)) {
    m <- stats$questionnaires$scores[[name]]
    checked <- checked + 1
    if (is.null(m)) {
      failures <- failures + 1
      cat(sprintf("DIFFERS questionnaire %s: not in stats.json\n", name))
      next
    }
    if (!isTRUE(m$analysed)) next
    check_measure(paste("questionnaire", name), m,
                  data.frame(id = factor(q$subject), cond = factor(q$condition), y = scores[[name]]))
  }
  for (item in stats$questionnaires$sus_items) {
    if (!isTRUE(item$analysed)) next
    wide <- tapply(q[[item$name]], list(q$subject, q$condition), mean)
    wide <- wide[complete.cases(wide), unlist(item$conditions), drop = FALSE]
    f <- suppressWarnings(friedman.test(wide))
    agree(paste("questionnaire", item$name, "Friedman chi^2"), item$friedman$chi2,
          unname(f$statistic))
    agree(paste("questionnaire", item$name, "Friedman p"), item$friedman$p, f$p.value)
  }
}
cat(sprintf("r_crosscheck %s: %d figures, %d differ\n", basename(dirname(args[2])), checked,
            failures))
quit(status = if (failures > 0 || checked == 0) 1 else 0)
