#!/usr/bin/env bash
# Watching a three-tier run: `fogslam monitor` shows every tier alive with its particles
# and the broker's decision, and lcm-logger records the run's channels: on the
# robot-edge bus every tier's traffic but the edge's messages to the cloud, which are only
# on the edge-cloud bus. Runs inside a private network namespace (in-netns).
# usage: tiers_watch_test.sh FOGSLAM
set -euo pipefail
fogslam="$1"
dir="$(mktemp -d)"; trap 'rm -rf "$dir"' EXIT
url='udpm://239.255.76.67:7667?ttl=0'
cloud_url='udpm://239.255.76.67:7668?ttl=0'
"$fogslam" simulate --out "$dir/sim" >/dev/null
printf 'url = %s\nedge_cloud_url = %s\n' "$url" "$cloud_url" >"$dir/links"
lcm-logger --lcm-url="$url" "$dir/run.lcmlog" >/dev/null 2>&1 &
logger=$!
lcm-logger --lcm-url="$cloud_url" "$dir/cloud.lcmlog" >/dev/null 2>&1 &
cloud_logger=$!
trap 'kill "$logger" "$cloud_logger" 2>/dev/null || true; rm -rf "$dir"' EXIT
"$fogslam" run --log "$dir/sim/sim.clf" --particles 10 --seed 7 --max-scans 600 --policy ilp \
  --links "$dir/links" --out "$dir/run" >"$dir/run.out" 2>&1 &
run=$!
for _ in $(seq 200); do [ -s "$dir/run/tiers/key" ] && break; sleep 0.05; done
fail() { echo "FAIL: $1"; exit 1; }
# The run's key: in a file of mode 0600, on no command line of the running tiers (what
# `ps` shows every user) and in none of their configs. grep -f: the key is not on
# grep's own command line either.
[ "$(stat -c %a "$dir/run/tiers/key")" = 600 ] || fail "the key file is not mode 0600"
for _ in $(seq 200); do [ -s "$dir/run/tiers/cloud.pid" ] && break; sleep 0.05; done
tiers=0
for f in "$dir"/run/tiers/*.pid; do
  pid="$(cat "$f")"
  [ -r "/proc/$pid/cmdline" ] || continue
  tiers=$((tiers + 1))
  if tr '\0' ' ' <"/proc/$pid/cmdline" | grep -qF -f "$dir/run/tiers/key"; then
    fail "the key is on the command line of $(basename "$f" .pid)"
  fi
done
[ "$tiers" -ge 1 ] || fail "no running tier to look at"
if grep -lF -f "$dir/run/tiers/key" "$dir"/run/tiers/*.conf; then fail "a tier config holds the key"; fi
# Watch once the broker has decided (the first step is written), however slowly the
# tiers start (a sanitized build).
for _ in $(seq 2400); do [ -s "$dir/run/steps.jsonl" ] && break; sleep 0.05; done
"$fogslam" monitor --lcm-url "$url" --key-file "$dir/run/tiers/key" --duration 2 --interval 0.5 \
  >"$dir/monitor.out" 2>&1 || true
wait "$run" || { cat "$dir/run.out"; echo "FAIL: fogslam run failed"; exit 1; }
kill "$logger" "$cloud_logger" 2>/dev/null || true
wait "$logger" "$cloud_logger" 2>/dev/null || true
cat "$dir/monitor.out"
for tier in robot edge cloud; do
  grep -Eq "^$tier +$tier +alive +[0-9]+" "$dir/monitor.out" || fail "no live row for $tier"
done
grep -q "robot=" "$dir/monitor.out" || fail "no broker decision shown"
# The cloud's results are bridged onto the robot-edge bus for watchers; the edge's work
# for the cloud goes onto the edge-cloud bus only.
for ch in FOGSLAM_SCAN FOGSLAM_RESULT FOGSLAM_TIER_STATS FOGSLAM_HEARTBEAT FOGSLAM_DECISION \
          FOGSLAM_POSE; do
  grep -aq "$ch" "$dir/run.lcmlog" || fail "lcm-logger (robot-edge bus) did not record $ch"
done
for ch in FOGSLAM_WORK_cloud FOGSLAM_RESULT FOGSLAM_HEARTBEAT FOGSLAM_DECISION; do
  grep -aq "$ch" "$dir/cloud.lcmlog" || fail "lcm-logger (edge-cloud bus) did not record $ch"
done
if grep -aq FOGSLAM_WORK_cloud "$dir/run.lcmlog"; then
  fail "the edge's work for the cloud went onto the robot-edge bus"
fi
echo "PASS: monitor shows the three tiers; lcm-logger recorded $(stat -c %s "$dir/run.lcmlog") +" \
  "$(stat -c %s "$dir/cloud.lcmlog") bytes"
