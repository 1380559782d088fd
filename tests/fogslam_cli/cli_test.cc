// Runs the real build/bin/fogslam binary: every subcommand has --help, and every
// subcommand rejects an unknown flag with exit code 2 and a message naming it.
#include <gtest/gtest.h>

#include "test_util.h"

namespace {

using fogslam_test::CommandResult;
using fogslam_test::RunFogslam;

constexpr const char* kSubcommands[] = {"simulate", "slam", "eval", "inspect", "offload", "monitor", "convert",
                                         "tier", "run"};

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

}  // namespace
