# Sourced by the GUI tests (spir_view_xvfb.sh, spir_study_xvfb.sh): checks the
# tools, starts a virtual X server for this test alone and points DISPLAY at
# it, and suppresses the GUI libraries' own exit-time allocations for LSan.
#   start_xvfb OUT_DIR   (sets $xvfb; the caller's EXIT trap kills it)
start_xvfb() {
  local out=$1
  for tool in Xvfb xdotool; do
    command -v "$tool" >/dev/null || { echo "FAIL: $tool is missing (scripts/install-deps installs it)"; exit 1; }
  done
  local display=":$((100 + ($$ + RANDOM) % 400))"
  Xvfb "$display" -screen 0 1024x768x24 -nolisten tcp >"$out/xvfb.log" 2>&1 &
  xvfb=$!
  export DISPLAY=$display
  # Under ASan: the GUI libraries' own exit-time allocations are not spir's.
  export LSAN_OPTIONS="suppressions=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/lsan_gui.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
  for _ in $(seq 50); do xdotool getmouselocation >/dev/null 2>&1 && break; sleep 0.1; done
}
