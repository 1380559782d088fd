#include "fogslam_io/simulator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::TempDir;

const char* const kFiles[] = {"sim.clf",   "truth.txt",  "sim.relations",
                              "world.pgm", "world.yaml", "world.txt"};

std::string Fact(const World& w, const std::string& key) {
  for (const auto& [k, v] : w.facts)
    if (k == key) return v;
  ADD_FAILURE() << "no fact " << key;
  return "";
}

// Small random worlds (found by drawing): a hall with 180 beams over 240 deg and 1341
// scans, a 180-beam long corridor with 1366 scans, a 180-beam glass corridor grid.
constexpr uint64_t kHallSeed = 12, kLongCorridorSeed = 8, kGlassSeed = 35;

TEST(SimulatorTest, SameSeedGivesIdenticalFilesDifferentSeedDifferentLog) {
  TempDir dir;
  for (const char* run : {"a --seed 7", "b --seed 7", "c --seed 8"}) {
    const std::string name(run, 1);
    const auto r = RunFogslam("simulate --out " + (dir / name) + std::string(run + 1));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  for (const char* f : kFiles) {
    const std::string a = ReadFile(dir / "a/" + f);
    ASSERT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == ReadFile(dir / "b/" + f)) << f << " differs under the same seed";
  }
  EXPECT_FALSE(ReadFile(dir / "a/sim.clf") == ReadFile(dir / "c/sim.clf"))
      << "a different seed must change the noise";
  // The route and the world do not depend on the seed, only the noise does.
  EXPECT_TRUE(ReadFile(dir / "a/truth.txt") == ReadFile(dir / "c/truth.txt"));
  // Nothing but the outputs (no temporaries).
  size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "a")) {
    (void)e;
    ++n;
  }
  EXPECT_EQ(n, std::size(kFiles));
}

TEST(SimulatorTest, LogReadsBackThroughTheCarmenReader) {
  TempDir dir;
  SimulatorOptions o;
  o.seed = 3;
  const auto run = Simulate(o);
  WriteSimulation(run, o, BuildOfficeWorld(o.resolution_m), dir.path());
  // A few minutes at 5 Hz, a loop of ~96 m plus a room.
  EXPECT_GT(run.scans.size(), 1000u);
  EXPECT_LT(run.scans.size(), 2000u);
  EXPECT_GT(run.path_length_m, 105.0);
  EXPECT_LT(run.path_length_m, 130.0);
  EXPECT_GT(run.max_range_beams, 300u) << "long corridors must give no-return beams";

  auto reader = OpenLog(dir / "sim.clf");
  LaserScan s;
  size_t i = 0, no_return = 0;
  while (reader->Next(&s)) {
    ASSERT_LT(i, run.scans.size());
    const LaserScan& want = run.scans[i];
    ASSERT_EQ(s.ranges_m.size(), 180u);
    EXPECT_NEAR(s.ipc_timestamp, want.ipc_timestamp, 1e-6);
    EXPECT_NEAR(s.odom.x, want.odom.x, 1e-6);
    EXPECT_NEAR(s.odom.y, want.odom.y, 1e-6);
    EXPECT_NEAR(NormalizeAngle(s.odom.theta - want.odom.theta), 0.0, 1e-6);
    EXPECT_NEAR(s.angle_min_rad, -M_PI / 2, 1e-12);
    EXPECT_NEAR(s.angle_increment_rad, M_PI / 180, 1e-12);
    EXPECT_DOUBLE_EQ(s.max_range_m, 30.0);
    for (size_t b = 0; b < 180; ++b) {
      ASSERT_EQ(s.valid[b], want.valid[b]) << "scan " << i << " beam " << b;
      if (want.valid[b]) EXPECT_NEAR(s.ranges_m[b], want.ranges_m[b], 6e-4);
      no_return += !s.valid[b];
    }
    ++i;
  }
  EXPECT_EQ(i, run.scans.size());
  EXPECT_EQ(no_return, run.max_range_beams);
  EXPECT_DOUBLE_EQ(reader->info().front_laser_max_m, 30.0);
}

TEST(SimulatorTest, RouteStaysInFreeSpaceClosesTheLoopAndEntersARoom) {
  SimulatorOptions o;
  const auto world = BuildOfficeWorld(o.resolution_m);
  const auto run = Simulate(o);
  ASSERT_EQ(run.truth.size(), run.scans.size());
  bool in_room = false;
  for (const auto& row : run.truth) {
    // 0.3 m clearance all round.
    for (int k = 0; k < 16; ++k) {
      const double a = k * M_PI / 8;
      const float v = world.getPos(row.pose.x + 0.3 * std::cos(a), row.pose.y + 0.3 * std::sin(a));
      ASSERT_GT(v, 0.9f) << "robot too close to a wall at " << row.pose.x << "," << row.pose.y;
    }
    in_room |= row.pose.x > 6.5 && row.pose.x < 13.5 && row.pose.y > 7.0 && row.pose.y < 11.5;
  }
  EXPECT_TRUE(in_room);
  // Back at the start after the lap.
  const Pose2D& start = run.truth.front().pose;
  bool returned = false;
  for (size_t i = run.truth.size() / 2; i < run.truth.size(); ++i)
    returned |= std::hypot(run.truth[i].pose.x - start.x, run.truth[i].pose.y - start.y) < 0.2;
  EXPECT_TRUE(returned);
  // Relations: sequential ones and loop closures (endpoints > 60 s apart), all matching
  // the truth, all endpoints scan timestamps.
  std::set<double> stamps;
  for (const auto& r : run.truth) stamps.insert(r.ipc_timestamp);
  size_t loops = 0;
  for (const auto& r : run.relations) {
    ASSERT_TRUE(stamps.count(r.t1) && stamps.count(r.t2));
    loops += r.t2 - r.t1 > 60.0;
  }
  EXPECT_GT(run.relations.size(), 200u);
  EXPECT_GE(loops, 5u);
}

TEST(SimulatorTest, HitsFromTheTruePoseLandOnWallsOfTheWorld) {
  SimulatorOptions o;
  o.laser_offset_x_m = 0.2;  // also checks the laser offset is applied
  const auto world = BuildOfficeWorld(o.resolution_m);
  const auto run = Simulate(o);
  size_t hits = 0, on_wall = 0, no_return_in_free_space = 0, no_return = 0;
  for (size_t k = 0; k < run.scans.size(); k += 25) {
    const LaserScan& s = run.scans[k];
    const Pose2D laser = Compose(run.truth[k].pose, s.laser_offset);
    for (size_t b = 0; b < s.ranges_m.size(); ++b) {
      const double a = laser.theta + s.angle_min_rad + b * s.angle_increment_rad;
      if (!s.valid[b]) {
        // A no-return beam sees only free space up to the max range (or leaves the
        // map); beams grazing a wall far away may differ from this coarser trace.
        ++no_return;
        bool blocked = false;
        for (double r = 0.1; r < s.max_range_m - 0.1; r += 0.025) {
          const float v = world.getPos(laser.x + r * std::cos(a), laser.y + r * std::sin(a));
          if (v < 0.5f) blocked = true;
          if (v == 0.5f || blocked) break;  // unknown margin: out of the building
        }
        no_return_in_free_space += !blocked;
        continue;
      }
      ++hits;
      // 2 cm beyond the measured range (noise std 1 cm) lies inside an obstacle.
      const double r = s.ranges_m[b] + 0.02;
      on_wall += world.getPos(laser.x + r * std::cos(a), laser.y + r * std::sin(a)) < 0.5f;
    }
  }
  EXPECT_GT(hits, 5000u);
  EXPECT_GT(on_wall, 0.95 * hits) << on_wall << " of " << hits;
  EXPECT_GT(no_return, 10u);
  EXPECT_GE(no_return_in_free_space, 0.8 * no_return)
      << no_return_in_free_space << " of " << no_return;
}

TEST(SimulatorTest, NoiseFreeRangesMatchTheGeometry) {
  SimulatorOptions o;
  o.range_noise_m = 0.0;
  const auto run = Simulate(o);
  // The first scan: robot at (8, 5) facing east in the south corridor, which runs from
  // y = 4 to 6 (wall faces within a cell of y = 4.075 and 5.925). Straight ahead the
  // corridor is 31 m long: no return. Left (+90 deg, beam 90 + 90 = 180 does not exist;
  // beam 179 is at +89 deg) the inner wall; right (beam 0, -90 deg) a door to the south
  // room, whose far wall is at y = 0.
  const LaserScan& s = run.scans.front();
  EXPECT_NEAR(run.truth.front().pose.x, 8.0, 1e-9);
  EXPECT_EQ(s.valid[90], 0);
  EXPECT_FLOAT_EQ(s.ranges_m[90], 30.0f);
  EXPECT_NEAR(s.ranges_m[179] * std::sin(89 * M_PI / 180), 0.925, 0.06);
  EXPECT_NEAR(s.ranges_m[0], 4.925, 0.06);
  // Noise-free ranges repeat exactly under any seed; noisy ones do not.
  SimulatorOptions o2 = o;
  o2.seed = 99;
  EXPECT_EQ(Simulate(o2).scans[10].ranges_m, run.scans[10].ranges_m);
  SimulatorOptions noisy = o2;
  noisy.range_noise_m = 0.01;
  EXPECT_NE(Simulate(noisy).scans[10].ranges_m, run.scans[10].ranges_m);
}

TEST(SimulatorTest, ExactOdometryWithoutDriftOrNoise) {
  SimulatorOptions o;
  o.odom_drift_trans = o.odom_drift_rot = o.odom_drift_curvature_deg_per_m = 0.0;
  o.odom_noise_trans = o.odom_noise_rot = o.odom_noise_rot_deg_per_m = 0.0;
  const auto run = Simulate(o);
  // Odometry starts at 0 and follows the truth exactly, up to its start pose.
  const Pose2D t0 = run.truth.front().pose;
  double worst = 0.0;
  for (size_t i = 0; i < run.scans.size(); ++i) {
    const Pose2D want = Between(t0, run.truth[i].pose);
    worst = std::max(worst, std::hypot(run.scans[i].odom.x - want.x, run.scans[i].odom.y - want.y));
  }
  EXPECT_LT(worst, 1e-9);
  // With the default drift the loop does not close in odometry.
  const auto drifting = Simulate(SimulatorOptions());
  const Pose2D end_truth = Between(t0, drifting.truth.back().pose);
  const Pose2D end_odom = drifting.scans.back().odom;
  EXPECT_GT(std::hypot(end_odom.x - end_truth.x, end_odom.y - end_truth.y), 1.0);
}

TEST(SimulatorTest, MoreLapsMoreLoopClosures) {
  SimulatorOptions one, two;
  one.enter_room = two.enter_room = false;
  two.laps = 2;
  const auto a = Simulate(one), b = Simulate(two);
  auto loops = [](const SimulatedRun& r) {
    size_t n = 0;
    for (const auto& rel : r.relations) n += rel.t2 - rel.t1 > 30.0;
    return n;
  };
  // One lap of the ring's centre line is 2 * (34 + 14) = 96 m.
  EXPECT_NEAR(a.path_length_m, 96.0, 2.0);
  EXPECT_NEAR(b.path_length_m, 192.0, 4.0);
  EXPECT_GT(loops(b), 10 * std::max<size_t>(loops(a), 1));
}

TEST(SimulatorTest, BadOptionsAndFlagsAreErrors) {
  SimulatorOptions o;
  o.laps = 0;
  EXPECT_NE(o.Validate().find("laps"), std::string::npos);
  EXPECT_THROW(Simulate(o), std::invalid_argument);
  o = SimulatorOptions();
  o.range_noise_m = -1.0;
  EXPECT_NE(o.Validate().find("range_noise_m"), std::string::npos);

  TempDir dir;
  auto r = RunFogslam("simulate --out " + (dir / "x") + " --bogus 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown flag '--bogus'"), std::string::npos) << r.output;
  r = RunFogslam("simulate --seed 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--out"), std::string::npos) << r.output;
  r = RunFogslam("simulate --out " + (dir / "x") + " --laps 0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("laps"), std::string::npos) << r.output;
  r = RunFogslam("simulate --out /proc/fogslam-cannot-write");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("/proc/fogslam-cannot-write"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
  r = RunFogslam("simulate --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--odom-drift-rot"), std::string::npos);
}

// --- Random worlds ---------------------------------------------------------------------

TEST(SimulatorTest, RandomWorldSameSeedsGiveIdenticalFilesOtherSeedAnotherWorld) {
  TempDir dir;
  const std::string hall = " --world random --world-seed " + std::to_string(kHallSeed);
  const std::string corridor = " --world random --world-seed " + std::to_string(kLongCorridorSeed);
  for (const std::string run : {"a" + hall, "b" + hall, "c" + corridor}) {
    const auto r =
        RunFogslam("simulate --seed 4 --out " + (dir / run.substr(0, 1)) + run.substr(1));
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(run[0] == 'c' ? "world: long_corridor" : "world: hall"),
              std::string::npos)
        << r.output;
  }
  for (const char* f : kFiles) {
    const std::string a = ReadFile(dir / "a/" + f);
    ASSERT_FALSE(a.empty()) << f;
    EXPECT_TRUE(a == ReadFile(dir / "b/" + f)) << f << " differs under the same seeds";
    if (std::string(f) != "world.yaml")  // the same resolution and origin
      EXPECT_FALSE(a == ReadFile(dir / "c/" + f)) << f << " is the same in another world";
  }
  const std::string txt = ReadFile(dir / "a/world.txt");
  EXPECT_NE(txt.find("kind hall\n"), std::string::npos) << txt;
  EXPECT_NE(txt.find("world_seed 12\n"), std::string::npos) << txt;
  // The log says what the world is, and its field of view (240 deg).
  const std::string clf = ReadFile(dir / "a/sim.clf");
  EXPECT_NE(clf.find("# world kind hall\n"), std::string::npos);
  EXPECT_NE(clf.find("# world fov_deg 240.0\n"), std::string::npos);
  EXPECT_NE(clf.find("PARAM laser_front_laser_fov 240 "), std::string::npos);
  // Another noise seed: the same world and route, other noise.
  ASSERT_EQ(RunFogslam("simulate --seed 5 --out " + (dir / "d") + hall).exit_code, 0);
  EXPECT_TRUE(ReadFile(dir / "a/world.pgm") == ReadFile(dir / "d/world.pgm"));
  EXPECT_TRUE(ReadFile(dir / "a/truth.txt") == ReadFile(dir / "d/truth.txt"));
  EXPECT_FALSE(ReadFile(dir / "a/sim.clf") == ReadFile(dir / "d/sim.clf"));
}

// Over 40 world seeds: every kind, beam count and field of view appears, every drawn
// value lies in its stated range, and every route stays in free space.
TEST(SimulatorTest, RandomWorldsCoverEveryKindAndLaserWithinTheirRanges) {
  std::map<WorldKind, int> kinds;
  std::set<int> beams;
  std::set<double> fovs;
  double min_range = 1e9, max_range = 0, min_loop = 1e9, max_loop = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    SCOPED_TRACE("world seed " + std::to_string(seed));
    SimulatorOptions o;
    const World w = DrawRandomWorld(seed, &o);
    ASSERT_EQ(o.Validate(), "");
    ++kinds[w.kind];
    beams.insert(o.beams);
    fovs.insert(o.fov_deg);
    min_range = std::min(min_range, o.max_range_m);
    max_range = std::max(max_range, o.max_range_m);
    EXPECT_GE(o.max_range_m, 8.0);
    EXPECT_LE(o.max_range_m, 80.0);
    EXPECT_LE(std::fabs(o.odom_drift_trans), 0.05);
    EXPECT_LE(std::fabs(o.odom_drift_rot), 0.05);
    EXPECT_LE(std::fabs(o.odom_drift_curvature_deg_per_m), 1.0);
    EXPECT_GE(o.odom_noise_trans, 0.005);
    EXPECT_LE(o.odom_noise_trans, 0.05);
    EXPECT_GE(o.speed_mps, 0.3);
    EXPECT_LE(o.speed_mps, 1.0);
    EXPECT_GE(o.scan_rate_hz, 5.0);
    EXPECT_LE(o.scan_rate_hz, 10.0);
    EXPECT_EQ(w.has_glass, w.kind == WorldKind::kGlass);
    EXPECT_EQ(Fact(w, "kind"), ToString(w.kind));
    const double loop = std::stod(Fact(w, "loop_length_m"));
    const double route = std::stod(Fact(w, "route_length_m"));
    EXPECT_GE(route, 100.0);
    EXPECT_LE(route, 600.0);
    // Scans: the route at the cruise speed (turns on the spot add a few per cent).
    EXPECT_LE(route / o.speed_mps * o.scan_rate_hz, 6000.0 * 1.001);
    if (w.kind == WorldKind::kCorridors || w.kind == WorldKind::kGlass) {
      EXPECT_GE(loop, 50.0);
      EXPECT_LE(loop, 400.0);
      min_loop = std::min(min_loop, loop);
      max_loop = std::max(max_loop, loop);
    }
    if (w.kind == WorldKind::kLongCorridor) {
      EXPECT_GE(loop, 2 * (30.0 + 6.0));
      EXPECT_LE(loop, 2 * (80.0 + 12.0));
    }
    if (w.kind == WorldKind::kGlass) EXPECT_GT(std::stoi(Fact(w, "glass_walls")), 0);
    // The route: back at its start, and 0.3 m clear of everything all along.
    ASSERT_GE(w.route.size(), 5u);
    EXPECT_LT(std::hypot(w.route.back().x - w.route[0].x, w.route.back().y - w.route[0].y), 1e-9);
    for (size_t k = 1; k < w.route.size(); ++k) {
      const Pose2D& a = w.route[k - 1];
      const Pose2D& b = w.route[k];
      const double len = std::hypot(b.x - a.x, b.y - a.y);
      for (double t = 0; t <= len; t += 0.1) {
        const double x = a.x + (b.x - a.x) * t / len, y = a.y + (b.y - a.y) * t / len;
        for (int i = 0; i < 16; ++i) {
          const double ang = i * M_PI / 8;
          ASSERT_GT(w.map.getPos(x + 0.3 * std::cos(ang), y + 0.3 * std::sin(ang)), 0.9f)
              << "route leg " << k << " too close to a wall at " << x << "," << y;
        }
      }
    }
  }
  for (WorldKind k :
       {WorldKind::kCorridors, WorldKind::kHall, WorldKind::kLongCorridor, WorldKind::kGlass})
    EXPECT_GE(kinds[k], 4) << ToString(k);
  EXPECT_EQ(kinds[WorldKind::kOffice], 0);
  EXPECT_EQ(beams, (std::set<int>{180, 361, 720}));
  EXPECT_EQ(fovs, (std::set<double>{180.0, 240.0, 270.0}));
  // The draws spread over their ranges, not only stay inside them.
  EXPECT_LT(min_range, 12.0);
  EXPECT_GT(max_range, 60.0);
  EXPECT_LT(min_loop, 120.0);
  EXPECT_GT(max_loop, 300.0);
}

// Ray-traced range (5 mm steps) to the first occupied cell of `map` from `laser` along
// bearing `a`, up to max_range_m.
double TraceRange(const mrpt::maps::COccupancyGridMap2D& map, const Pose2D& laser, double a,
                  double max_range_m) {
  double r = 0.0;
  while (r < max_range_m &&
         map.getPos(laser.x + r * std::cos(a), laser.y + r * std::sin(a)) >= 0.5f)
    r += 0.005;
  return r;
}

// A noise-free log of a random world, read back: the reader gives the beams the angles
// the simulator cast them at, for an odd and an even beam count over wide fields of view,
// so the ranges match rays traced from the true laser pose through the true map. (MRPT's
// ray caster ends a ray 0-5 cm beyond the first occupied cell's edge, most often by
// 0-2 cm; the office world's ranges show the same.) Bearings off by 0.4 deg (about half
// the 361-beam step) fit much worse: that is checked too, so the test can tell.
TEST(SimulatorTest, RandomWorldLogReadsBackWithItsFieldOfView) {
  for (const auto& [n, fov_deg] : std::vector<std::pair<int, double>>{{361, 270.0}, {720, 240.0}}) {
    SCOPED_TRACE(std::to_string(n) + " beams over " + std::to_string(fov_deg) + " deg");
    TempDir dir;
    SimulatorOptions o;
    const World w = DrawRandomWorld(kHallSeed, &o);
    o.beams = n;
    o.fov_deg = fov_deg;
    o.range_noise_m = 0.0;
    const auto run = Simulate(o, w);
    WriteSimulation(run, o, w, dir.path());
    auto reader = OpenLog(dir / "sim.clf");
    LaserScan s;
    size_t i = 0, traced = 0, fit = 0, fit_shifted = 0;
    const double fov = fov_deg * M_PI / 180;
    auto fits = [](double measured, double traced) {
      return measured - traced > -0.02 && measured - traced < 0.06;
    };
    while (reader->Next(&s)) {
      ASSERT_LT(i, run.scans.size());
      ASSERT_EQ(s.ranges_m.size(), static_cast<size_t>(n));
      EXPECT_NEAR(s.angle_min_rad, -fov / 2, 1e-12);
      EXPECT_NEAR(s.angle_increment_rad, n % 2 ? fov / (n - 1) : fov / n, 1e-12);
      EXPECT_EQ(s.valid, run.scans[i].valid);
      if (i % 50 == 0) {
        const Pose2D laser = Compose(run.truth[i].pose, s.laser_offset);
        for (int b = 0; b < n; ++b) {
          if (!s.valid[b]) continue;
          const double a = laser.theta + s.angle_min_rad + b * s.angle_increment_rad;
          ++traced;
          fit += fits(s.ranges_m[b], TraceRange(w.map, laser, a, o.max_range_m));
          fit_shifted +=
              fits(s.ranges_m[b], TraceRange(w.map, laser, a + 0.4 * M_PI / 180, o.max_range_m));
        }
      }
      ++i;
    }
    EXPECT_EQ(i, run.scans.size());
    EXPECT_GT(traced, 2000u);
    EXPECT_GT(fit, 0.93 * traced) << fit << " of " << traced;
    EXPECT_LT(fit_shifted, fit - 0.1 * traced) << fit_shifted << " vs " << fit << " of " << traced;
    EXPECT_NEAR(reader->info().front_laser_fov_rad, fov, 1e-12);
  }
}

// Glass returns nothing: the beams that end on glass are exactly those that hit
// something in the same world with the glass made ordinary wall, and they end on glass.
TEST(SimulatorTest, GlassGivesNoReturnBeams) {
  SimulatorOptions o;
  const World glass = DrawRandomWorld(kGlassSeed, &o);
  ASSERT_EQ(glass.kind, WorldKind::kGlass);
  o.range_noise_m = 0.0;
  World opaque = glass;
  opaque.has_glass = false;
  const auto run = Simulate(o, glass);
  const auto solid = Simulate(o, opaque);
  ASSERT_EQ(run.scans.size(), solid.scans.size());
  EXPECT_EQ(solid.glass_beams, 0u);
  size_t lost = 0, gained = 0, on_glass = 0;
  for (size_t k = 0; k < run.scans.size(); ++k) {
    const LaserScan& g = run.scans[k];
    const LaserScan& s = solid.scans[k];
    const Pose2D laser = Compose(run.truth[k].pose, g.laser_offset);
    for (size_t b = 0; b < g.valid.size(); ++b) {
      gained += g.valid[b] && !s.valid[b];
      if (!(s.valid[b] && !g.valid[b])) continue;
      ++lost;
      EXPECT_EQ(g.ranges_m[b], static_cast<float>(o.max_range_m));
      // Where the opaque world's beam ended: a wall in the map, free in the glass view.
      const double a = laser.theta + g.angle_min_rad + b * g.angle_increment_rad;
      const double r = s.ranges_m[b] + 0.02;
      const double x = laser.x + r * std::cos(a), y = laser.y + r * std::sin(a);
      on_glass += glass.map.getPos(x, y) < 0.5f && glass.glass_view.getPos(x, y) > 0.5f;
    }
  }
  EXPECT_EQ(gained, 0u);
  EXPECT_EQ(lost, run.glass_beams);
  EXPECT_GT(run.glass_beams, 5000u);
  EXPECT_EQ(run.max_range_beams, solid.max_range_beams + run.glass_beams);
  EXPECT_GT(on_glass, 0.95 * lost) << on_glass << " of " << lost;
}

TEST(SimulatorTest, BadRandomWorldOptionsAndFlagsAreErrors) {
  SimulatorOptions o;
  o.fov_deg = 5.0;
  EXPECT_NE(o.Validate().find("fov_deg"), std::string::npos);
  o.fov_deg = 400.0;
  EXPECT_NE(o.Validate().find("fov_deg"), std::string::npos);
  EXPECT_THROW(Simulate(o), std::invalid_argument);

  TempDir dir;
  auto r = RunFogslam("simulate --out " + (dir / "x") + " --world maze");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--world must be office or random"), std::string::npos) << r.output;
  r = RunFogslam("simulate --out " + (dir / "x") + " --world random --laps 2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--laps"), std::string::npos) << r.output;
  r = RunFogslam("simulate --out " + (dir / "x") + " --world-seed 3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--world-seed applies to --world random"), std::string::npos) << r.output;
  r = RunFogslam("simulate --out " + (dir / "x") + " --world random --world-seed -1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--world-seed must be >= 0"), std::string::npos) << r.output;
  r = RunFogslam("simulate --out " + (dir / "x") + " --world random --fov-deg 720");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("fov_deg"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x"));
  // Robot flags given with a random world replace what it drew; the plan stays.
  r = RunFogslam("simulate --out " + (dir / "y") + " --world random --world-seed " +
                 std::to_string(kHallSeed) + " --beams 90 --fov-deg 200");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string txt = ReadFile(dir / "y/world.txt");
  EXPECT_NE(txt.find("beams 90\n"), std::string::npos) << txt;
  EXPECT_NE(txt.find("fov_deg 200.0\n"), std::string::npos) << txt;
  EXPECT_NE(txt.find("kind hall\n"), std::string::npos) << txt;
}

}  // namespace
}  // namespace fogslam_io
