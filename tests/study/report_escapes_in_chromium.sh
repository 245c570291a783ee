#!/usr/bin/env bash
# Puts markup in every text field spir_report writes into its page (subject,
# condition and operator names in trials.csv, protocol.yaml, operators.csv,
# a subject's name in questionnaires.csv),
# writes the report of a copy of a study, and loads it in headless Chromium:
# the DOM must hold every piece of markup as text (no element made from it,
# no script run from it), and every figure, the oddly named path maps
# included, must load. Exit 77 (CTest: skipped) without Chromium, saying so.
#   report_escapes_in_chromium.sh SPIR_REPORT STUDY_DIR OUT_DIR
set -euo pipefail
report=$1 study=$2 out=$3
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -z $browser ]]; then
  echo "SKIPPED: chromium is not installed (apt-get install chromium; scripts/install-deps does)"
  exit 77
fi
rm -rf "$out" && mkdir -p "$out"
cp -r "$study/trials.csv" "$study/protocol.yaml" "$study/logs" "$out/"
[[ -f $study/operators.csv ]] && cp "$study/operators.csv" "$out/"

# Each piece runs a script or makes an element if it is written as markup.
# Names hold no commas (trials.csv has no quoting); the condition's quote
# and slash would also break out of an attribute and a file name.
subject='S<b id=inj_subject>1</b>'
condition_b='B"><img id=inj_condition src=x onerror="document.title=`pwned`">/x'
condition_c='C/é d'  # short: its path map is named by its bytes, %XX-encoded
operator="model<svg id=inj_operator onload=document.title='pwned'></svg>"
awk -F, -v OFS=, -v s="$subject" -v c="$condition_b" -v d="$condition_c" -v o="$operator" '
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; print; next }
  { if ($col["subject"] == "S1") $col["subject"] = s
    if ($col["condition"] == "B") $col["condition"] = c
    else if ($col["condition"] == "C") $col["condition"] = d
    $col["operator"] = o
    print }' "$study/trials.csv" >"$out/trials.csv"
printf '# <script id="inj_protocol">document.title="pwned"</script>\n' >>"$out/protocol.yaml"
printf 'x,<iframe id="inj_operators" srcdoc="&lt;b&gt;"></iframe>\n' >>"$out/operators.csv"
# A person's answers: one subject with both conditions, one (with markup in
# its name) with one only, whom the report lists as left out.
answer='50,50,50,50,50,50,5,4,3,2,1,0,3,3,3,3,3,3,3,3,3,3'
{
  echo 'subject,condition,after_order,tlx_mental,tlx_physical,tlx_temporal,tlx_performance,tlx_effort,tlx_frustration,weight_mental,weight_physical,weight_temporal,weight_performance,weight_effort,weight_frustration,sus_1,sus_2,sus_3,sus_4,sus_5,sus_6,sus_7,sus_8,sus_9,sus_10'
  echo "S2,X,1,$answer"
  echo "S2,Y,2,$answer"
  echo "S<i id=inj_answers>9</i>,X,1,$answer"
} >"$out/questionnaires.csv"
grep -q 'inj_condition' "$out/trials.csv" || { echo "FAIL: the study has no condition B to rename"; exit 1; }

"$report" "$out" | tee "$out/report.log"
page=$out/report/index.html
flags=(--headless --no-sandbox --disable-gpu --virtual-time-budget=10000)
dom=$(timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$(cd "$out/report" && pwd)/index.html" 2>/dev/null)
printf '%s\n' "$dom" >"$out/dom.html"

fail=0
for id in inj_subject inj_condition inj_operator inj_protocol inj_operators inj_answers; do
  # An element would be serialised with its attribute quoted: id="...".
  if grep -q "id=\"$id\"" <<<"$dom" && ! grep -q "&lt;[a-z]* id=\"$id\"" <<<"$dom"; then
    echo "FAIL: '$id' became an element in the page"
    fail=1
  fi
  grep -q "$id" <<<"$dom" || { echo "FAIL: '$id' is not in the page at all"; fail=1; }
done
grep -q '<title>spir study report</title>' <<<"$dom" || { echo "FAIL: a script changed the title"; fail=1; }
grep -q 'pwned' <<<"$(grep -o '<title>[^<]*</title>' <<<"$dom")" && { echo "FAIL: a script ran"; fail=1; }
# Held as text: the escaped forms are there.
grep -q '&lt;b id=inj_subject&gt;' <<<"$dom" || { echo "FAIL: the subject's markup is not shown as text"; fail=1; }
grep -q '&lt;img id=inj_condition' <<<"$dom" || { echo "FAIL: the condition's markup is not shown as text"; fail=1; }
want=$(grep -o 'data-figures="[0-9]*"' <<<"$dom" | head -1 | grep -o '[0-9]*' || true)
got=$(grep -o 'data-figures-loaded="[0-9]*"' <<<"$dom" | head -1 | grep -o '[0-9]*' || true)
echo "figures in the page: ${want:-none}; loaded in Chromium: ${got:-none}"
[[ -n $want && $want -gt 0 && $got == "$want" ]] || { echo "FAIL: not every figure loaded"; fail=1; }
ls "$out/report"
[[ -f $out/report/paths_C%2F%C3%A9%20d.svg ]] || { echo "FAIL: no path map named paths_C%2F%C3%A9%20d.svg"; fail=1; }
[[ $(find "$out/report" -mindepth 1 -type d | wc -l) -eq 0 ]] || { echo "FAIL: a name made a folder"; fail=1; }
((fail == 0)) || exit 1
echo "PASS: every piece of markup is text in the page, and all $want figures load"
