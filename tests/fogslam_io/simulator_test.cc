#include "fogslam_io/simulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::TempDir;

const char* const kFiles[] = {"sim.clf", "truth.txt", "sim.relations", "world.pgm", "world.yaml"};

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

}  // namespace
}  // namespace fogslam_io
