#!/usr/bin/env bash
# A person's trial under a virtual X server, driven by keys: the instruction
# screen shows, space starts the trial, w speeds the robot up, the trial ends
# at its time limit and its row says a person drove it; the questionnaires
# after its condition are answered with arrows and Enter and land in
# questionnaires.csv; q at the next instruction screen ends the study.
#   spir_study_xvfb.sh SPIR_STUDY X11_SCREENSHOT PROTOCOL OUT_DIR
set -euo pipefail
study=$1 shot=$2 protocol=$3 out=$4
rm -rf "$out" && mkdir -p "$out"
source "$(dirname "$0")/xvfb_common.sh"
runner= xvfb=
trap 'kill $runner $xvfb 2>/dev/null || true' EXIT
start_xvfb "$out"

"$study" --protocol "$protocol" --out "$out/study" --joystick -1 >"$out/study.log" 2>&1 &
runner=$!
await() {  # until study.log has N lines matching a pattern (up to 120 s)
  local pattern=$1 count=$2
  for _ in $(seq 1200); do
    (( $(grep -c -- "$pattern" "$out/study.log" || true) >= count )) && { sleep 0.3; return 0; }
    kill -0 "$runner" 2>/dev/null || { echo "FAIL: spir_study exited"; cat "$out/study.log"; exit 1; }
    sleep 0.1
  done
  echo "FAIL: spir_study never said '$pattern'"; cat "$out/study.log"; exit 1
}
await "^instructions: S1, trial 1 of 2" 1
window=$(timeout 60 xdotool search --sync --name '^spir_study$' | head -1)
[[ -n $window ]] || { echo "FAIL: no spir_study window"; exit 1; }
xdotool windowmove "$window" 0 0 windowfocus --sync "$window" || true
sleep 0.5
"$shot" "$out/instructions.png" | tee "$out/stats.txt"
xdotool key space
await "^start: S1 order 1 C" 1
for n in 1 2 3 4; do xdotool key w; await "^key: speed" "$n"; done
sleep 8
"$shot" "$out/view.png" | tee -a "$out/stats.txt"
await "^S1 order 1 C: not completed" 1  # the 25 s limit
await "^questionnaires: S1 after C" 1
# NASA-TLX ratings: mental 50 -> 60, physical 50 -> 45.
xdotool key Right; sleep 0.2; xdotool key Right; sleep 0.2; xdotool key Down; sleep 0.2
xdotool key Left; sleep 0.3
"$shot" "$out/questionnaire.png" | tee -a "$out/stats.txt"
xdotool key Return; sleep 0.3
# The 15 comparisons: the second of the first pair (physical over mental),
# the first of every other.
xdotool key Right; sleep 0.2; xdotool key Return; sleep 0.2
for _ in $(seq 14); do xdotool key Left; sleep 0.15; xdotool key Return; sleep 0.15; done
# SUS: item 1 from 3 to 4, the rest left at 3.
sleep 0.3; xdotool key Right; sleep 0.2; xdotool key Return
await "^instructions: S1, trial 2 of 2" 1
xdotool key q
wait "$runner"; runner=
cat "$out/study.log"

grep -q "^key: speed 1.00 m/s" "$out/study.log" || { echo "FAIL: w did not reach 1 m/s"; exit 1; }
rows=$(tail -n +2 "$out/study/trials.csv" | wc -l)
[[ $rows -eq 1 ]] || { echo "FAIL: $rows rows in trials.csv, want 1 (q ended the study)"; exit 1; }
header=$(head -1 "$out/study/trials.csv")
row=$(sed -n 2p "$out/study/trials.csv")
col() { awk -F, -v h="$header" -v name="$1" 'BEGIN{n=split(h,c,",");for(i=1;i<=n;i++)if(c[i]==name)k=i}{print $k}' <<<"$row"; }
[[ $(col operator) == person ]] || { echo "FAIL: operator is '$(col operator)'"; exit 1; }
awk -v p="$(col progress)" 'BEGIN {exit !(p > 5)}' || { echo "FAIL: the robot drove $(col progress) m"; exit 1; }
[[ -f $out/study/questionnaires.csv ]] || { echo "FAIL: no questionnaires.csv"; exit 1; }
qheader=$(head -1 "$out/study/questionnaires.csv")
qrow=$(sed -n 2p "$out/study/questionnaires.csv")
(( $(tail -n +2 "$out/study/questionnaires.csv" | wc -l) == 1 )) ||
  { echo "FAIL: questionnaires.csv should hold C's answers only"; cat "$out/study/questionnaires.csv"; exit 1; }
qcol() { awk -F, -v h="$qheader" -v name="$1" 'BEGIN{n=split(h,c,",");for(i=1;i<=n;i++)if(c[i]==name)k=i}{print $k}' <<<"$qrow"; }
want="C 60 45 50 4 5 3 2 1 0 4 3 50.833333333333336 51 52.5"
got="$(qcol condition) $(qcol tlx_mental) $(qcol tlx_physical) $(qcol tlx_effort) $(qcol weight_mental)"
got+=" $(qcol weight_physical) $(qcol weight_temporal) $(qcol weight_performance) $(qcol weight_effort)"
got+=" $(qcol weight_frustration) $(qcol sus_1) $(qcol sus_2) $(qcol tlx_raw) $(qcol tlx_weighted) $(qcol sus_score)"
[[ $got == "$want" ]] || { echo "FAIL: questionnaire answers '$got', want '$want'"; cat "$out/study/questionnaires.csv"; exit 1; }
qdiff=$("$shot" --diff "$out/view.png" "$out/questionnaire.png" | awk '{print $NF}')
awk -v d="$qdiff" 'BEGIN {exit !(d > 5)}' || { echo "FAIL: the questionnaire looks like the view ($qdiff)"; exit 1; }
stddev=$(awk '/instructions.png/ {print $NF}' "$out/stats.txt")
awk -v s="$stddev" 'BEGIN {exit !(s > 10)}' || { echo "FAIL: instruction screen stddev $stddev"; exit 1; }
diff=$("$shot" --diff "$out/instructions.png" "$out/view.png" | awk '{print $NF}')
awk -v d="$diff" 'BEGIN {exit !(d > 5)}' || { echo "FAIL: the view looks like the instructions ($diff)"; exit 1; }
echo "PASS: spir_study showed the instructions, drove $(col progress) m under the keys, wrote a person's row, took C's questionnaires from the keys and quit on q"
