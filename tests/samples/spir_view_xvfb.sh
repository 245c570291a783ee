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

# True once view.log has N lines matching a pattern, within TENTHS of a second.
seen() {
  local pattern=$1 count=$2 tenths=$3
  for _ in $(seq "$tenths"); do
    (( $(grep -c -- "$pattern" "$out/view.log" || true) >= count )) && { sleep 0.5; return 0; }
    kill -0 "$viewer" 2>/dev/null || { echo "FAIL: spir_view exited"; cat "$out/view.log"; exit 1; }
    sleep 0.1
  done
  return 1
}
# Waits until view.log has N lines matching a pattern (slow builds: up to 60 s).
await() {
  seen "$1" "$2" 600 && return 0
  echo "FAIL: spir_view never said '$1'"; cat "$out/view.log"; exit 1
}
keys=0
# One key at a time, each acknowledged before the next. A key the X server
# dropped (seen once in 7 runs under ASan, the window's focus lost) is sent
# again after 15 s, with the focus asked for again; spir_view acknowledges
# a key within a frame, so a key sent twice is not taken twice.
press() {
  for key in "$@"; do
    keys=$((keys + 1))
    for attempt in 1 2 3; do
      xdotool key "$key"
      seen "^key '" "$keys" 150 && continue 2
      echo "note: key '$key' not acknowledged in 15 s (attempt $attempt); focusing and sending again"
      xdotool windowfocus --sync "$window" || true
    done
    echo "FAIL: spir_view never acknowledged key '$key'"; cat "$out/view.log"; exit 1
  done
}
await "^ready: first SPIR frame" 1  # the first images crossed the link (1.9 s late)
"$shot" "$out/spir.png" | tee "$out/stats.txt"
press c   # C -> A, the front camera
"$shot" "$out/front.png" | tee -a "$out/stats.txt"
press c c # A -> B -> C
"$shot" "$out/lines.png" | tee -a "$out/stats.txt"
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
# The first SPIR frame is often of a robot standing at the camera that took
# the only image yet: the zoom then goes far below 1 (0.07x) and most of the
# view is grey padding around the robot at its target size (stddev 26.7 on
# the 1024x768 screen, where one grey filling the window would give about
# 23). So the full scene is checked on plain.png, the same condition with
# the zoom off (37 to 60 for the other shots), the first frame only for not
# being black; that it is a picture of its own is the diff below.
stddev=$(awk '/spir.png/ {print $NF}' "$out/stats.txt")
awk -v s="$stddev" 'BEGIN {exit !(s > 15)}' || { echo "FAIL: screenshot stddev $stddev"; exit 1; }
plain=$(awk '/plain.png/ {print $NF}' "$out/stats.txt")
awk -v s="$plain" 'BEGIN {exit !(s > 30)}' || { echo "FAIL: zoom-off screenshot stddev $plain"; exit 1; }
# The condition key changes the camera: the front view is another picture.
diff=$("$shot" --diff "$out/spir.png" "$out/front.png" | awk '{print $NF}')
echo "spir.png vs front.png: mean abs diff $diff"
awk -v d="$diff" 'BEGIN {exit !(d > 2)}' || { echo "FAIL: front.png looks like spir.png"; exit 1; }
# 'l' takes the guide lines away. Counted by the guide lines' own colours
# (the engine's default styles: wheel paths BGR 255,200,0, the axle's
# extension 0,220,255; within 12, which leaves out the HUD's warning text at
# 0,200,255), which nothing else in the scene has, so the check does not
# depend on how far the robot moved between the two shots (a slow sanitizer
# build moves it little, and a robot at rest hides its paths under itself).
guide() {
  local paths axle
  paths=$("$shot" --count "$1" 255 200 0 12 | awk '{print $NF}')
  axle=$("$shot" --count "$1" 0 220 255 12 | awk '{print $NF}')
  echo $((paths + axle))
}
with=$(guide "$out/lines.png") without=$(guide "$out/plain.png")
echo "guide-line pixels: $with with lines, $without without"
(( with >= 100 )) || { echo "FAIL: lines.png shows no guide lines ($with pixels)"; exit 1; }
(( without <= 10 )) || { echo "FAIL: plain.png still shows guide lines ($without pixels)"; exit 1; }
echo "PASS: spir_view drew the SPIR view, followed c, l, z, p, g and q, and resized its frames"
