#!/usr/bin/env bash
# Runs spir_view under a virtual X server, drives it with keys and checks
# screenshots: the SPIR view is drawn, and the condition key changes it.
#   spir_view_xvfb.sh SPIR_VIEW X11_SCREENSHOT OUT_DIR
set -euo pipefail
view=$1 shot=$2 out=$3
rm -rf "$out" && mkdir -p "$out"
source "$(dirname "$0")/xvfb_common.sh"
viewer= xvfb=
trap 'kill $viewer $xvfb 2>/dev/null || true' EXIT
start_xvfb "$out"

"$view" --size 640x480 --autopilot --max-seconds 100 >"$out/view.log" 2>&1 &
viewer=$!
window=$(timeout 60 xdotool search --sync --name '^spir_view$' | head -1)
[[ -n $window ]] || { echo "FAIL: no spir_view window"; cat "$out/view.log"; exit 1; }
xdotool windowmove "$window" 0 0 windowfocus --sync "$window" || true

# Waits until view.log has N lines matching a pattern (slow builds: up to 60 s).
await() {
  local pattern=$1 count=$2
  for _ in $(seq 600); do
    (( $(grep -c -- "$pattern" "$out/view.log" || true) >= count )) && { sleep 0.5; return 0; }
    kill -0 "$viewer" 2>/dev/null || { echo "FAIL: spir_view exited"; cat "$out/view.log"; exit 1; }
    sleep 0.1
  done
  echo "FAIL: spir_view never said '$pattern'"; cat "$out/view.log"; exit 1
}
keys=0
press() {  # one key at a time, each acknowledged before the next
  for key in "$@"; do
    xdotool key "$key"
    keys=$((keys + 1))
    await "^key '" "$keys"
  done
}
await "^ready: first SPIR frame" 1  # the first images crossed the link (1.9 s late)
"$shot" "$out/spir.png" | tee "$out/stats.txt"
press c   # C -> A, the front camera
"$shot" "$out/front.png" | tee -a "$out/stats.txt"
press c c # A -> B -> C
press l z # C without lines and zoom
"$shot" "$out/plain.png" | tee -a "$out/stats.txt"
press p p g  # prediction from commands, the ghost on
xdotool windowsize "$window" 480 360 || true
await "^resized: 480x360" 1
press q
wait "$viewer"; viewer=
cat "$out/view.log"

grep -q "key 'c': condition A" "$out/view.log" || { echo "FAIL: 'c' did not reach spir_view"; exit 1; }
grep -q "key 'z': condition C, zoom off, lines off" "$out/view.log" || { echo "FAIL: z/l toggles"; exit 1; }
grep -q "key 'g': condition C, zoom off, lines off, prediction commands, ghost on" "$out/view.log" || { echo "FAIL: p/g toggles"; exit 1; }
grep -q "^spir_view: [0-9]* window frames, [1-9][0-9]* SPIR frames rendered" "$out/view.log" || { echo "FAIL: no exit summary with the frames the FrameSource rendered"; exit 1; }
# A drawn scene, not a blank window: the 640x480 window on a black screen.
stddev=$(awk '/spir.png/ {print $NF}' "$out/stats.txt")
awk -v s="$stddev" 'BEGIN {exit !(s > 30)}' || { echo "FAIL: screenshot stddev $stddev"; exit 1; }
for pair in "spir.png front.png" "spir.png plain.png"; do
  set -- $pair
  diff=$("$shot" --diff "$out/$1" "$out/$2" | awk '{print $NF}')
  echo "$1 vs $2: mean abs diff $diff"
  awk -v d="$diff" 'BEGIN {exit !(d > 2)}' || { echo "FAIL: $2 looks like $1"; exit 1; }
done
echo "PASS: spir_view drew the SPIR view, followed c, l, z, p, g and q, and resized its frames"
