#!/usr/bin/env bash
# Loads a spir_report page in headless Chromium and checks that it renders
# with its figures: the page's own script counts the images that loaded
# (body data-figures-loaded) against those it has (data-figures), and a
# screenshot must be a real picture. Exit 77 (CTest: skipped) when Chromium
# is not installed, saying so; scripts/install-deps installs it.
#   report_in_chromium.sh REPORT_DIR
set -euo pipefail
report=$(cd "$1" && pwd)
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -z $browser ]]; then
  echo "SKIPPED: chromium is not installed (apt-get install chromium; scripts/install-deps does)"
  exit 77
fi
flags=(--headless --no-sandbox --disable-gpu --hide-scrollbars --virtual-time-budget=10000)
dom=$(timeout 120 "$browser" "${flags[@]}" --dump-dom "file://$report/index.html" 2>/dev/null)
want=$(grep -o 'data-figures="[0-9]*"' <<<"$dom" | head -1 | grep -o '[0-9]*' || true)
got=$(grep -o 'data-figures-loaded="[0-9]*"' <<<"$dom" | head -1 | grep -o '[0-9]*' || true)
echo "figures in the page: ${want:-none}; loaded in Chromium: ${got:-none}"
if [[ -z $want || -z $got || $want -eq 0 || $got -ne $want ]]; then
  echo "FAIL: the report did not render all its figures"
  exit 1
fi
grep -q "Within-subjects\|SxA (residual)" <<<"$dom" || { echo "FAIL: no ANOVA table"; exit 1; }
shot=$(mktemp --suffix=.png)
trap 'rm -f "$shot"' EXIT
timeout 120 "$browser" "${flags[@]}" --window-size=1200,1600 --screenshot="$shot" \
  "file://$report/index.html" >/dev/null 2>&1
bytes=$(stat -c %s "$shot")
echo "screenshot: $bytes bytes"
# A blank 1200x1600 page compresses to a few kB; the figures make it larger.
if ((bytes < 30000)); then
  echo "FAIL: the screenshot looks blank"
  exit 1
fi
echo "PASS: the report renders in $("$browser" --version 2>/dev/null | head -1)"
