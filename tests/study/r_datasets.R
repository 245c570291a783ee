# Data sets for the R cross-check, as trials.csv files (spir's columns, the
# measures drawn here): 3 to 20 subjects, 2 to 4 conditions, repeated
# trials, a subject missing a condition, and near-singular data: a residual
# a hundredth of the condition effects, and subjects spread 100 times wider
# than the rest; two of them with questionnaires (one missing a condition).
# R's own accuracy bounds both: a residual a millionth of the
# effects loses car 4e-4 of its residual sum and its sphericity test (a
# thousandth, 1.4e-8 of its Mauchly p); at 1e4
# subject spread car's residual
# sum of squares is 2.6e-7 relative off the exact one (4903.27897 against
# 4903.28023), at 1e8 it comes out negative; spir's agrees with exact
# arithmetic there, which Stats.SumsOfSquaresStayExactWhenSubjectsDifferByFarMore
# checks up to 1e12.
#
#   Rscript r_datasets.R OUT_DIR
set.seed(20261223)
out <- commandArgs(trailingOnly = TRUE)[1]

# A questionnaire per subject and condition (questionnaire.h's columns): the
# NASA-TLX ratings in steps of 5, weights from 15 comparisons made at random,
# SUS answers 1 to 5 moving with the condition.
write_answers <- function(dir, n, k, missing) {
  pairs <- t(combn(6, 2))
  rows <- list()
  for (s in seq_len(n)) {
    level <- rnorm(1, 0, 10)
    for (c in seq_len(k)) {
      if (missing && s == 2 && c == k) next
      ratings <- 5 * round(pmin(100, pmax(0, 40 + level + 8 * c + rnorm(6, 0, 12))) / 5)
      chosen <- pairs[cbind(1:15, sample(1:2, 15, replace = TRUE))]
      weights <- tabulate(chosen, nbins = 6)
      sus <- pmin(5, pmax(1, round(3 + (c - 2) * 0.6 + rnorm(10, 0, 0.9))))
      row <- data.frame(subject = paste0("S", s), condition = LETTERS[c], after_order = c)
      row[paste0("tlx_", c("mental", "physical", "temporal", "performance", "effort",
                            "frustration"))] <- as.list(ratings)
      row[paste0("weight_", c("mental", "physical", "temporal", "performance", "effort",
                               "frustration"))] <- as.list(weights)
      row[paste0("sus_", 1:10)] <- as.list(sus)
      rows[[length(rows) + 1]] <- row
    }
  }
  write.csv(do.call(rbind, rows), file.path(dir, "questionnaires.csv"), row.names = FALSE,
            quote = FALSE)
}

write_set <- function(name, n, k, repetitions = 1, spread = 1, missing = FALSE,
                      effects = c(0, 0.4, 0.9, 1.1), residual = 1, answers = FALSE) {
  rows <- list()
  for (s in seq_len(n)) {
    subject <- spread * rnorm(1, 5, 1)
    for (c in seq_len(k)) {
      if (missing && s == 2 && c == k) next
      for (r in seq_len(repetitions)) {
        noise <- function(sd) rnorm(1, 0, residual * sd)
        rows[[length(rows) + 1]] <- data.frame(
          subject = paste0("S", s), condition = LETTERS[c], order = c, repetition = r,
          practice = 0, completed = 1,
          average_speed = subject + effects[c] + noise(0.3 + 0.2 * c),
          position_error_sum = 100 * subject + 30 * effects[k + 1 - c] + noise(20),
          position_error_mean = 0.2 + 0.01 * subject + 0.03 * effects[c] + noise(0.02))
      }
    }
  }
  dir.create(file.path(out, name), recursive = TRUE, showWarnings = FALSE)
  write.csv(do.call(rbind, rows), file.path(out, name, "trials.csv"), row.names = FALSE,
            quote = FALSE)
  if (answers) write_answers(file.path(out, name), n, k, missing)
}

write_set("n3_k2", 3, 2)
write_set("n8_k3", 8, 3, answers = TRUE)
write_set("n20_k4_repeated", 20, 4, repetitions = 2)
write_set("n10_k4_missing", 10, 4, missing = TRUE, answers = TRUE)
write_set("n6_k3_small_residual", 6, 3, residual = 1e-2)
write_set("n7_k3_subjects_far_apart", 7, 3, spread = 100)
write_set("n3_k4_few_subjects", 3, 4)
write_set("n12_k4_no_effect", 12, 4, effects = c(0, 0, 0, 0))
