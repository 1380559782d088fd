#!/usr/bin/env bash
# tools/bench-faults "rate" on the testbed (root): the edge-cloud link drops from 15 to
# 0.25 Mbit/s for 3 s in the middle of a broker run on the simulated world. The broker must
# notice it from its own measurements (a re-decision on drift of the cloud's link, not a
# resampling's) and lose no scan; the fault-free baseline must have the same scans.
# Behaviour only, no timing thresholds: a fixed seed, a 60x slower link. (At 1 Mbit/s this
# run's messages, ~1-2 KB per step, each fit within tbf's burst and are hardly delayed:
# there was nothing to detect, and the test passed or failed by chance.)
# usage: bench_offload_test_rate.sh SOURCE_DIR FOGSLAM
set -euo pipefail
src="$1"; fogslam="$2"
work="$(mktemp -d)"
name="r$(printf '%04x' $((RANDOM % 65536)))"
trap 'rm -rf "$work"; "$src/tools/testbed" down --name "$name" >/dev/null 2>&1 || true' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$fogslam" simulate --out "$work/world" --seed 3 >/dev/null
"$src/tools/bench-faults" --dataset "$work/world/sim.clf" --particles 30 --max-scans 60 \
  --fault-list rate --low-mbit 0.25 --fault-duration-s 3 --stall-timeout-s 30 --name "$name" \
  --fogslam "$fogslam" --out "$work/out" >"$work/stdout" 2>"$work/stderr" ||
  { cat "$work/stderr"; fail "bench-faults failed"; }
cat "$work/stdout"
ip netns list | grep -q "^$name-" && fail "testbed namespaces left behind"
# sim-faults.txt is the table as printed: the header, the baseline's row and the fault's.
sed -n '/^fogslam bench-faults: /,$p' "$work/stdout" | cmp -s - "$work/out/sim-faults.txt" ||
  fail "sim-faults.txt is not the printed table"
grep -qE '^ *baseline +[0-9]+ ' "$work/out/sim-faults.txt" && grep -qE '^ *rate +[0-9]+ ' "$work/out/sim-faults.txt" ||
  fail "sim-faults.txt lacks the baseline's or the fault's row"

python3 - "$work/out/sim-faults.csv" "$work/out/runs/sim/faults-rate-30/summary.json" <<'PY'
import csv, json, sys
rows = {r["fault"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert set(rows) == {"baseline", "rate"}, "rows %s" % sorted(rows)
base, rate = rows["baseline"], rows["rate"]
assert int(base["processed_scans"]) == 60, "baseline: %s scans" % base["processed_scans"]
assert int(rate["processed_scans"]) == 60, "rate: %s scans" % rate["processed_scans"]
assert int(rate["lost_scans"]) == 0, "rate: %s lost scans" % rate["lost_scans"]
summ = json.load(open(sys.argv[2]))
events = summ["events"].split("; ")
drift = [e for e in events if "decision (drift:" in e]
print("drift decisions:", len(drift), drift[:3])
assert rate["detect_s"] != "", "the rate drop was not detected: %s" % rate["note"]
assert float(rate["detect_s"]) >= 0
assert any("cloud" in e.split("):")[0] for e in drift), "no drift of the cloud: %s" % drift
assert int(summ["drift_decisions"]) >= 1
assert summ["broker_model"] == "per_step"
print("rate ok: detected %.2f s after the drop, %d drift decisions (react_s %s: also a "
      "resampling's decision may be the first to give the cloud fewer particles)" % (
          float(rate["detect_s"]), int(summ["drift_decisions"]), rate["react_s"]))
PY
echo "PASS: bench-faults rate"
