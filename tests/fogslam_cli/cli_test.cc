// Runs the real build/bin/fogslam binary: every subcommand has --help, every subcommand
// rejects an unknown flag with exit code 2 and a message naming it, and a log cut off
// mid-line is mapped up to its last complete line.
#include <gtest/gtest.h>

#include "test_util.h"

namespace {

using fogslam_test::CommandResult;
using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::RunShell;
using fogslam_test::TempDir;

constexpr const char* kSubcommands[] = {"simulate", "slam",    "eval", "inspect", "offload",
                                        "monitor",  "convert", "tier", "run"};

TEST(Cli, TopLevelHelpListsSubcommands) {
  const CommandResult r = RunFogslam("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* s : kSubcommands) EXPECT_NE(r.output.find(s), std::string::npos) << s;
}

TEST(Cli, UnknownSubcommand) {
  const CommandResult r = RunFogslam("frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown subcommand 'frobnicate'"), std::string::npos) << r.output;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* s : kSubcommands) {
    const CommandResult r = RunFogslam(std::string(s) + " --help");
    EXPECT_EQ(r.exit_code, 0) << s << ": " << r.output;
    EXPECT_NE(r.output.find("usage: fogslam"), std::string::npos) << s << ": " << r.output;
  }
}

TEST(Cli, EverySubcommandRejectsUnknownFlags) {
  for (const char* s : kSubcommands) {
    const CommandResult r = RunFogslam(std::string(s) + " --no-such-flag 3");
    EXPECT_EQ(r.exit_code, 2) << s << ": " << r.output;
    EXPECT_NE(r.output.find("--no-such-flag"), std::string::npos) << s << ": " << r.output;
  }
}

// A recording that crashed: `slam` maps it up to its last complete line (the same map as
// the log without the cut line) and warns naming the line; a malformed line in the middle
// is an error naming the line and the field.
TEST(Cli, SlamMapsALogCutOffMidLineUpToItsLastCompleteLine) {
  TempDir dir;
  ASSERT_EQ(RunFogslam("simulate --out " + dir / "sim").exit_code, 0);
  ASSERT_EQ(
      RunShell(
          "cd " + dir.path() + " && head -n 400 sim/sim.clf | tail -n 1 | grep -q '^FLASER' " +
          "&& head -n 399 sim/sim.clf > whole.clf && head -n 400 sim/sim.clf | head -c -100 > " +
          "cut.clf && head -n 400 sim/sim.clf | sed '200s/^\\([A-Z]*\\) [^ ]*/\\1 x/' > bad.clf")
          .exit_code,
      0);
  const CommandResult whole =
      RunFogslam("slam --log " + dir / "whole.clf --particles 5 --seed 1 --out " + dir / "whole");
  ASSERT_EQ(whole.exit_code, 0) << whole.output;
  const CommandResult cut =
      RunFogslam("slam --log " + dir / "cut.clf --particles 5 --seed 1 --out " + dir / "cut");
  ASSERT_EQ(cut.exit_code, 0) << cut.output;
  EXPECT_NE(cut.output.find("warning: " + dir / "cut.clf" +
                            ":400: the last line is cut off (no newline)"),
            std::string::npos)
      << cut.output;
  EXPECT_EQ(ReadFile(dir / "cut/trajectory.txt"), ReadFile(dir / "whole/trajectory.txt"));
  EXPECT_EQ(ReadFile(dir / "cut/map.pgm"), ReadFile(dir / "whole/map.pgm"));
  const CommandResult bad =
      RunFogslam("slam --log " + dir / "bad.clf --particles 5 --seed 1 --out " + dir / "bad");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find(dir / "bad.clf" + ":200: "), std::string::npos) << bad.output;
  EXPECT_NE(bad.output.find("is not a number: 'x'"), std::string::npos) << bad.output;
}

}  // namespace
