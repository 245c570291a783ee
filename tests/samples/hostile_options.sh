#!/usr/bin/env bash
# Hostile options and outputs, tried as a new user would, each checked for
# its refusal (the option named, exit non-zero, nothing allocated first) or
# for the output rule (an existing output is never replaced or deleted
# without --force, and never one the program did not make; a failed write
# exits non-zero and leaves nothing half-written).
#   hostile_options.sh SAMPLES_BIN_DIR OUT_DIR
set -uo pipefail
bin=$1 out=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$out" && mkdir -p "$out" && cd "$out" || exit 1
export CYCLONEDDS_URI=file://$root/samples/live/cyclonedds-loopback.xml
failures=0

# expect CODE PATTERN COMMAND...: the exit code (or "nonzero") and a line of its output.
expect() {
  local code=$1 pattern=$2
  shift 2
  local got output
  output=$(timeout 60 "$@" 2>&1)
  got=$?
  if [[ $code == nonzero && $got -eq 0 ]] || [[ $code != nonzero && $got -ne $code ]] ||
     ! grep -q -- "$pattern" <<<"$output"; then
    echo "FAIL: $* -> exit $got, wanted $code and '$pattern'; said:"
    head -5 <<<"$output" | sed 's/^/    /'
    failures=$((failures + 1))
  else
    echo "ok: $(basename "$1") ${*:2} -> exit $got: $(grep -m1 -- "$pattern" <<<"$output")"
  fi
}

# Sizes and durations have budgets, checked before anything is allocated.
expect 2 "--size '30000x30000': each side must be 16 to 8192" \
  "$bin/spir_sim/spir_sim" --out big --size 30000x30000
expect 2 "beyond the budget of 33177600" "$bin/spir_sim/spir_sim" --out big --size 8192x8192
expect nonzero "--duration: Value 1e5 not in range" "$bin/spir_sim/spir_sim" --out long --duration 1e5
expect 2 "in 4 panes is beyond the budget" \
  "$bin/spir_replay/spir_replay" --log none --out r --size 7680x4320 --side-by-side
expect 2 "--size '30000x30000'" env DISPLAY=:0 "$bin/spir_view/spir_view" --size 30000x30000
expect 1 "--size '30000x30000'" "$bin/spir_robot/spir_robot" --size 30000x30000 --duration 1
expect 1 "--size '30000x30000'" \
  "$bin/spir_station/spir_station" --offscreen --size 30000x30000 --duration 1
expect 2 "--model-render '99999x9'" \
  "$bin/spir_study/spir_study" --protocol "$root/tests/data/study_tiny.yaml" --out s \
  --model-render 99999x9
expect nonzero "--zoom-min: Value 0 not in range" \
  "$bin/spir_replay/spir_replay" --log none --out z --zoom-min 0
expect nonzero "--zoom-min must lie in \[0.01, 1\]" \
  "$bin/spir_replay/spir_replay" --log none --out z --zoom-min nan
expect nonzero "--padding: mirror not in" \
  "$bin/spir_replay/spir_replay" --log none --out z --padding mirror
expect nonzero "--shadow must lie in \[0, 1\]" \
  "$bin/spir_replay/spir_replay" --log none --out z --shadow nan
expect nonzero "--shadow: Value 2 not in range" \
  "$bin/spir_replay/spir_replay" --log none --out z --shadow 2
[[ ! -e big && ! -e long && ! -e z ]] || { echo "FAIL: a refused run left output"; failures=$((failures + 1)); }

# A window without a display: said, not a Qt abort.
expect 2 "no display to open a window on" env -u DISPLAY -u WAYLAND_DISPLAY -u QT_QPA_PLATFORM \
  "$bin/spir_view/spir_view"
expect 2 "no display to open a window on" env -u DISPLAY -u WAYLAND_DISPLAY -u QT_QPA_PLATFORM \
  "$bin/spir_station/spir_station" --duration 1

# spir_sim's output: new, refused when it exists, replaced with --force, and
# never a folder of other files; the MCAP form alike.
expect 0 "log: drive" "$bin/spir_sim/spir_sim" --out drive --duration 1
expect 1 "--out drive: exists (--force replaces an earlier spir log)" \
  "$bin/spir_sim/spir_sim" --out drive --duration 1
expect 0 "log: drive" "$bin/spir_sim/spir_sim" --out drive --duration 1 --force
mkdir -p thesis && echo "years of work" >thesis/thesis.tex
expect 1 "is not a spir log: refusing to replace it, even with --force" \
  "$bin/spir_sim/spir_sim" --out thesis --duration 1 --force
[[ -f thesis/thesis.tex ]] || { echo "FAIL: thesis/ was touched"; failures=$((failures + 1)); }
expect 0 "log: drive.mcap" "$bin/spir_sim/spir_sim" --out drive.mcap --duration 1
expect 1 "exists (--force" "$bin/spir_sim/spir_sim" --out drive.mcap --duration 1
echo "not an MCAP file" >notes.mcap
expect 1 "is not a spir log" "$bin/spir_sim/spir_sim" --out notes.mcap --duration 1 --force
leftovers=$(find . -maxdepth 1 -name '.*.tmp.*' | wc -l)
[[ $leftovers -eq 0 ]] || { echo "FAIL: $leftovers temporaries left"; failures=$((failures + 1)); }
# A drive stopped by SIGINT leaves no log and no temporary behind (it used
# to leave an unreadable log).
"$bin/spir_sim/spir_sim" --out stopped --duration 3000 >sigint.txt 2>&1 &
sim=$!
for _ in $(seq 600); do  # until the log is being written (its temporary exists)
  compgen -G ".stopped*" >/dev/null && break
  sleep 0.1
done
kill -INT $sim
wait $sim
code=$?
if [[ $code -ne 1 ]] || ! grep -q "stopped by a signal; no log written" sigint.txt ||
   compgen -G "stopped*" >/dev/null || compgen -G ".stopped*" >/dev/null; then
  echo "FAIL: spir_sim stopped by SIGINT: exit $code, left: $(ls -a | grep stopped | tr '\n' ' ')"
  failures=$((failures + 1))
else
  echo "ok: spir_sim stopped by SIGINT -> exit 1, nothing left"
fi

# spir_soak names the option it refuses, not every bound it has.
expect 2 "soak: --fps must lie in \[1, 1000\], got 0.5" "$bin/spir_soak/spir_soak" --fps 0.5
expect 2 "soak: --max-records must lie in \[1, 100000\], got 1e+12" \
  "$bin/spir_soak/spir_soak" --max-records 1000000000000
expect 2 "soak: --sample-every must be at least 0.1 s" \
  "$bin/spir_soak/spir_soak" --sample-every 1e-9
expect 2 "soak: --duration must lie in (0, 1e7\] s, got 1e+09" \
  "$bin/spir_soak/spir_soak" --duration 1e9

# Failed writes exit non-zero: spir_stats with stats.md a folder (the
# earlier stats.json is not replaced then), spir_soak into /dev/full.
printf '%s\n' "subject,condition,practice,completed,average_speed,position_error_sum,position_error_mean" \
  S1,A,0,1,0.70,3000,0.20 S1,C,0,1,0.80,2800,0.18 S2,A,0,1,0.72,3100,0.21 S2,C,0,1,0.79,2700,0.17 \
  S3,A,0,1,0.69,3050,0.22 S3,C,0,1,0.83,2750,0.16 >trials.csv
mkdir -p stats/stats.md
expect 1 "stats.md: cannot write (not a regular file)" \
  "$bin/spir_stats/spir_stats" trials.csv --out stats
[[ ! -e stats/stats.json ]] || { echo "FAIL: stats.json written after stats.md failed"; failures=$((failures + 1)); }
expect 2 "--out /dev/full: cannot write (not a regular file)" \
  "$bin/spir_soak/spir_soak" --wall 1 --out /dev/full

if ((failures > 0)); then
  echo "FAIL: $failures hostile options or outputs not handled"
  exit 1
fi
echo "PASS: every hostile option refused by name, every output rule held"
