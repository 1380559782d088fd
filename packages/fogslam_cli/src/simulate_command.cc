// fogslam simulate: the built-in office world as a CARMEN log with ground truth.
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_io/simulator.h"

namespace fogslam_cli {

int RunSimulate(int argc, char** argv, int first) {
  fogslam_io::SimulatorOptions o;
  std::string out;
  int64_t seed = static_cast<int64_t>(o.seed), laps = o.laps, beams = o.beams;
  bool no_room = false;
  FlagParser flags("fogslam simulate",
                   "Drives a robot through the built-in office world (44 m x 24 m, a ring corridor "
                   "with rooms) and writes DIR/sim.clf (CARMEN FLASER log), DIR/truth.txt "
                   "(ipc_timestamp x y theta per scan), DIR/sim.relations (Kuemmerle relations) "
                   "and DIR/world.pgm/.yaml (the true map). The same seed gives the same files.");
  flags.AddString("out", &out, "output directory (created)", true);
  flags.AddInt("seed", &seed, "random seed (range noise, odometry noise)");
  flags.AddInt("laps", &laps, "times round the ring corridor");
  flags.AddBool("no-room", &no_room, "do not drive into a room after the laps");
  flags.AddDouble("speed-mps", &o.speed_mps, "cruise speed, m/s");
  flags.AddDouble("scan-rate-hz", &o.scan_rate_hz, "laser scans per second");
  flags.AddInt("beams", &beams, "beams per scan over 180 deg");
  flags.AddDouble("max-range-m", &o.max_range_m, "laser max range, m (no return written as this)");
  flags.AddDouble("range-noise-m", &o.range_noise_m, "Gaussian range noise std, m");
  flags.AddDouble("laser-offset-x-m", &o.laser_offset_x_m, "laser ahead of the robot base, m");
  flags.AddDouble("odom-drift-trans", &o.odom_drift_trans,
                  "systematic odometry distance scale error (fraction; 0.02 = 2% too long)");
  flags.AddDouble("odom-drift-rot", &o.odom_drift_rot,
                  "systematic odometry turned-angle scale error (fraction)");
  flags.AddDouble("odom-drift-curvature-deg-per-m", &o.odom_drift_curvature_deg_per_m,
                  "systematic odometry heading drift, deg per metre driven");
  flags.AddDouble("odom-noise-trans", &o.odom_noise_trans,
                  "random odometry translation noise std, fraction of the step length");
  flags.AddDouble("odom-noise-rot", &o.odom_noise_rot,
                  "random odometry rotation noise std, fraction of the turned angle");
  flags.AddDouble("odom-noise-rot-deg-per-m", &o.odom_noise_rot_deg_per_m,
                  "random odometry rotation noise std, deg per metre driven");
  flags.AddDouble("start-time-s", &o.start_time_s, "ipc_timestamp of the first scan, s");
  if (auto code = ParseOrExit(flags, argc, argv, first)) return *code;
  if (seed < 0) {
    std::cerr << "fogslam simulate: error: --seed must be >= 0, got " << seed << "\n";
    return 2;
  }
  o.seed = static_cast<uint64_t>(seed);
  o.laps = static_cast<int>(laps);
  o.beams = static_cast<int>(beams);
  o.enter_room = !no_room;
  if (laps != o.laps || beams != o.beams) o.laps = 0;  // out of int range: let Validate say so
  if (const std::string err = o.Validate(); !err.empty()) {
    std::cerr << "fogslam simulate: error: " << err << "\n";
    return 2;
  }
  const auto run = fogslam_io::Simulate(o);
  fogslam_io::WriteSimulation(run, o, fogslam_io::BuildOfficeWorld(o.resolution_m), out);
  std::printf("simulated %zu scans over %.1f m (%zu relations, %zu no-return beams) -> %s\n",
              run.scans.size(), run.path_length_m, run.relations.size(), run.max_range_beams,
              out.c_str());
  return 0;
}

}  // namespace fogslam_cli
