// fogslam simulate: the built-in office world, or a random one, as a CARMEN log with
// ground truth.
#include <cstdio>
#include <functional>
#include <iostream>
#include <utility>
#include <vector>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_io/simulator.h"

namespace fogslam_cli {

int RunSimulate(int argc, char** argv, int first) {
  fogslam_io::SimulatorOptions given;
  std::string out, world_name = "office";
  int64_t seed = static_cast<int64_t>(given.seed), laps = given.laps, beams = given.beams;
  int64_t world_seed = 1;
  bool no_room = false;
  FlagParser flags(
      "fogslam simulate",
      "Drives a robot through a world and writes DIR/sim.clf (CARMEN FLASER log), "
      "DIR/truth.txt (ipc_timestamp x y theta per scan), DIR/sim.relations (Kuemmerle "
      "relations), DIR/world.pgm/.yaml (the true map) and DIR/world.txt (what the world and "
      "the robot are). --world office: the built-in office (44 m x 24 m, a ring corridor with "
      "rooms). --world random: a floor plan (corridors, hall, long_corridor or glass), route, "
      "laser and odometry drawn from --world-seed; laser, speed, scan-rate and odometry flags "
      "given as well replace what it drew. The same seeds give the same files.");
  flags.AddString("out", &out, "output directory (created)", true);
  flags.AddString("world", &world_name, "office or random");
  flags.AddInt("world-seed", &world_seed,
               "random world: the seed its plan, route and robot come from");
  flags.AddInt("seed", &seed, "random seed (range noise, odometry noise)");
  flags.AddInt("laps", &laps, "office: times round the ring corridor");
  flags.AddBool("no-room", &no_room, "office: do not drive into a room after the laps");
  // The robot: flags a random world also draws (applied over its draw when given).
  flags.AddDouble("speed-mps", &given.speed_mps, "cruise speed, m/s");
  flags.AddDouble("scan-rate-hz", &given.scan_rate_hz, "laser scans per second");
  flags.AddInt("beams", &beams, "beams per scan");
  flags.AddDouble("fov-deg", &given.fov_deg,
                  "laser field of view, deg (beam 0 at -fov/2; written as PARAM "
                  "laser_front_laser_fov when not 180)");
  flags.AddDouble("max-range-m", &given.max_range_m,
                  "laser max range, m (no return written as this)");
  flags.AddDouble("range-noise-m", &given.range_noise_m, "Gaussian range noise std, m");
  flags.AddDouble("laser-offset-x-m", &given.laser_offset_x_m, "laser ahead of the robot base, m");
  flags.AddDouble("odom-drift-trans", &given.odom_drift_trans,
                  "systematic odometry distance scale error (fraction; 0.02 = 2% too long)");
  flags.AddDouble("odom-drift-rot", &given.odom_drift_rot,
                  "systematic odometry turned-angle scale error (fraction)");
  flags.AddDouble("odom-drift-curvature-deg-per-m", &given.odom_drift_curvature_deg_per_m,
                  "systematic odometry heading drift, deg per metre driven");
  flags.AddDouble("odom-noise-trans", &given.odom_noise_trans,
                  "random odometry translation noise std, fraction of the step length");
  flags.AddDouble("odom-noise-rot", &given.odom_noise_rot,
                  "random odometry rotation noise std, fraction of the turned angle");
  flags.AddDouble("odom-noise-rot-deg-per-m", &given.odom_noise_rot_deg_per_m,
                  "random odometry rotation noise std, deg per metre driven");
  flags.AddDouble("start-time-s", &given.start_time_s, "ipc_timestamp of the first scan, s");
  if (auto code = ParseOrExit(flags, argc, argv, first)) return *code;
  auto fail = [](const std::string& what) {
    std::cerr << "fogslam simulate: error: " << what << "\n";
    return 2;
  };
  if (seed < 0) return fail("--seed must be >= 0, got " + std::to_string(seed));
  if (world_seed < 0) return fail("--world-seed must be >= 0, got " + std::to_string(world_seed));
  const bool random = world_name == "random";
  if (!random && world_name != "office")
    return fail("--world must be office or random, got '" + world_name + "'");
  if (random && (flags.IsSet("laps") || flags.IsSet("no-room")))
    return fail("--laps and --no-room apply to --world office only");
  if (!random && flags.IsSet("world-seed"))
    return fail("--world-seed applies to --world random only");
  given.seed = static_cast<uint64_t>(seed);
  given.laps = static_cast<int>(laps);
  given.beams = static_cast<int>(beams);
  given.enter_room = !no_room;
  if (laps != given.laps || beams != given.beams)
    given.laps = 0;  // out of int range: let Validate say so

  fogslam_io::SimulatorOptions o = given;
  fogslam_io::World world;
  if (random) {
    world = fogslam_io::DrawRandomWorld(static_cast<uint64_t>(world_seed), &o);
    // What the command line says about the robot wins over the draw.
    const std::vector<std::pair<const char*, std::function<void()>>> overrides = {
        {"speed-mps", [&] { o.speed_mps = given.speed_mps; }},
        {"scan-rate-hz", [&] { o.scan_rate_hz = given.scan_rate_hz; }},
        {"beams", [&] { o.beams = given.beams; }},
        {"fov-deg", [&] { o.fov_deg = given.fov_deg; }},
        {"max-range-m", [&] { o.max_range_m = given.max_range_m; }},
        {"range-noise-m", [&] { o.range_noise_m = given.range_noise_m; }},
        {"laser-offset-x-m", [&] { o.laser_offset_x_m = given.laser_offset_x_m; }},
        {"odom-drift-trans", [&] { o.odom_drift_trans = given.odom_drift_trans; }},
        {"odom-drift-rot", [&] { o.odom_drift_rot = given.odom_drift_rot; }},
        {"odom-drift-curvature-deg-per-m",
         [&] { o.odom_drift_curvature_deg_per_m = given.odom_drift_curvature_deg_per_m; }},
        {"odom-noise-trans", [&] { o.odom_noise_trans = given.odom_noise_trans; }},
        {"odom-noise-rot", [&] { o.odom_noise_rot = given.odom_noise_rot; }},
        {"odom-noise-rot-deg-per-m",
         [&] { o.odom_noise_rot_deg_per_m = given.odom_noise_rot_deg_per_m; }},
    };
    for (const auto& [name, apply] : overrides)
      if (flags.IsSet(name)) apply();
  }
  if (const std::string err = o.Validate(); !err.empty()) return fail(err);
  if (!random) world = fogslam_io::OfficeWorld(o);
  std::printf("world: %s\n", fogslam_io::DescribeWorld(o, world).c_str());
  const auto run = fogslam_io::Simulate(o, world);
  fogslam_io::WriteSimulation(run, o, world, out);
  std::printf(
      "simulated %zu scans over %.1f m (%zu relations, %zu no-return beams, %zu on glass) -> %s\n",
      run.scans.size(), run.path_length_m, run.relations.size(), run.max_range_beams,
      run.glass_beams, out.c_str());
  return 0;
}

}  // namespace fogslam_cli
