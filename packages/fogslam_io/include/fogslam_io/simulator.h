#ifndef FOGSLAM_IO_SIMULATOR_H_
#define FOGSLAM_IO_SIMULATOR_H_

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fogslam_io/evaluator.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_io/types.h"

namespace fogslam_io {

// The simulated office world and its robot run. Every random number comes from one
// std::mt19937_64 seeded with `seed` (Gaussians by Box-Muller, not the library's
// normal_distribution), so a seed gives the same files on every platform.
struct SimulatorOptions {
  uint64_t seed = 1;
  double resolution_m = 0.05;  // world raster
  int laps = 1;                // times round the ring corridor
  bool enter_room = true;      // after the laps, drive into a room and out again
  double speed_mps = 0.5;      // cruise speed
  double max_turn_rate_radps = 0.8;
  double scan_rate_hz = 5.0;
  int beams = 180;                // over 180 deg, beam i at -90 + i * 180/beams deg
  double max_range_m = 30.0;      // beyond: "no return", written exactly as max_range_m
  double range_noise_m = 0.01;    // Gaussian std added to every hit
  double laser_offset_x_m = 0.0;  // laser ahead of the base (PARAM robot_frontlaser_offset)
  // Odometry, per scan interval with true increment (dx, dy, dθ), d = |(dx, dy)|:
  // dx' = dx (1 + drift_trans) + N(0, noise_trans d), same for dy;
  // dθ' = dθ (1 + drift_rot) + drift_curvature d + N(0, noise_rot |dθ| + noise_rot_per_m d).
  double odom_drift_trans = 0.02;               // systematic distance scale error
  double odom_drift_rot = 0.02;                 // systematic turned-angle scale error
  double odom_drift_curvature_deg_per_m = 0.1;  // systematic heading drift
  double odom_noise_trans = 0.02;               // random, fraction of step length
  double odom_noise_rot = 0.02;                 // random, fraction of turned angle
  double odom_noise_rot_deg_per_m = 0.2;        // random, per metre driven
  double start_time_s = 1700000000.0;           // ipc_timestamp of the first scan

  // "" when valid, else what is wrong, naming the field and value.
  std::string Validate() const;
};

// The built-in floor plan (44 m x 24 m): a 2 m wide rectangular ring corridor (x 4..40,
// y 4..20; centre line x 5..39, y 5..19), eight rooms inside the ring and twelve
// outside, 1.2 m doors, furniture and pillars. Walls are occupied (MRPT cell value 0),
// everything inside the outer wall free (1), a 1 m margin outside unknown (0.5).
// Deterministic; does not depend on a seed.
mrpt::maps::COccupancyGridMap2D BuildOfficeWorld(double resolution_m = 0.05);

struct SimulatedRun {
  std::vector<LaserScan> scans;      // odom = drifting odometry; laser_offset set
  std::vector<TrajectoryRow> truth;  // true base pose per scan, same timestamps
  std::vector<Relation> relations;   // from the truth: sequential + loop closures
  double path_length_m = 0.0;
  size_t max_range_beams = 0;  // beams written as "no return"
};

// Drives the robot, ray-casts the scans (COccupancyGridMap2D::laserScanSimulator),
// corrupts odometry and builds the relations. Throws std::invalid_argument when
// options.Validate() fails.
SimulatedRun Simulate(const SimulatorOptions& options);

// Writes dir/sim.clf (CARMEN: header, PARAM robot_front_laser_max and
// robot_frontlaser_offset, one FLASER line per scan with the laser pose and the base
// odometry), dir/truth.txt (WriteTrajectory format), dir/sim.relations and dir/world.pgm
// + dir/world.yaml (the true map). Creates dir. Each file is written to a temporary
// name and renamed. Throws std::runtime_error naming the file on failure.
void WriteSimulation(const SimulatedRun& run, const SimulatorOptions& options,
                     const mrpt::maps::COccupancyGridMap2D& world, const std::string& dir);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_SIMULATOR_H_
