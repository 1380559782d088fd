#!/usr/bin/env bash
# tools/bench-offload on the testbed (root): the simulated world, 2 particle counts, 20
# processed scans per run. Checks the CSV's columns, that every strategy ran every count
# to the end, that the splits are what each strategy means, that the numbers are sane
# (no timing thresholds), the plot, the summary table, the teardown, and bad input.
# usage: bench_offload_test.sh SOURCE_DIR FOGSLAM
set -euo pipefail
src="$1"; fogslam="$2"
bench="$src/tools/bench-offload"
work="$(mktemp -d)"
name="b$(printf '%04x' $((RANDOM % 65536)))"
trap 'rm -rf "$work"; "$src/tools/testbed" down --name "$name" >/dev/null 2>&1 || true' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$fogslam" simulate --out "$work/world" --seed 3 >/dev/null
"$bench" --dataset "$work/world/sim.clf" --particles 4,12 --max-scans 20 --out "$work/out" \
  --robot-all --name "$name" --fogslam "$fogslam" >"$work/stdout" 2>"$work/stderr" ||
  { cat "$work/stderr"; fail "bench-offload failed"; }
cat "$work/stdout"

ip netns list | grep -q "^$name-" && fail "testbed namespaces left behind"
ls /sys/fs/cgroup/cpu | grep -q "^$name-" && fail "testbed cgroups left behind"
grep -q "^machine: " "$work/stdout" || fail "no machine line in the summary"
grep -q "^scaling: robot 0.21 cores / 512 MB" "$work/stdout" ||
  [ "$(nproc)" != 2 ] || fail "no scaling line in the summary"
[ "$(head -c 8 "$work/out/sim.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] ||
  fail "sim.png is not a PNG"
# sim.txt is the summary as printed: the header and a row per count and strategy.
sed -n '/^fogslam bench-offload: /,$p' "$work/stdout" | cmp -s - "$work/out/sim.txt" ||
  fail "sim.txt is not the printed summary"
[ "$(grep -cE '^ +(4|12) +(static_robot|static_edge|static_cloud|ilp|ilp_nocloud) ' "$work/out/sim.txt")" = 10 ] ||
  fail "sim.txt lacks the table's rows"

python3 - "$work/out/sim.csv" <<'EOF'
import csv, sys
want = ("dataset,particles,policy,mean_block_ms,p95_block_ms,deadline_misses,feasible,"
        "peak_robot_mb,bytes_robot_edge,bytes_edge_cloud").split(",")
rows = list(csv.DictReader(open(sys.argv[1])))
head = open(sys.argv[1]).readline().strip().split(",")
assert head[:len(want)] == want, "CSV columns %s" % head
policies = ["static_robot", "static_edge", "static_cloud", "ilp", "ilp_nocloud"]
got = sorted((r["policy"], int(r["particles"])) for r in rows)
assert got == sorted((p, n) for p in policies for n in (4, 12)), "rows %s" % got
by = {(r["policy"], int(r["particles"])): r for r in rows}
# A tier that failed is the tiers' bug, not the bench's: the bench must say so in the row
# (and not count it feasible). At most one such run is tolerated, loudly.
failed = [(k, r["note"]) for k, r in by.items() if int(r["processed_scans"]) != 20]
for k, note in failed:
    print("WARN: %s at %d particles did not complete: %s" % (k[0], k[1], note))
    assert note, "%s: incomplete run without a note" % (k,)
    assert by[k]["feasible"] == "0", "%s: an incomplete run counted feasible" % (k,)
assert len(failed) <= 1, "%d runs did not complete" % len(failed)
for (pol, n), r in by.items():
    where = "%s at %d particles" % (pol, n)
    assert r["dataset"] == "sim", where
    if int(r["processed_scans"]) != 20:
        continue
    mean, p95 = float(r["mean_block_ms"]), float(r["p95_block_ms"])
    assert 0 < mean < 10000 and 0 < p95 < 10000, "%s: block %s / %s ms" % (where, mean, p95)
    assert 0 <= int(r["deadline_misses"]) <= 20, where
    assert r["feasible"] in ("0", "1"), where
    assert 5 < float(r["peak_robot_mb"]) < 512, "%s: robot peak %s MB" % (where,
                                                                          r["peak_robot_mb"])
    assert int(r["bytes_robot_edge"]) > 20 * 1000, "%s: robot-edge bytes" % where
    for t in ("pr_ms", "pe_ms", "pc_ms"):
        assert 0 < float(r[t]) < 1000, "%s: %s = %s" % (where, t, r[t])
    split = dict(kv.split("=") for kv in r["split"].split())
    split = {k: int(v) for k, v in split.items()}
    assert sum(split.values()) == n, "%s: split %s" % (where, r["split"])
    if pol == "static_robot": assert split["r"] == n, where
    if pol == "static_edge": assert split["e"] == n, where
    if pol == "static_cloud": assert split["c"] == n, where
    if pol == "ilp_nocloud": assert split["c"] == 0, where
    # The link is down from the start: only what the edge tried to send crosses it.
    if pol == "ilp_nocloud":
        assert int(r["bytes_edge_cloud"]) * 10 < int(by[("static_cloud", n)]["bytes_edge_cloud"]), \
            "%s: %s bytes on a cut link" % (where, r["bytes_edge_cloud"])
    # The model: robot-only at 12 particles takes 3x its time at 4.
    if pol == "static_robot" and n == 12:
        m4, m12 = float(by[(pol, 4)]["model_makespan_ms"]), float(r["model_makespan_ms"])
        assert m12 > m4, "robot-only model makespan %s at 12, %s at 4" % (m12, m4)
    assert float(r["loadavg_1m"]) >= 0 and float(r["others_cpu_cores"]) >= 0, where
# The cloud carries the work only when it has particles.
assert int(by[("static_cloud", 12)]["bytes_edge_cloud"]) > int(by[("static_edge", 12)]["bytes_edge_cloud"])
print("csv ok: %d rows" % len(rows))
EOF

# --repeat: every strategy twice, forward then reversed; each row pools its two runs.
"$bench" --dataset "$work/world/sim.clf" --particles 4 --max-scans 10 --out "$work/rep" \
  --policies static_cloud,ilp --repeat 2 --name "$name" --fogslam "$fogslam" \
  >"$work/rep.stdout" 2>"$work/rep.stderr" || { cat "$work/rep.stderr"; fail "--repeat failed"; }
for d in static_cloud-4-r1 static_cloud-4-r2 ilp-4-r1 ilp-4-r2; do
  [ -s "$work/rep/runs/sim/$d/steps.jsonl" ] || fail "--repeat: no run $d"
done
order=$(grep -o "4 particles, [a-z_]* (run [12] of 2)" "$work/rep.stderr" | tr '\n' ';')
[ "$order" = "4 particles, static_cloud (run 1 of 2);4 particles, ilp (run 1 of 2);4 particles, ilp (run 2 of 2);4 particles, static_cloud (run 2 of 2);" ] ||
  fail "--repeat: runs not forward then reversed: $order"
python3 - "$work/rep/sim.csv" "$work/rep/runs/sim" <<'EOF'
import csv, json, statistics, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert [r["policy"] for r in rows] == ["static_cloud", "ilp"], rows
for r in rows:
    assert r["repeats"] == "2", r
    runs = []
    for k in (1, 2):
        steps = [json.loads(l) for l in open("%s/%s-4-r%d/steps.jsonl" % (sys.argv[2], r["policy"], k))]
        runs.append([1000.0 * s["parallel_block_s"] for s in steps])
    assert int(r["processed_scans"]) == sum(len(x) for x in runs) == 20, r
    pooled = statistics.mean(runs[0] + runs[1])
    assert abs(float(r["mean_block_ms"]) - pooled) < 1e-3, (r["mean_block_ms"], pooled)
    want = " ".join("%.1f" % statistics.mean(x) for x in runs)
    assert r["run_means_ms"] == want, (r["run_means_ms"], want)
print("repeat ok")
EOF
# offload-tables pools the repeats and says when a slower broker placed every scan exactly as
# the best static strategy (here cloud-only is the only static one).
"$src/tools/offload-tables" "$work/rep" --logs sim >"$work/tables.md" || fail "offload-tables failed"
python3 - "$work/tables.md" "$work/rep/runs/sim" "$work/rep/sim.csv" <<'EOF' || fail "offload-tables: wrong speed-up row"
import csv, json, re, sys
text = open(sys.argv[1]).read()
rows = {r["policy"]: r for r in csv.DictReader(open(sys.argv[3]))}
means = {p: float(r["mean_block_ms"]) for p, r in rows.items()}
row = re.search(r"^\| 4 \| cloud ([0-9.]+) / \*\*([0-9.]+)\*\* = ([0-9.]+)×(.*) \|$", text, re.M)
assert row, text
cloud_only = True
for k in (1, 2):
    for line in open("%s/ilp-4-r%d/steps.jsonl" % (sys.argv[2], k)):
        parts = json.loads(line)["particles"]
        cloud_only &= parts.get("cloud", 0) == 4 and sum(parts.values()) == 4
slower = means["static_cloud"] / means["ilp"] < 1.0
mark = row.group(4)
assert ("(slower" in mark) == slower, (row.group(0), slower)
assert ("every scan placed as cloud-only" in mark) == (slower and cloud_only), (row.group(0), cloud_only)
# A slower point says in how many rounds (the k-th runs, back to back) the broker was slower.
pairs = zip(rows["static_cloud"]["run_means_ms"].split(), rows["ilp"]["run_means_ms"].split())
k = sum(1 for c, b in pairs if float(b) > float(c))
assert ("in %d of 2 rounds" % k in mark) == slower, (row.group(0), k)
# ... and the speed-up paired by round with its 95 % t interval (1 degree of freedom).
import math, statistics
lr = [math.log(float(c) / float(b)) for c, b in
      zip(rows["static_cloud"]["run_means_ms"].split(), rows["ilp"]["run_means_ms"].split())]
h = 12.706 * statistics.stdev(lr) / math.sqrt(2)
ci = "paired %.2f×, 95 %% CI %.2f–%.2f" % (math.exp(statistics.mean(lr)),
                                          math.exp(statistics.mean(lr) - h),
                                          math.exp(statistics.mean(lr) + h))
assert (ci in mark) == slower, (row.group(0), ci)
# Placed as cloud-only on every scan: the line under the table compares the runs pair by pair.
import math, statistics
logs_r = [math.log(float(b) / float(c)) for c, b in
          zip(rows["static_cloud"]["run_means_ms"].split(), rows["ilp"]["run_means_ms"].split())]
tie = ("where it placed every scan as the best static strategy does (1 point, 2 runs paired by "
       "round), its run's mean over that strategy's: geometric mean %.3f, sd of one pair's log "
       "ratio %.3f" % (math.exp(statistics.mean(logs_r)), statistics.stdev(logs_r)))
line = [l for l in text.split("\n") if l.startswith("broker slower")]
assert len(line) == 1 and (tie in line[0]) == cloud_only, (line, tie, cloud_only)
print("tables ok:", row.group(0).strip(), "cloud-only placement:", cloud_only)
EOF
# --splice writes the same tables into a document's sections of the same headings, keeping
# its prose; a section that does not fit leaves the document as it was.
cat >"$work/doc.md" <<'EOF'
# Results

## Broker against the best static strategy

Prose kept.

| N | old |
|---|---|
| 4 | 1.00x |

broker slower than the best static strategy on 9 of 9 points

## Robot-only and the deadline (Tres = 100 ms)

| old |
|---|

## Scans right after a plan

| old |

### sim

![sim](results/sim.png)

| old |
|---|

## Reproducing

| untouched |
EOF
cp "$work/doc.md" "$work/doc-short.md"
"$src/tools/offload-tables" "$work/rep" --logs sim --splice "$work/doc.md" || fail "offload-tables --splice failed"
python3 - "$work/doc.md" "$work/tables.md" <<'EOF' || fail "offload-tables --splice: wrong document"
import sys
doc, tables = open(sys.argv[1]).read(), open(sys.argv[2]).read()
tool = [l for l in tables.split("\n") if l.startswith("|")]
mine = [l for l in doc.split("\n") if l.startswith("|")]
assert mine == tool + ["| untouched |"], (mine, tool)
for kept in ("# Results", "Prose kept.", "## Robot-only and the deadline (Tres = 100 ms)",
             "![sim](results/sim.png)", "## Reproducing"):
    assert kept in doc, kept
slower = [l for l in tables.split("\n") if l.startswith("broker slower")]
assert slower and slower[0] in doc and "9 of 9" not in doc, doc
print("splice ok")
EOF
sed -i '/^## Scans right after a plan/,/^### sim/{/^| old |$/d}' "$work/doc-short.md"
cp "$work/doc-short.md" "$work/doc-short.orig"
out=$("$src/tools/offload-tables" "$work/rep" --logs sim --splice "$work/doc-short.md" 2>&1) &&
  fail "--splice accepted a section with no table"
echo "$out" | grep -q "section '## Scans right after a plan' (line [0-9]*) holds 0 table(s), the tool writes 1" ||
  fail "--splice: unexpected error: $out"
cmp -s "$work/doc-short.md" "$work/doc-short.orig" || fail "--splice changed a document it refused"
out=$("$bench" --dataset "$work/world/sim.clf" --particles 4 --repeat 0 --out "$work/bad" \
  --name "$name" --fogslam "$fogslam" 2>&1 || true)
grep -q -- "--repeat must be >= 1" <<<"$out" || fail "bad --repeat not named: $out"
out=$("$bench" --dataset "$work/world/sim.clf" --particles 4 --threads 2,0,4 --out "$work/bad" \
  --name "$name" --fogslam "$fogslam" 2>&1 || true)
grep -q -- "--threads: expected three counts" <<<"$out" || fail "bad --threads not named: $out"

# Bad input: a clear error, no testbed made.
out=$("$bench" --dataset "$work/world/sim.clf" --particles 4,x --out "$work/bad" --name "$name" \
  --fogslam "$fogslam" 2>&1 || true)
grep -q "particles" <<<"$out" || fail "bad --particles not named: $out"
out=$("$bench" --dataset "$work/nope.clf" --particles 4 --out "$work/bad" --name "$name" \
  --fogslam "$fogslam" 2>&1 || true)
grep -q "no such file" <<<"$out" || fail "missing dataset not named: $out"
ip netns list | grep -q "^$name-" && fail "namespaces left after bad input"
echo "PASS: bench-offload"
