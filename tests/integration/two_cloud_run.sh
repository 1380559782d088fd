# Sourced by the testbed tests that run the tiers by hand: the simulated world mapped by
# `fogslam slam` (10 particles, seed 7, 300 scans), and the same run on the testbed's
# tiers (the robot, the edge, two clouds, static_cloud), whose outputs must be slam's byte
# for byte. The caller defines fogslam, tb, name, tmp, the array pids, fail, and the
# testbed's ROBOT_EDGE_LCM_URL and EDGE_CLOUD_LCM_URL.

# Maps the world into $tmp/slam and writes the tier configs into $tmp/run as
# `fogslam run` writes them (a one-scan run in the robot's namespace), pointed at the
# testbed's links, with the sed expression $1 applied to every one.
prepare_two_cloud_run() {
  local common=$1
  "$fogslam" simulate --out "$tmp/sim" >/dev/null
  "$fogslam" slam --log "$tmp/sim/sim.clf" --particles 10 --seed 7 --threads 1 --max-scans 300 \
    --out "$tmp/slam" >/dev/null
  "$tb" exec --name "$name" robot -- "$fogslam" run --log "$tmp/sim/sim.clf" --particles 10 \
    --seed 7 --max-scans 1 --policy static_cloud --clouds 2 --out "$tmp/gen" >/dev/null
  mkdir -p "$tmp/run"
  sed "$common; s|^url = .*|url = $ROBOT_EDGE_LCM_URL|; s|^max_scans = .*|max_scans = 300|" \
    "$tmp/gen/tiers/robot.conf" >"$tmp/run/robot.conf"
  sed "$common; s|^url = .*|url = $ROBOT_EDGE_LCM_URL|; s|^cloud_url = .*|cloud_url = $EDGE_CLOUD_LCM_URL|; s|^out_dir = .*|out_dir = $tmp/run|" \
    "$tmp/gen/tiers/edge.conf" >"$tmp/run/edge.conf"
  grep -q "^cloud_workers = cloud-1,cloud-2$" "$tmp/run/edge.conf" || fail "edge.conf: cloud_workers"
  local c
  for c in cloud-1 cloud-2; do
    sed "$common; s|^url = .*|url = $EDGE_CLOUD_LCM_URL|" "$tmp/gen/tiers/$c.conf" >"$tmp/run/$c.conf"
  done
}

# Starts the clouds and the robot in the background, runs the edge (at most 240 s) and
# checks that its outputs are slam's.
run_two_cloud_run() {
  local c f
  for c in cloud-1 cloud-2; do
    "$tb" exec --name "$name" cloud -- "$fogslam" tier --role cloud --config "$tmp/run/$c.conf" \
      >"$tmp/run/$c.log" 2>&1 &
    pids+=($!)
  done
  "$tb" exec --name "$name" robot -- "$fogslam" tier --role robot --config "$tmp/run/robot.conf" \
    >"$tmp/run/robot.log" 2>&1 &
  pids+=($!)
  timeout 240 "$tb" exec --name "$name" edge -- "$fogslam" tier --role edge --config "$tmp/run/edge.conf" \
    >"$tmp/run/edge.log" 2>&1 || fail "the edge failed"
  for f in trajectory.txt map.pgm map.yaml map.bt map.png; do
    cmp -s "$tmp/slam/$f" "$tmp/run/$f" || fail "$f differs from fogslam slam's"
  done
}
