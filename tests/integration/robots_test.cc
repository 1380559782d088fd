// Several robots as real processes over LCM (udpm on loopback inside a private network
// namespace): `fogslam run --log L1 --log L2` runs one robot per log, one edge and the
// clouds serving both, and each robot's outputs are byte for byte those of its own
// `fogslam slam` run with the same seed and particle count, whatever the other robot does.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "fogslam_io/picture.h"
#include "test_util.h"

namespace {

using fogslam_test::ExpectSameOutputs;
using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::RunShell;
using fogslam_test::TempDir;

constexpr int kScans = 300;
constexpr int kParticles = 10;

class RobotsTest : public ::testing::Test {
 protected:
  // Two office runs with different noise (simulate --seed 1 and 2), and a short log: the
  // second one's first 150 scans. fogslam slam on each, seed 7.
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    for (const char* seed : {"1", "2"}) {
      const auto sim = RunFogslam("simulate --seed " + std::string(seed) + " --out " +
                                  (*dir_ / ("sim" + std::string(seed))));
      ASSERT_EQ(sim.exit_code, 0) << sim.output;
    }
    const auto cut = RunShell("awk '/^FLASER/{n++} n<=150' " + Log(2) + " > " + ShortLog());
    ASSERT_EQ(cut.exit_code, 0) << cut.output;
    for (const std::string& log : {Log(1), Log(2), ShortLog()}) {
      const auto slam =
          RunFogslam("slam --log " + log + " --particles " + std::to_string(kParticles) +
                     " --seed 7 --threads 1 " + "--max-scans " + std::to_string(kScans) +
                     " --out " + SlamOf(log) + " --no-progress");
      ASSERT_EQ(slam.exit_code, 0) << slam.output;
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Log(int seed) { return *dir_ / ("sim" + std::to_string(seed) + "/sim.clf"); }
  static std::string ShortLog() { return *dir_ / "short.clf"; }
  static std::string SlamOf(const std::string& log) {
    return log == ShortLog() ? *dir_ / "slam-short" : log + ".slam";
  }
  static std::string Out(const std::string& name) { return *dir_ / name; }

  static fogslam_test::CommandResult Run(const std::string& name, const std::string& logs,
                                         const std::string& extra, int max_scans = kScans) {
    return RunShell(std::string("timeout 240 ") + std::getenv("FOGSLAM_BIN_DIR") + "/fogslam run " +
                    logs + " --particles " + std::to_string(kParticles) + " --seed 7 --max-scans " +
                    std::to_string(max_scans) + " --out " + Out(name) + " --no-progress " + extra +
                    " 2>&1");
  }

  static TempDir* dir_;
};
TempDir* RobotsTest::dir_ = nullptr;

TEST_F(RobotsTest, TwoRobotsOnTwoLogsEachGiveTheirOwnSingleProcessResult) {
  const auto r = Run("two", "--log " + Log(1) + " --log " + Log(2), "--policy ilp");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(SlamOf(Log(1)), Out("two/robot-1"));
  ExpectSameOutputs(SlamOf(Log(2)), Out("two/robot-2"));
  for (const char* robot : {"robot-1", "robot-2"}) {
    // The robots' brokers decided together, and each robot's run has its own report.
    const std::string decisions = ReadFile(Out("two/") + robot + "/decisions.jsonl");
    EXPECT_NE(decisions.find("\"policy\":\"joint\""), std::string::npos) << decisions;
    EXPECT_EQ(decisions.find("\"policy\":\"ilp\""), std::string::npos) << decisions;
    EXPECT_NE(ReadFile(Out("two/") + robot + "/summary.json").find("processed_scans"),
              std::string::npos);
  }
  // One edge process and one cloud process serve both robots; each robot is a process.
  EXPECT_NE(ReadFile(Out("two/tiers/edge.conf")).find("robots = 2"), std::string::npos);
  EXPECT_NE(ReadFile(Out("two/tiers/cloud.conf")).find("robots = 2"), std::string::npos);
  EXPECT_NE(ReadFile(Out("two/tiers/robot-2.conf")).find("robot_index = 2"), std::string::npos);
}

// The second robot's log ends first: its part of the edge ends and leaves the joint
// decision, the first robot goes on to the end of its own log; two clouds, each robot's
// outputs still its own fogslam slam's.
TEST_F(RobotsTest, ARobotWhoseLogEndsFirstLeavesTheOthersTheirRuns) {
  const auto r =
      Run("short", "--log " + Log(1) + " --log " + ShortLog(), "--policy ilp --clouds 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(SlamOf(Log(1)), Out("short/robot-1"));
  ExpectSameOutputs(SlamOf(ShortLog()), Out("short/robot-2"));
  const std::string a = ReadFile(SlamOf(Log(1)) + "/trajectory.txt");
  const std::string b = ReadFile(SlamOf(ShortLog()) + "/trajectory.txt");
  EXPECT_LT(b.size(), a.size());  // it did end first
}

// The second robot is killed (SIGKILL) mid-run: the edge declares it lost, its part ends
// and leaves the joint decision, and the first robot's run goes on to its end, its outputs
// still its own fogslam slam's. The run fails (a robot failed).
TEST_F(RobotsTest, ARobotKilledMidRunLeavesTheOthersTheirRuns) {
  const std::string whole = Out("slam-whole");
  const auto slam =
      RunFogslam("slam --log " + Log(1) + " --particles " + std::to_string(kParticles) +
                 " --seed 7 --threads 1 --out " + whole + " --no-progress");
  ASSERT_EQ(slam.exit_code, 0) << slam.output;
  const std::string out = Out("killed");
  const auto r = RunShell(
      std::string("timeout 240 ") + std::getenv("FOGSLAM_BIN_DIR") + "/fogslam run --log " +
      Log(1) + " --log " + Log(2) + " --particles " + std::to_string(kParticles) +
      " --seed 7 --policy ilp --no-progress --out " + out + " > " + out + ".log 2>&1 & run=$!; " +
      "for i in $(seq 1200); do [ -s " + out + "/robot-2/steps.jsonl ] && " + "[ $(wc -l < " + out +
      "/robot-2/steps.jsonl) -ge 10 ] && break; sleep 0.05; done; kill -9 $(cat " + out +
      "/tiers/robot-2.pid); wait $run; echo status $?");
  EXPECT_NE(r.output.find("status 1"), std::string::npos) << r.output << ReadFile(out + ".log");
  ExpectSameOutputs(whole, out + "/robot-1");
  const std::string edge = ReadFile(out + "/tiers/edge.log");
  EXPECT_NE(edge.find("the robot is lost"), std::string::npos) << edge;
  // It did not get to the end of its log.
  EXPECT_EQ(RunShell("test -e " + out + "/robot-2/summary.json").exit_code, 1);
}

// Every robot takes the same seed; a static policy places each robot's particles alone.
TEST_F(RobotsTest, TheSameLogTwiceOnTheEdge) {
  const auto r = Run("same", "--log " + Log(1) + " --log " + Log(1), "--policy static_edge");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(SlamOf(Log(1)), Out("same/robot-1"));
  ExpectSameOutputs(SlamOf(Log(1)), Out("same/robot-2"));
  EXPECT_NE(ReadFile(Out("same/robot-2/decisions.jsonl")).find("\"policy\":\"static_edge\""),
            std::string::npos);
}

// The fraction of the free cells of map `a` (map_server YAML) that are free in map `b`,
// over those `b` covers.
double FreeAgreement(const std::string& a_yaml, const std::string& b_yaml) {
  const fogslam_io::MapImage a = fogslam_io::ReadMapYaml(a_yaml),
                             b = fogslam_io::ReadMapYaml(b_yaml);
  int64_t agree = 0, total = 0;
  for (int row = 0; row < a.height; ++row)
    for (int col = 0; col < a.width; ++col) {
      if (a.grey[size_t(row) * a.width + col] != 254) continue;
      const double x = a.origin_x_m + (col + 0.5) * a.resolution_m;
      const double y = a.origin_y_m + (a.height - 1 - row + 0.5) * a.resolution_m;
      const int bc = static_cast<int>(std::floor((x - b.origin_x_m) / b.resolution_m));
      const int br =
          b.height - 1 - static_cast<int>(std::floor((y - b.origin_y_m) / b.resolution_m));
      if (bc < 0 || br < 0 || bc >= b.width || br >= b.height) continue;
      ++total;
      agree += b.grey[size_t(br) * b.width + bc] == 254 ? 1 : 0;
    }
  return total > 0 ? static_cast<double>(agree) / total : 0.0;
}

// One log cut in two overlapping parts, one robot on each, each given its true pose at
// its first scan (the simulator's truth): the edge's merged map lies on the true world.
// Measured: 0.964 of its free cells are free in the world; with the second robot's start
// turned 0.14 rad, 0.926.
TEST_F(RobotsTest, TheMergedMapOfTwoHalvesLiesOnTheWorld) {
  const std::string first = Out("first.clf"), second = Out("second.clf");
  // The first 700 scans; the second part from the 480th on.
  ASSERT_EQ(RunShell("awk '/^FLASER/{n++} n<=700' " + Log(1) + " > " + first).exit_code, 0);
  const auto t = RunShell("awk '/^FLASER/{n++; if (n==480) print $(NF-2)}' " + Log(1));
  ASSERT_EQ(t.exit_code, 0);
  const std::string stamp = t.output.substr(0, t.output.find('\n'));
  ASSERT_EQ(
      RunShell("awk -v t=" + stamp +
               " '/^(FLASER|ODOM)/{ if ($(NF-2)+0 >= t-1e-6) on=1; if (!on) next } {print}' " +
               Log(1) + " > " + second)
          .exit_code,
      0);
  auto truth_at = [](const std::string& awk_test) {
    const auto r = RunShell("awk '" + awk_test + "{print $2\",\"$3\",\"$4; exit}' " +
                            (*dir_ / "sim1/truth.txt"));
    return r.output.substr(0, r.output.find('\n'));
  };
  const std::string p1 = truth_at("NR==1"), p2 = truth_at("$1==" + stamp);
  ASSERT_FALSE(p2.empty());
  const auto r = Run("halves", "--log " + first + " --log " + second,
                     "--policy ilp --start-pose " + p1 + " --start-pose " + p2, 0);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* f : {"merged.pgm", "merged.yaml", "merged.bt", "merged.png"})
    EXPECT_FALSE(ReadFile(Out("halves/") + f).empty()) << f;
  const double agreement = FreeAgreement(Out("halves/merged.yaml"), *dir_ / "sim1/world.yaml");
  std::printf("merged map: %.3f of its free cells free in the world\n", agreement);
  EXPECT_GE(agreement, 0.95);
}

TEST_F(RobotsTest, AStartPosePerLog) {
  const auto r = Run("poses", "--log " + Log(1) + " --log " + Log(2), "--start-pose 0,0,0");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--start-pose"), std::string::npos) << r.output;
}

TEST_F(RobotsTest, AMissingLogIsNamedBeforeAnyTierStarts) {
  const auto r = Run("missing", "--log " + Log(1) + " --log " + Out("nowhere.clf"), "");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("nowhere.clf"), std::string::npos) << r.output;
  EXPECT_EQ(RunShell("test -e " + Out("missing/tiers/edge.conf")).exit_code, 1);
}

}  // namespace
