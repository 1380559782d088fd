#!/usr/bin/env bash
# Tiers on separate hosts: the edge-cloud link over a routed unicast path. The testbed with
# --routed puts a router namespace (IP forwarding, no multicast routing) between edge and
# cloud, shaped with tbf at 15 Mbit/s; udpm cannot cross it, so the edge-cloud bus is
# LCM's TCP provider (tcpq://) relayed by LCM's own TCPService on the edge, with the same
# HMAC signing and acknowledgements as on udpm. A short run of the simulated world under
# static_cloud with two clouds (every particle on the clouds, families rebalanced between
# them across the link) must complete, the clouds must hold the particles, and the outputs
# must be byte for byte those of `fogslam slam` with the same seed and count.
# usage: tiers_routed_test.sh SOURCE_DIR FOGSLAM
set -euo pipefail
src="$1"; fogslam="$2"
tb="$src/tools/testbed"
probe="$src/tests/integration/routed_probe.py"
rate="$src/tests/integration/tcp_rate.py"
py=/usr/bin/python3
name="r$(printf '%04x' $((RANDOM % 65536)))"
tmp="$(mktemp -d)"
pids=()
cleanup() {
  for p in "${pids[@]:-}"; do [ -n "$p" ] && { kill -9 "$p"; wait "$p"; } 2>/dev/null || true; done
  "$tb" down --name "$name" >/dev/null 2>&1 || true
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; for f in "$tmp"/run/*.log; do [ -e "$f" ] && { echo "== $f"; tail -5 "$f"; }; done; exit 1; }
source "$src/tests/integration/two_cloud_run.sh"

"$tb" up --name "$name" --routed --robot-edge-mbit 100 --edge-cloud-mbit 15 --no-cgroups >/dev/null
eval "$("$tb" env --name "$name")"
[ "${ROUTER_NS:-}" = "$name-router" ] || fail "env: no router namespace"
[ "$EDGE_CLOUD_LCM_URL" = "tcpq://$EDGE_CLOUD_SIDE_ADDR:$TCP_SERVICE_PORT" ] || fail "env: EDGE_CLOUD_LCM_URL"

# Datagrams from SRC_ROLE (address SRC) to DST with a TTL; prints how many of 5 the
# listener in LISTEN_ROLE heard (listen args after).
datagrams() {  # SRC_ROLE SRC DST TTL LISTEN_ROLE LISTEN_ARGS...
  local from="$1" srcaddr="$2" dst="$3" ttl="$4" at="$5"; shift 5
  "$tb" exec --name "$name" "$at" -- "$py" "$probe" listen "$@" >"$tmp/probe.out" &
  local l=$!
  for _ in $(seq 50); do grep -q ready "$tmp/probe.out" 2>/dev/null && break; sleep 0.05; done
  "$tb" exec --name "$name" "$from" -- "$py" "$probe" send "$srcaddr" "$dst" 7790 "$ttl"
  wait "$l"
  awk '/^received/{print $2}' "$tmp/probe.out"
}
# A routed hop: TTL 1 dies at the router, TTL 2 arrives.
[ "$(datagrams edge "$EDGE_CLOUD_SIDE_ADDR" "$CLOUD_ADDR" 1 cloud "$CLOUD_ADDR" 7790)" = 0 ] ||
  fail "a TTL-1 datagram crossed edge-cloud: no router on the path"
[ "$(datagrams edge "$EDGE_CLOUD_SIDE_ADDR" "$CLOUD_ADDR" 2 cloud "$CLOUD_ADDR" 7790)" -gt 0 ] ||
  fail "no unicast datagram crossed the router"
# Multicast crosses the direct robot-edge link (the probe works) but not the router.
[ "$(datagrams robot "$ROBOT_ADDR" 239.255.231.1 8 edge "$EDGE_ROBOT_SIDE_ADDR" 7790 239.255.231.1)" -gt 0 ] ||
  fail "multicast did not cross the direct robot-edge link (the probe is broken)"
[ "$(datagrams edge "$EDGE_CLOUD_SIDE_ADDR" 239.255.231.2 8 cloud "$CLOUD_ADDR" 7790 239.255.231.2)" = 0 ] ||
  fail "multicast crossed the router"
# The path is shaped: TCP goodput edge -> cloud through the router.
"$tb" exec --name "$name" cloud -- "$rate" serve 5104 >"$tmp/rate.out" &
server=$!
sleep 0.3
"$tb" exec --name "$name" edge -- "$rate" send "$CLOUD_ADDR" 5104 2000000
wait "$server"
goodput=$(awk '{print $(NF-1)}' "$tmp/rate.out")
awk -v v="$goodput" 'BEGIN{exit !(v >= 7.5 && v <= 16.5)}' ||
  fail "edge-cloud goodput $goodput Mbit/s through the router, shaped to 15"

# LCM's TCP service on the edge, reached by the clouds through the router.
"$tb" exec --name "$name" edge -- java -cp /usr/share/java/lcm.jar lcm.lcm.TCPService \
  "$TCP_SERVICE_PORT" >"$tmp/tcpservice.log" 2>&1 &
pids+=($!)
for _ in $(seq 300); do
  "$tb" exec --name "$name" cloud -- bash -c "exec 3<>/dev/tcp/$EDGE_CLOUD_SIDE_ADDR/$TCP_SERVICE_PORT" \
    2>/dev/null && break
  sleep 0.1
done
"$tb" exec --name "$name" cloud -- bash -c "exec 3<>/dev/tcp/$EDGE_CLOUD_SIDE_ADDR/$TCP_SERVICE_PORT" \
  2>/dev/null || fail "LCM's TCPService does not accept connections from the cloud"

# Robot-edge udpm, edge-cloud tcpq.
prepare_two_cloud_run "s|^loss_timeout_s = .*|loss_timeout_s = 3|"
grep -q "^cloud_url = tcpq://" "$tmp/run/edge.conf" || fail "edge.conf: cloud_url"
run_two_cloud_run
# Every step ran on the clouds: their particles add up to the run's 10.
"$py" - "$tmp/run/steps.jsonl" <<'PY' || fail "the clouds did not hold the particles"
import json, sys
steps = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
assert len(steps) >= 10, len(steps)
for s in steps[1:]:
    p = s["particles"]
    on_clouds = sum(v for k, v in p.items() if k.startswith("cloud-"))
    assert on_clouds == 10 and all(v == 0 for k, v in p.items() if not k.startswith("cloud-")), s["step"]
print("steps", len(steps), "all particles on the clouds")
PY
# Bytes crossed the router (what the tiers sent each other over tcpq).
fwd=$(ip netns exec "$ROUTER_NS" cat "/sys/class/net/${name}rc-r/statistics/tx_bytes")
[ "$fwd" -gt 100000 ] || fail "only $fwd bytes forwarded to the cloud by the router"
echo "router forwarded $fwd bytes to the cloud; outputs identical"
echo PASS
