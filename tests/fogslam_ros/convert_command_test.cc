// `fogslam convert` end to end through the real binary.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <string>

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
