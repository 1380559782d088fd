// `fogslam convert` end to end through the real binary.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "fogslam_io/log_reader.h"
#include "test_util.h"

namespace {

using fogslam_test::RunFogslam;
using fogslam_test::TempDir;

TEST(ConvertCommand, ConvertsTheSimulatedWorld) {
  TempDir dir;
  ASSERT_EQ(RunFogslam("simulate --out " + (dir / "sim")).exit_code, 0);
  const auto r = RunFogslam("convert --log " + (dir / "sim/sim.clf") + " --bag " +
                            (dir / "sim.bag") + " --max-scans 50");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("converted 50 scans"), std::string::npos) << r.output;
  const auto inspect = RunFogslam("inspect --log " + (dir / "sim.bag"));
  ASSERT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("format:           bag"), std::string::npos) << inspect.output;
  EXPECT_NE(inspect.output.find("scans:            50"), std::string::npos) << inspect.output;
  struct stat st;
  ASSERT_EQ(::stat((dir / "sim.bag").c_str(), &st), 0);
  EXPECT_NE(st.st_mode & S_IRGRP, 0u) << "the bag keeps the umask's mode, not mkstemp's 0600";
}

std::vector<fogslam_io::Pose2D> Odometry(const std::string& path,
                                         const fogslam_io::ReaderOptions& options = {}) {
  auto log = fogslam_io::OpenLog(path, options);
  std::vector<fogslam_io::Pose2D> out;
  fogslam_io::LaserScan s;
  while (log->Next(&s)) out.push_back(s.odom);
  return out;
}

// The bag carries the odometry `fogslam slam` would see: read through the config's
// [reader] (here a 0.5 s odometry lead), not as the log was written.
TEST(ConvertCommand, ReadsTheLogAsTheConfigsReaderSays) {
  TempDir dir;
  ASSERT_EQ(RunFogslam("simulate --out " + (dir / "sim")).exit_code, 0);
  std::ofstream(dir / "lead.ini") << "[reader]\nodometry_lead_s = 0.5\n";
  std::ofstream(dir / "plain.ini") << "[slam]\nparticles = 30\n";
  const std::string log = dir / "sim/sim.clf";
  auto r = RunFogslam("convert --log " + log + " --bag " + (dir / "lead.bag") +
                      " --max-scans 40 --config " + (dir / "lead.ini"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("odometry lead 0.500 s"), std::string::npos) << r.output;
  r = RunFogslam("convert --log " + log + " --bag " + (dir / "plain.bag") +
                 " --max-scans 40 --config " + (dir / "plain.ini"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  fogslam_io::ReaderOptions lead;
  lead.odometry_lead_s = 0.5;
  const auto want = Odometry(log, lead), plain_log = Odometry(log);
  const auto got = Odometry(dir / "lead.bag"), plain = Odometry(dir / "plain.bag");
  ASSERT_EQ(got.size(), 40u);
  ASSERT_EQ(plain.size(), 40u);
  double moved = 0.0;
  for (size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i].x, want[i].x, 1e-6) << "scan " << i;
    EXPECT_NEAR(got[i].y, want[i].y, 1e-6) << "scan " << i;
    EXPECT_NEAR(std::remainder(got[i].theta - want[i].theta, 2 * M_PI), 0.0, 1e-6) << i;
    EXPECT_NEAR(plain[i].x, plain_log[i].x, 1e-6) << "scan " << i;
    moved = std::max(moved, std::hypot(got[i].x - plain[i].x, got[i].y - plain[i].y));
  }
  EXPECT_GT(moved, 0.01) << "the lead must change the odometry the bag carries";
  r = RunFogslam("convert --log " + log + " --bag " + (dir / "x.bag") + " --config " +
                 (dir / "missing.ini"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("missing.ini"), std::string::npos) << r.output;
}

TEST(ConvertCommand, BadInputIsNamed) {
  TempDir dir;
  auto r = RunFogslam("convert --log " + (dir / "missing.clf") + " --bag " + (dir / "x.bag"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("missing.clf"), std::string::npos) << r.output;
  r = RunFogslam("convert --log a.clf --bag b.bag --max-scans -3");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("max_scans"), std::string::npos) << r.output;
  r = RunFogslam("convert --log a.clf");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--bag"), std::string::npos) << r.output;
}

}  // namespace
