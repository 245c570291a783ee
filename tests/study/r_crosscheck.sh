#!/usr/bin/env bash
# The study's statistics against R (afex, emmeans; tests/study/r_crosscheck.R):
# generated data sets (tests/study/r_datasets.R), or the studies given, each
# through spir_stats and then R. Exits 77 (CTest's skip) when R or its
# packages are missing, saying so; scripts/install-deps installs them.
#   r_crosscheck.sh SPIR_STATS OUT_DIR [STUDY_DIR...]
set -uo pipefail
stats=$1 out=$2
shift 2
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v Rscript >/dev/null ||
   ! Rscript -e 'suppressMessages({library(afex); library(emmeans); library(jsonlite)})' \
     >/dev/null 2>&1; then
  echo "SKIP: R with afex, emmeans and jsonlite is not installed (scripts/install-deps installs it)"
  exit 77
fi
rm -rf "$out" && mkdir -p "$out" || exit 1
if (($# == 0)); then
  Rscript "$here/r_datasets.R" "$out" || exit 1
  set -- "$out"/*/
else
  for study in "$@"; do
    mkdir -p "$out/$(basename "$study")" && cp "$study/trials.csv" "$out/$(basename "$study")/" || exit 1
  done
  set -- "$out"/*/
fi
failed=0
for dir in "$@"; do
  dir=${dir%/}
  if ! "$stats" "$dir" >"$dir/spir_stats.txt" 2>&1; then
    echo "FAIL: spir_stats $dir"; cat "$dir/spir_stats.txt"; failed=1; continue
  fi
  Rscript "$here/r_crosscheck.R" "$dir/trials.csv" "$dir/stats.json" || failed=1
done
((failed == 0)) && echo "PASS: spir's statistics agree with R's on $# studies (1e-8; Tukey against ptukey at its own 1e-4)"
exit $failed
