#ifndef FOGSLAM_IO_SIMULATOR_H_
#define FOGSLAM_IO_SIMULATOR_H_

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "fogslam_io/evaluator.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_io/types.h"

namespace fogslam_io {

// A simulated robot run through a world: the built-in office (BuildOfficeWorld) or a
// random one (DrawRandomWorld). Every random number comes from std::mt19937_64 engines
// (Gaussians by Box-Muller, not the library's normal_distribution), so a seed gives the
// same files on every platform: `seed` drives the range and odometry noise, a random
// world's own seed its floor plan, route and robot.
struct SimulatorOptions {
  uint64_t seed = 1;
  double resolution_m = 0.05;  // world raster
  int laps = 1;                // times round the ring corridor
  bool enter_room = true;      // after the laps, drive into a room and out again
  double speed_mps = 0.5;      // cruise speed
  double max_turn_rate_radps = 0.8;
  double scan_rate_hz = 5.0;
  // Beam i at -fov/2 + i * step, step = fov/beams for an even count, fov/(beams-1) for
  // an odd one (both ends included): the FLASER convention, which for 180 deg is beam i at
  // -90 + i * 180/beams deg.
  int beams = 180;
  double fov_deg = 180.0;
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

// The kinds of floor plan. kOffice is the built-in one; the others are drawn by
// DrawRandomWorld (see there for their parameter ranges).
enum class WorldKind {
  kOffice,
  kCorridors,     // a grid of corridors forming loops, rooms with doors along them, pillars
  kHall,          // one large room with sparse pillars
  kLongCorridor,  // a ring of two long straight corridors with plain walls
  kGlass,         // corridors whose room fronts and facade windows are partly glass
};
const char* ToString(WorldKind kind);  // "office", "corridors", "hall", "long_corridor", "glass"

// A world to drive through: its true map, what the laser sees of it and the route.
struct World {
  WorldKind kind = WorldKind::kOffice;
  // Walls, glass, furniture and pillars occupied (MRPT cell value 0), the building's
  // inside free (1), the rest unknown (0.5). Written as world.pgm.
  mrpt::maps::COccupancyGridMap2D map;
  // Glass gives no return: a beam that reaches a glass cell of `map` before any other
  // obstacle is written as no return (max range), as a real laser on glass gives.
  // `glass_view` is `map` with the glass free; used only when has_glass.
  bool has_glass = false;
  mrpt::maps::COccupancyGridMap2D glass_view;
  // Waypoints driven in order; the robot starts at route[0] with heading route[0].theta.
  std::vector<Pose2D> route;
  // What the world is, as (key, value) pairs in a fixed order (world.txt): the kind, the
  // seed, the plan's sizes. WriteSimulation adds the robot's and the run's.
  std::vector<std::pair<std::string, std::string>> facts;
};

// The built-in office (BuildOfficeWorld) with its route: options.laps times round the
// ring, then into a room when options.enter_room.
World OfficeWorld(const SimulatorOptions& options);

// A random world from world_seed, alone deterministic (its own engine, independent of
// options.seed). One of the four random kinds, equally likely:
//  - corridors: a grid of 1-3 x 1-2 blocks between 1.6-3 m corridors, the outer loop
//    50-400 m; along the corridors rooms 3.5-6 m deep and 3-7 m wide, each with a
//    0.9-1.2 m door and mostly a table or cabinet; pillars every 5-15 m along the outer
//    walls; an unknown core in each block.
//  - hall: one room, its short side 12-40 m (and at most 1.6 times the laser's range, so
//    that the middle of the hall sees a wall), its long side up to 2.5 times that and
//    60 m; free-standing 0.3-0.6 m pillars on a jittered 6-12 m lattice, none within
//    0.6 m of the route; pilasters every 4-10 m along the walls.
//  - long_corridor: two straight 30-80 m corridors 6-12 m apart joined at their ends
//    (a 72-184 m loop), 1.6-2.4 m wide, plain walls.
//  - glass: corridors as above, where a drawn 30-60 % of the room fronts and of 2-5 m
//    windows along the outer walls are glass.
// The route starts on the south corridor (hall: 1.5-3 m from the walls), drives the outer
// loop, as many times as it takes to make at least 100 m, then every inner corridor and
// back to the start (hall: across the middle and back along the south wall); corridor
// grids get fewer blocks until it is at most 600 m. The robot it draws replaces these
// fields of *robot: beams (180, 361 or 720), fov_deg (180, 240 or 270), max_range_m
// (8-80, log-uniform), range_noise_m (0.005-0.03), laser_offset_x_m (0-0.3), speed_mps
// (0.3-1.0), scan_rate_hz (5-10; slower, then a faster robot, where the route would
// take over 6000 scans), odom_drift_trans and odom_drift_rot (+-0.05),
// odom_drift_curvature_deg_per_m (+-1), odom_noise_trans and odom_noise_rot
// (0.005-0.05), odom_noise_rot_deg_per_m (0.05-0.5). Other fields (seed, resolution_m,
// start_time_s, ...) are kept; laps and enter_room do not apply.
World DrawRandomWorld(uint64_t world_seed, SimulatorOptions* robot);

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
  size_t max_range_beams = 0;  // beams written as "no return" (glass ones included)
  size_t glass_beams = 0;      // beams that ended on glass
};

// Drives the robot along world.route, ray-casts the scans
// (COccupancyGridMap2D::laserScanSimulator), corrupts odometry and builds the relations.
// Throws std::invalid_argument when options.Validate() fails.
SimulatedRun Simulate(const SimulatorOptions& options, const World& world);
// The office world: Simulate(options, OfficeWorld(options)).
SimulatedRun Simulate(const SimulatorOptions& options);

// Writes dir/sim.clf (CARMEN: header, PARAM robot_front_laser_max and
// robot_frontlaser_offset, PARAM laser_front_laser_fov when the field of view is not 180
// degrees, one FLASER line per scan with the laser pose and the base odometry),
// dir/truth.txt (WriteTrajectory format), dir/sim.relations and dir/world.pgm +
// dir/world.yaml (the true map). Creates dir. Each file is written to a temporary name
// and renamed. Throws std::runtime_error naming the file on failure.
void WriteSimulation(const SimulatedRun& run, const SimulatorOptions& options,
                     const mrpt::maps::COccupancyGridMap2D& world, const std::string& dir);
// The same, and dir/world.txt: WorldFacts, one "key value" line each. A random world's
// facts also head sim.clf as comments.
void WriteSimulation(const SimulatedRun& run, const SimulatorOptions& options, const World& world,
                     const std::string& dir);

// world.facts, then the robot's (laser, speed, scan rate, odometry) from options and the
// run's (scans, path length, no-return and glass beams, relations).
std::vector<std::pair<std::string, std::string>> WorldFacts(const SimulatedRun& run,
                                                            const SimulatorOptions& options,
                                                            const World& world);
// One line for a reader of a bench table: kind, loop, laser, odometry bias.
std::string DescribeWorld(const SimulatorOptions& options, const World& world);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_SIMULATOR_H_
