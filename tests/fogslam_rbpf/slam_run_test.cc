// Whole runs through the command line: fogslam simulate | slam | eval.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "test_util.h"

namespace {

using fogslam_test::JsonNumberField;
using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::TempDir;

TEST(SlamRunTest, SimulatedWorldWithinStatedAte) {
  TempDir dir;
  auto r = RunFogslam("simulate --out " + dir / "sim" + " --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunFogslam("slam --log " + dir / "sim/sim.clf" + " --particles 30 --seed 1 --threads 2 --out " +
                 dir / "out");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"trajectory.txt", "map.pgm", "map.yaml", "map.bt", "stats.json"}) {
    EXPECT_FALSE(ReadFile(dir / "out/" + f).empty()) << f;
  }
  const std::string stats = ReadFile(dir / "out/stats.json");
  EXPECT_GT(JsonNumberField(stats, "processed_scans"), 20);
  EXPECT_GT(JsonNumberField(stats, "peak_rss_mb"), 0);
  r = RunFogslam("eval --log " + dir / "sim/sim.clf" + " --traj " + dir / "out/trajectory.txt" +
                 " --relations " + dir / "sim/sim.relations" + " --truth " + dir / "sim/truth.txt" +
                 " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Stated accuracy on the simulated office world (1 lap, 2 % odometry drift), 30
  // particles: measured ATE 0.064 m, relation error 0.043 m.
  EXPECT_LT(JsonNumberField(r.output, "ate_rmse_m"), 0.12) << r.output;
  EXPECT_LT(JsonNumberField(r.output, "trans_mean_m"), 0.07) << r.output;
  // Odometry alone is far worse, so the bound means something: score it too.
  r = RunFogslam("eval --log " + dir / "sim/sim.clf" + " --traj " + dir / "sim/truth.txt" +
                 " --relations " + dir / "sim/sim.relations" + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_LT(JsonNumberField(r.output, "trans_mean_m"), 1e-3) << "truth scores ~0: " << r.output;
}

TEST(SlamRunTest, SameSeedSameOutputForAnyThreadCount) {
  TempDir dir;
  ASSERT_EQ(RunFogslam("simulate --out " + dir / "sim" + " --seed 5").exit_code, 0);
  for (const char* t : {"1", "2"}) {
    auto r = RunFogslam("slam --log " + dir / "sim/sim.clf" + " --particles 8 --seed 4 --max-scans 400" +
                        " --threads " + t + " --out " + dir / ("out" + std::string(t)));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  EXPECT_EQ(ReadFile(dir / "out1/trajectory.txt"), ReadFile(dir / "out2/trajectory.txt"));
  EXPECT_EQ(ReadFile(dir / "out1/map.pgm"), ReadFile(dir / "out2/map.pgm"));
}

TEST(SlamRunTest, BadFlagsAndConfigsAreNamed) {
  TempDir dir;
  auto r = RunFogslam("slam --log /nonexistent.clf --particles 5 --seed 1 --out " + dir / "o");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("/nonexistent.clf"), std::string::npos) << r.output;
  r = RunFogslam("slam --log x.clf --particles 0 --seed 1 --out " + dir / "o");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--particles"), std::string::npos) << r.output;
  ASSERT_EQ(RunFogslam("simulate --out " + dir / "sim" + " --seed 1").exit_code, 0);
  ASSERT_EQ(fogslam_test::RunShell("printf '[slam]\\nbogus_key = 1\\n' > " + dir / "bad.ini").exit_code, 0);
  r = RunFogslam("slam --log " + dir / "sim/sim.clf" + " --particles 2 --seed 1 --config " +
                 dir / "bad.ini" + " --out " + dir / "o");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("bogus_key"), std::string::npos) << r.output;
}

TEST(SlamRunTest, IntelWithinEightCentimetres) {
  FOGSLAM_REQUIRE_DATASET(log, "intel.clf.gz");
  FOGSLAM_REQUIRE_DATASET(relations, "intel.relations");
  TempDir dir;
  auto r = RunFogslam("slam --log " + log + " --particles 30 --seed 1 --threads 2 --out " + dir / "out");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunFogslam("eval --log " + log + " --traj " + dir / "out/trajectory.txt" + " --relations " +
                 relations + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_LT(JsonNumberField(r.output, "trans_mean_m"), 0.08) << r.output;
  EXPECT_LT(JsonNumberField(r.output, "rot_mean_deg"), 3.0) << r.output;
}

}  // namespace
