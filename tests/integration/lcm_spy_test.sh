#!/usr/bin/env bash
# tools/lcm-spy starts on Java 17 under Xvfb, finds every fogslam type in the jar, and
# stays up while live traffic flows; lcm-logger records that traffic and the log holds
# every channel. Runs inside a private network namespace (in-netns).
# usage: lcm_spy_test.sh SOURCE_DIR BUILD_DIR PUBLISHER
set -euo pipefail
src="$1"; build="$2"; publisher="$3"
work="$(mktemp -d)"
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
url='udpm://239.255.76.67:7667?ttl=0'
expected=$(ls "$src"/lcm_types/*.lcm | wc -l)

display=:$((100 + RANDOM % 800))
Xvfb "$display" -screen 0 1280x800x24 -nolisten tcp >"$work/xvfb.log" 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X${display#:}" ] && break; sleep 0.1; done

DISPLAY=$display "$src/tools/lcm-spy" --build "$build" --lcm-url="$url" >"$work/spy.log" 2>&1 &
spy=$!
pids+=($spy)
lcm-logger --lcm-url="$url" "$work/run.lcmlog" >"$work/logger.log" 2>&1 &
pids+=($!)
# Wait (up to 30 s on a loaded machine) until lcm-spy has scanned its classpath.
for _ in $(seq 300); do grep -q "LCM types" "$work/spy.log" && break; sleep 0.1; done
sleep 1
"$publisher" "$url" 3
sleep 1
kill -0 "$spy" || { echo "FAIL: lcm-spy exited"; cat "$work/spy.log"; exit 1; }
DISPLAY=$display import -window root "$work/spy.png"
grep -q "Found $expected LCM types" "$work/spy.log" || { echo "FAIL: lcm-spy did not find $expected types"; cat "$work/spy.log"; exit 1; }
if grep -qiE "exception|error" "$work/spy.log"; then echo "FAIL: lcm-spy reported errors"; cat "$work/spy.log"; exit 1; fi
size=$(stat -c %s "$work/spy.png")
[ "$size" -gt 3000 ] || { echo "FAIL: screenshot only $size bytes"; exit 1; }
# lcm-logger's log holds all five channels the publisher used.
kill "${pids[2]}"; sleep 0.5
for ch in FOGSLAM_SCAN FOGSLAM_HEARTBEAT FOGSLAM_STEP_RESULT FOGSLAM_TIER_STATS FOGSLAM_DECISION; do
  grep -aq "$ch" "$work/run.lcmlog" || { echo "FAIL: $ch not in lcm-logger's log"; exit 1; }
done
if [ -n "${FOGSLAM_KEEP_SCREENSHOT:-}" ]; then cp "$work/spy.png" "$FOGSLAM_KEEP_SCREENSHOT"; fi
echo "PASS: lcm-spy found $expected types; screenshot $size bytes; lcm-logger recorded every channel"
