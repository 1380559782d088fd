#!/usr/bin/env bash
# tools/testbed: namespaces, shaped links, cgroups, LCM across a link, link cut/restore,
# rate change, teardown (also after a failing or interrupted `run`), non-root refusal.
# usage: testbed_test.sh SOURCE_DIR FOGSLAM PUBLISHER
set -euo pipefail
src="$1"; fogslam="$2"; publisher="$3"
tb="$src/tools/testbed"
rate="$src/tests/integration/tcp_rate.py"
name="t$(printf '%04x' $((RANDOM % 65536)))"
trap '"$tb" down --name "$name" >/dev/null 2>&1 || true' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# Goodput in Mbit/s from FROM to the address TO of the server's namespace SRV.
measure() {  # SRV FROM TO BYTES PORT
  local out; out="$(mktemp)"
  "$tb" exec --name "$name" "$1" -- "$rate" serve "$5" >"$out" &
  local server=$!
  "$tb" exec --name "$name" "$2" -- "$rate" send "$3" "$5" "$4"
  wait "$server"
  awk '{print $(NF-1)}' "$out"; rm -f "$out"
}
within() {  # VALUE LOW HIGH
  awk -v v="$1" -v lo="$2" -v hi="$3" 'BEGIN{exit !(v >= lo && v <= hi)}'
}

"$tb" up --name "$name" --robot-edge-mbit 40 --edge-cloud-mbit 10
re=$(measure edge robot 10.231.1.2 3000000 5101)
ec=$(measure cloud edge 10.231.2.2 1500000 5102)
echo "robot-edge $re Mbit/s (shaped to 40), edge-cloud $ec Mbit/s (shaped to 10)"
within "$re" 20 44 || fail "robot-edge goodput $re not within [20, 44]"
within "$ec" 5 11 || fail "edge-cloud goodput $ec not within [5, 11]"

# The robot has no route to the cloud: traffic goes through the edge's tier, not IP.
if "$tb" exec --name "$name" robot -- "$rate" send 10.231.2.2 5103 10 2>/dev/null; then
  fail "robot reached the cloud directly"
fi

# cgroups: quotas in proportion 2.4 : 5.2 : 10.4, adding up to 0.8 of the host's cores.
sum=0
for role in robot edge cloud; do
  q=$(cat "/sys/fs/cgroup/cpu/$name-$role/cpu.cfs_quota_us")
  p=$(cat "/sys/fs/cgroup/cpu/$name-$role/cpu.cfs_period_us")
  [ "$p" = "$(cat "/sys/fs/cgroup/cpu/$name-robot/cpu.cfs_period_us")" ] || fail "$role: CFS period $p differs"
  within "$p" 1000 10000 || fail "$role: CFS period $p us (want a few ms)"
  sum=$((sum + q))
done
within "$sum" $(( $(nproc) * p * 8 / 10 - 10 )) $(( $(nproc) * p * 8 / 10 + 10 )) || fail "quotas add up to $sum"
robot_q=$(cat "/sys/fs/cgroup/cpu/$name-robot/cpu.cfs_quota_us")
within "$robot_q" $(( $(nproc) * p * 192 / 1800 - 2 )) $(( $(nproc) * p * 192 / 1800 + 2 )) ||
  fail "robot quota $robot_q is not 0.8 x 2.4/18 of the host"
[ "$(cat "/sys/fs/cgroup/cpu/$name-cloud/cpu.shares")" = 1024 ] && [ "$(cat "/sys/fs/cgroup/cpu/$name-robot/cpu.shares")" = 236 ] ||
  fail "cpu.shares not in the quotas' proportion"
[ "$(cat /sys/fs/cgroup/memory/$name-robot/memory.limit_in_bytes)" = $((512 << 20)) ] || fail "robot memory limit"
"$tb" exec --name "$name" robot -- cat /proc/self/cgroup | grep -q "cpu:/$name-robot" || fail "exec did not join the cgroup"
# The command starts in the unthrottled io group; fds 7 and 8 (named in the environment)
# move a thread into the quota group and back.
moves=$("$tb" exec --name "$name" robot -- bash -c '
  grep "^[0-9]*:cpu:" /proc/self/cgroup
  echo "$FOGSLAM_CPU_CGROUP_COMPUTE_FD $FOGSLAM_CPU_CGROUP_IO_FD"
  echo $BASHPID >&7; grep "^[0-9]*:cpu:" /proc/self/cgroup
  echo $BASHPID >&8; grep "^[0-9]*:cpu:" /proc/self/cgroup')
[ "$(echo "$moves" | sed -n 1p | cut -d: -f3)" = "/$name-robot-io" ] || fail "exec did not start in the io group: $moves"
[ "$(echo "$moves" | sed -n 2p)" = "7 8" ] || fail "exec did not pass the cgroup fds: $moves"
[ "$(echo "$moves" | sed -n 3p | cut -d: -f3)" = "/$name-robot" ] || fail "fd 7 did not move into the quota group: $moves"
[ "$(echo "$moves" | sed -n 4p | cut -d: -f3)" = "/$name-robot-io" ] || fail "fd 8 did not move back: $moves"
[ "$(cat "/sys/fs/cgroup/cpu/$name-robot-io/cpu.cfs_quota_us")" = "-1" ] || fail "the io group has a quota"
if [ -d /sys/fs/cgroup/cpuacct ] && [ ! -e /sys/fs/cgroup/cpu/cpuacct.usage ]; then
  "$tb" exec --name "$name" cloud -- cat /proc/self/cgroup | grep -q "cpuacct:/$name-cloud" ||
    fail "exec did not join the cpuacct group"
  before=$(cat "/sys/fs/cgroup/cpuacct/$name-cloud/cpuacct.usage")
  "$tb" exec --name "$name" cloud -- timeout 0.3 sh -c 'while :; do :; done' || true
  after=$(cat "/sys/fs/cgroup/cpuacct/$name-cloud/cpuacct.usage")
  [ "$after" -gt "$before" ] || fail "cpuacct.usage of the cloud did not grow"
fi

# LCM udpm crosses robot-edge (ttl=1, the link's own group), and stops when it is cut.
url='udpm://239.255.231.1:7667?ttl=1'
keyfile="$(mktemp)"  # mode 0600, as a key file must be
trap '"$tb" down --name "$name" >/dev/null 2>&1 || true; rm -f "$keyfile"' EXIT
echo testbed-test-key-0123456789 >"$keyfile"
lcm_rows() {
  # The publisher outlives the monitor, however slowly that starts, then is stopped.
  "$tb" exec --name "$name" edge -- "$publisher" "$url" 60 "$keyfile" >/dev/null 2>&1 &
  local pub=$!
  "$tb" exec --name "$name" robot -- "$fogslam" monitor --lcm-url "$url" --key-file "$keyfile" --duration 2 |
    awk '/^fogslam monitor/{b=""} {b=b $0 "\n"} END{printf "%s", b}' | grep -c "^edge  *edge  *alive" || true
  kill "$pub" 2>/dev/null || true
  wait "$pub" 2>/dev/null || true
}
[ "$(lcm_rows)" = 1 ] || fail "LCM did not cross robot-edge"
"$tb" link --name "$name" robot-edge down
[ "$(lcm_rows)" = 0 ] || fail "LCM crossed a cut link"
"$tb" link --name "$name" robot-edge up
[ "$(lcm_rows)" = 1 ] || fail "LCM did not come back after the link was restored"

# tc change lowers the rate mid-run.
"$tb" set --name "$name" edge-cloud 4
ec2=$(measure cloud edge 10.231.2.2 600000 5104)
echo "edge-cloud after 'set 4': $ec2 Mbit/s"
within "$ec2" 2 4.4 || fail "edge-cloud goodput $ec2 after set 4"

"$tb" down --name "$name"
ip netns list | grep -q "^$name-" && fail "namespaces left after down"
ls /sys/fs/cgroup/cpu /sys/fs/cgroup/cpuacct /sys/fs/cgroup/memory 2>/dev/null | grep -q "^$name-" && fail "cgroups left after down"

# --cpu-share: the same proportions, adding up to that fraction of the host's cores.
"$tb" up --name "$name" --cpu-share 0.5 >/dev/null 2>&1 || fail "up --cpu-share 0.5 failed"
p=$(cat "/sys/fs/cgroup/cpu/$name-robot/cpu.cfs_period_us")
sum=0
for role in robot edge cloud; do sum=$((sum + $(cat "/sys/fs/cgroup/cpu/$name-$role/cpu.cfs_quota_us"))); done
half=$(( $(nproc) * p / 2 ))
within "$sum" $((half - 10)) $((half + 10)) || fail "--cpu-share 0.5: quotas add up to $sum, want ~$half"
"$tb" down --name "$name"
out=$("$tb" up --name "$name" --cpu-share 1.5 2>&1) && fail "--cpu-share 1.5 accepted"
echo "$out" | grep -q -- "--cpu-share must be a number in \[0.1, 1\]" || fail "bad --cpu-share message: $out"
ip netns list | grep -q "^$name-" && fail "namespaces left after a rejected --cpu-share"

# run: torn down after a failing command and after SIGINT.
"$tb" run --name "$name" -- false && fail "run hid the command's failure"
ip netns list | grep -q "^$name-" && fail "namespaces left after a failed run"
# Job control gives the runner its own process group with SIGINT not ignored, so
# signalling the group is what Ctrl-C in a terminal does.
set -m
"$tb" run --name "$name" -- sleep 30 &
runner=$!
set +m
for _ in $(seq 50); do ip netns list | grep -q "^$name-cloud" && break; sleep 0.1; done
started=$SECONDS
kill -INT -- "-$runner"; wait "$runner" || true
[ $((SECONDS - started)) -lt 10 ] || fail "run did not stop on SIGINT"
ip netns list | grep -q "^$name-" && fail "namespaces left after Ctrl-C"

# Bad input and no root.
out=$("$tb" up --name "$name" --edge-cloud-mbit -3 2>&1 || true)
grep -q "edge-cloud-mbit must be a positive" <<<"$out" || fail "negative rate accepted: $out"
ip netns list | grep -q "^$name-" && fail "namespaces left after a refused up"
out=$(setpriv --reuid 65534 --regid 65534 --clear-groups "$tb" up --name "$name" 2>&1 || true)
grep -q "needs root" <<<"$out" || fail "no clear message without root: $out"
echo "PASS: testbed"
