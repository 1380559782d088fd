#!/usr/bin/env bash
# Loss from a real link: the edge-cloud link of a testbed (network namespaces, veth, tc
# tbf) gets a queue too short for the run's bursts, so the kernel drops packets and LCM
# udpm loses whole messages. Acknowledged resends must recover: the run under
# static_cloud with two clouds (every particle on the clouds, every scan and result over
# that link, families rebalanced between the clouds after each resampling: tile batches
# back to back) gives byte for byte what `fogslam slam` gives.  usage: tiers_tbf_test.sh SOURCE_DIR FOGSLAM
set -euo pipefail
src="$1"; fogslam="$2"
tb="$src/tools/testbed"
name="h$(printf '%04x' $((RANDOM % 65536)))"
tmp="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]:-}"; do [ -n "$p" ] && kill -9 "$p" 2>/dev/null || true; done
  "$tb" down --name "$name" >/dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/run/*.log; do echo "== $f"; tail -5 "$f"; done; exit 1; }
source "$src/tests/integration/two_cloud_run.sh"

"$tb" up --name "$name" --robot-edge-mbit 100 --edge-cloud-mbit 8 --no-cgroups >/dev/null
eval "$("$tb" env --name "$name")"
# The short queue: 3000-byte bucket, 30 KB queue at 4 Mbit/s, both directions. Every
# single message of this run fits in it when it is empty (else resends could never get
# one through); tile batches back to back, with results and heartbeats, overflow it.
ip netns exec "$EDGE_NS" tc qdisc replace dev "${name}ec-e" root tbf rate 4mbit burst 3000 limit 30000
ip netns exec "$CLOUD_NS" tc qdisc replace dev "${name}ec-c" root tbf rate 4mbit burst 3000 limit 30000

# Migration by tile (its batches are the bursts that overflow the queue).
prepare_two_cloud_run "s|^loss_timeout_s = .*|loss_timeout_s = 3|; s|^retransmit_after_s = .*|retransmit_after_s = 0.05|; s|^migrate_by_replay = .*|migrate_by_replay = false|"
run_two_cloud_run
dropped=0
for pair in "$EDGE_NS ${name}ec-e" "$CLOUD_NS ${name}ec-c"; do
  set -- $pair
  d=$(ip netns exec "$1" tc -s qdisc show dev "$2" | awk '/dropped/{gsub(",","",$7); print $7; exit}')
  dropped=$((dropped + ${d:-0}))
done
retrans=$(grep -o '"retransmissions":[0-9]*' "$tmp/run/summary.json" | cut -d: -f2)
echo "tbf dropped $dropped packets on edge-cloud; the edge resent $retrans messages; outputs identical"
[ "$dropped" -gt 0 ] || fail "the tbf queue never overflowed (no loss to recover from)"
[ "${retrans:-0}" -gt 0 ] || fail "no retransmissions"
echo PASS
