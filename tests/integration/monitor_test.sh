#!/usr/bin/env bash
# `fogslam monitor` shows what signed tier traffic reports and ignores traffic signed
# with another key. Runs inside a private network namespace (in-netns).
# usage: monitor_test.sh FOGSLAM PUBLISHER
set -euo pipefail
fogslam="$1"; publisher="$2"
url='udpm://239.255.76.67:7667?ttl=0'
dir="$(mktemp -d)"; trap 'rm -rf "$dir"' EXIT
out="$dir/out"
fail() { echo "FAIL: $1"; exit 1; }
# Key files as `fogslam run` writes them: the user's own, mode 0600.
(umask 077; echo right-key-0123456789 >"$dir/right"; echo wrong-key-0123456789 >"$dir/wrong")
# A key file others can read is refused, naming it, before anything is heard.
cp "$dir/right" "$dir/open"; chmod 644 "$dir/open"
if "$fogslam" monitor --lcm-url "$url" --key-file "$dir/open" --duration 0.1 >"$out" 2>&1; then
  fail "monitor accepted a key file of mode 0644"
fi
grep -q "$dir/open: key file has mode 0644" "$out" || { cat "$out"; fail "no mode error"; }
# The publishers outlive the monitor (however slowly it starts), then are stopped.
"$publisher" "$url" 60 "$dir/right" &
good=$!
"$publisher" "$url" 60 "$dir/wrong" &
bad=$!
"$fogslam" monitor --lcm-url "$url" --key-file "$dir/right" --duration 2.5 --interval 0.5 >"$out"
kill "$good" "$bad"
wait "$good" "$bad" 2>/dev/null || true
cat "$out"
last="$(awk '/^fogslam monitor/{block=""} {block=block $0 "\n"} END{printf "%s", block}' "$out")"
grep -q "^edge *edge *alive *20 *12.50 *0.625" <<<"$last" || fail "edge row missing"
grep -q "robot=5 edge=20 cloud=95" <<<"$last" || fail "decision missing"
grep -q "^edge-cloud (edge)" <<<"$last" || fail "link row missing"
rejected=$(sed -n 's/.*rejected messages: \([0-9]*\).*/\1/p' <<<"$last" | head -1)
[ "$rejected" -gt 0 ] || fail "wrong-key traffic was not counted as rejected"
echo "PASS: monitor table complete; $rejected foreign messages rejected"
