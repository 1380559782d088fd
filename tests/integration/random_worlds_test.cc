// The default filter configuration on small random worlds, through the command line:
// fogslam simulate --world random | slam | eval.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "fogslam_io/log_reader.h"
#include "fogslam_io/map_writers.h"
#include "test_util.h"

namespace {

using fogslam_test::JsonNumberField;
using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::RunShell;
using fogslam_test::TempDir;

// The log's odometry as a trajectory: what dead reckoning alone scores.
void WriteOdometryTrajectory(const std::string& log, const std::string& path) {
  auto reader = fogslam_io::OpenLog(log);
  fogslam_io::LaserScan scan;
  std::vector<fogslam_io::TrajectoryRow> rows;
  while (reader->Next(&scan)) rows.push_back({scan.ipc_timestamp, scan.odom});
  fogslam_io::WriteTrajectory(rows, path);
}

// A run diverged when its mean translational relation error exceeds 0.2 m
// (tools/bench-generalise's rule where GMapping's error is not known): about four times a
// good run here, and below what each world's odometry alone scores, so the bound
// separates mapping from dead reckoning.
constexpr double kDivergedM = 0.2;

struct WorldCase {
  int world_seed;
  const char* kind;
};

// Three small worlds (100-200 m routes, 180 beams, a few seconds each to map):
//  29: hall 15.6 m x 13.9 m, 10 m range, odometry +5.0 % distance, +4.5 % turns;
//  35: glass, 2x1 blocks, 111 m loop, 37 m of glass, 17 m range, +1.6 %, -2.4 %;
//   8: long_corridor 61 m x 13.4 m, 35 m range, +4.0 %, -2.4 %.
// (All 180 beams over 180 deg.)
// The filter's defaults: an empty config, as fogslam slam would otherwise pick sim.ini
// (tuned for the office world) for a log whose header says "simulate".
TEST(RandomWorldsTest, DefaultFilterMapsSmallRandomWorldsWithinTheDivergenceBound) {
  TempDir dir;
  ASSERT_EQ(RunShell("printf '[slam]\\n' > " + dir / "defaults.ini").exit_code, 0);
  for (const WorldCase& c :
       {WorldCase{29, "hall"}, WorldCase{35, "glass"}, WorldCase{8, "long_corridor"}}) {
    const std::string k = std::to_string(c.world_seed);
    SCOPED_TRACE("world seed " + k);
    const std::string world = dir / ("w" + k), out = dir / ("r" + k);
    auto r = RunFogslam("simulate --world random --world-seed " + k + " --seed " + k + " --out " +
                        world);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    ASSERT_NE(r.output.find(std::string("world: ") + c.kind + " "), std::string::npos) << r.output;
    r = RunFogslam("slam --log " + world +
                   "/sim.clf --particles 30 --seed 1 --threads 2 --config " + dir / "defaults.ini" +
                   " --out " + out);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const std::string eval = " --log " + world + "/sim.clf --relations " + world +
                             "/sim.relations --config " + dir / "defaults.ini" + " --json";
    r = RunFogslam("eval --traj " + out + "/trajectory.txt" + eval);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const double trans_m = JsonNumberField(r.output, "trans_mean_m");
    EXPECT_LT(trans_m, kDivergedM) << c.kind << ": " << r.output;
    WriteOdometryTrajectory(world + "/sim.clf", dir / "odometry.txt");
    r = RunFogslam("eval --traj " + dir / "odometry.txt" + eval);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_GT(JsonNumberField(r.output, "trans_mean_m"), kDivergedM)
        << "odometry alone must fail the bound: " << r.output;
    EXPECT_FALSE(ReadFile(world + "/world.txt").empty());
  }
}

}  // namespace
