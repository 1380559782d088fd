#!/usr/bin/env bash
# `fogslam monitor` shows what signed tier traffic reports and ignores traffic signed
# with another key. Runs inside a private network namespace (in-netns).
# usage: monitor_test.sh FOGSLAM PUBLISHER
set -euo pipefail
fogslam="$1"; publisher="$2"
url='udpm://239.255.76.67:7667?ttl=0'
out="$(mktemp)"; trap 'rm -f "$out"' EXIT
# The publishers outlive the monitor (however slowly it starts), then are stopped.
"$publisher" "$url" 60 right-key &
good=$!
"$publisher" "$url" 60 wrong-key &
bad=$!
"$fogslam" monitor --lcm-url "$url" --key right-key --duration 2.5 --interval 0.5 >"$out"
kill "$good" "$bad"
wait "$good" "$bad" 2>/dev/null || true
cat "$out"
last="$(awk '/^fogslam monitor/{block=""} {block=block $0 "\n"} END{printf "%s", block}' "$out")"
fail() { echo "FAIL: $1"; exit 1; }
grep -q "^edge *edge *alive *20 *12.50 *0.625" <<<"$last" || fail "edge row missing"
grep -q "robot=5 edge=20 cloud=95" <<<"$last" || fail "decision missing"
grep -q "^edge-cloud (edge)" <<<"$last" || fail "link row missing"
rejected=$(sed -n 's/.*rejected messages: \([0-9]*\).*/\1/p' <<<"$last" | head -1)
[ "$rejected" -gt 0 ] || fail "wrong-key traffic was not counted as rejected"
echo "PASS: monitor table complete; $rejected foreign messages rejected"
