// `fogslam offload` end to end through the real binary: usage errors, solve on the
// documented example instance and on bad instances, and the bench's JSON rows.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "fogslam_offload/json.h"
#include "fogslam_offload/model.h"
#include "fogslam_offload/solver.h"
#include "test_util.h"

namespace fogslam_offload {
namespace {

using fogslam_test::CommandResult;
using fogslam_test::RunFogslam;

// The first ```json block of docs/offload.md: the documented example must keep working.
std::string DocumentedInstance() {
  const char* src = std::getenv("FOGSLAM_SOURCE_DIR");
  EXPECT_NE(src, nullptr) << "FOGSLAM_SOURCE_DIR not set";
  if (src == nullptr) return "";
  const std::string doc = fogslam_test::ReadFile(std::string(src) + "/docs/offload.md");
  const auto begin = doc.find("```json\n");
  EXPECT_NE(begin, std::string::npos) << "no ```json block in docs/offload.md";
  if (begin == std::string::npos) return "";
  const auto end = doc.find("```", begin + 8);
  return doc.substr(begin + 8, end - begin - 8);
}

std::string WriteFile(const fogslam_test::TempDir& dir, const std::string& name,
                      const std::string& text) {
  const std::string path = dir / name;
  std::ofstream(path) << text;
  return path;
}

TEST(OffloadCliTest, HelpAndUsageErrors) {
  for (const char* args : {"offload --help", "offload solve --help", "offload bench --help"}) {
    const CommandResult r = RunFogslam(args);
    EXPECT_EQ(r.exit_code, 0) << args << ": " << r.output;
    EXPECT_NE(r.output.find("usage: fogslam offload"), std::string::npos)
        << args << ": " << r.output;
  }
  for (const char* args : {"offload --no-such-flag 3", "offload solve --no-such-flag 3",
                           "offload bench --no-such-flag 3"}) {
    const CommandResult r = RunFogslam(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.output;
    EXPECT_NE(r.output.find("unknown flag '--no-such-flag'"), std::string::npos)
        << args << ": " << r.output;
  }
  CommandResult r = RunFogslam("offload");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing subcommand"), std::string::npos) << r.output;
  r = RunFogslam("offload frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown offload subcommand 'frobnicate'"), std::string::npos)
      << r.output;
  r = RunFogslam("offload solve");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing required flag '--instance'"), std::string::npos) << r.output;
  r = RunFogslam("offload bench --instances 0");
  EXPECT_EQ(r.exit_code, 2);
}

TEST(OffloadCliTest, SolvesTheDocumentedExample) {
  const std::string text = DocumentedInstance();
  fogslam_test::TempDir dir;
  const std::string path = WriteFile(dir, "example.json", text);
  const CommandResult r = RunFogslam("offload solve --instance " + path + " 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const JsonValue out = ParseJson(r.output);
  ASSERT_TRUE(out.IsObject());
  // Exactly the result keys of the issue.
  EXPECT_EQ(out.object().size(), 7u);
  for (const char* key :
       {"status", "x", "particles", "objective", "makespan_s", "nodes", "solve_us"}) {
    EXPECT_EQ(out.object().count(key), 1u) << key;
  }
  EXPECT_EQ(out.object().at("status").string_value(), "optimal");
  // The same split and objective as the library.
  const SolveResult lib = Solve(BuildModel(ToOffloadInputs(ParsePaperInputs(text))));
  const auto& x = out.object().at("x").array();
  ASSERT_EQ(x.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(x[k].number(), static_cast<double>(lib.x[k])) << k;
  EXPECT_EQ(out.object().at("particles").number(), static_cast<double>(lib.particles));
  EXPECT_EQ(out.object().at("objective").number(), lib.objective);
  EXPECT_EQ(out.object().at("makespan_s").number(), lib.makespan_s);
  // Every policy is reachable from the command line. In the example the robot's energy
  // budget holds 40 < X_min particles, the cloud's deadline 64: static_robot is
  // infeasible, static_cloud degrades to 64 particles.
  const CommandResult robot =
      RunFogslam("offload solve --policy static_robot --instance " + path + " 2>/dev/null");
  ASSERT_EQ(robot.exit_code, 0) << robot.output;
  EXPECT_NE(robot.output.find("\"status\": \"infeasible\""), std::string::npos) << robot.output;
  const CommandResult cloud =
      RunFogslam("offload solve --policy static_cloud --instance " + path + " 2>/dev/null");
  ASSERT_EQ(cloud.exit_code, 0) << cloud.output;
  EXPECT_NE(cloud.output.find("\"x\": [0, 0, 64], \"particles\": 64"), std::string::npos)
      << cloud.output;
  const CommandResult unknown = RunFogslam("offload solve --policy nope --instance " + path);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.output.find("unknown offload policy 'nope'"), std::string::npos)
      << unknown.output;
}

TEST(OffloadCliTest, InfeasibleInstancePrintsStatus) {
  std::string text = DocumentedInstance();
  const auto pos = text.find("\"Tres\": ");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, text.find(',', pos) - pos, "\"Tres\": 0");
  text.replace(text.find("\"X_min\": "),
               text.find(',', text.find("\"X_min\": ")) - text.find("\"X_min\": "),
               "\"X_min\": null");
  fogslam_test::TempDir dir;
  const CommandResult r =
      RunFogslam("offload solve --instance " + WriteFile(dir, "inf.json", text));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"status\": \"infeasible\", \"x\": null"), std::string::npos)
      << r.output;
}

TEST(OffloadCliTest, BadInstancesNameTheFileAndKey) {
  fogslam_test::TempDir dir;
  std::string text = DocumentedInstance();
  const auto pos = text.find("\"Pe\": ");
  ASSERT_NE(pos, std::string::npos);
  std::string negative = text;
  negative.replace(pos, 6, "\"Pe\": -");
  const std::string bad = WriteFile(dir, "bad.json", negative);
  CommandResult r = RunFogslam("offload solve --instance " + bad);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(bad + ": key \"Pe\" must be >= 0"), std::string::npos) << r.output;
  r = RunFogslam("offload solve --instance " + WriteFile(dir, "trunc.json", text.substr(0, 30)));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("line "), std::string::npos) << r.output;
  r = RunFogslam("offload solve --instance " + (dir / "missing.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("cannot read instance file"), std::string::npos) << r.output;
}

TEST(OffloadCliTest, BenchJsonRows) {
  const CommandResult r = RunFogslam("offload bench --json --instances 3 --repeats 1 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const JsonValue rows = ParseJson(r.output);
  ASSERT_TRUE(rows.IsArray());
  ASSERT_EQ(rows.array().size(), 8u);
  int i = 0;
  for (int k : {3, 8}) {
    for (int x : {10, 120, 1000, 10000}) {
      const auto& row = rows.array()[i++].object();
      EXPECT_EQ(row.size(), 5u);
      EXPECT_EQ(row.at("K").number(), k);
      EXPECT_EQ(row.at("X").number(), x);
      EXPECT_GT(row.at("median_us").number(), 0.0);
      EXPECT_GE(row.at("p99_us").number(), row.at("median_us").number());
      EXPECT_GE(row.at("nodes").number(), 1.0);
    }
  }
  const CommandResult table = RunFogslam("offload bench --instances 2 --repeats 1");
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_NE(table.output.find("machine: "), std::string::npos) << table.output;
  EXPECT_NE(table.output.find("median_us"), std::string::npos) << table.output;
}


TEST(OffloadCliTest, JointBenchRowsAndBadRobotLists) {
  const CommandResult r = RunFogslam("offload bench --robots 1,3 --instances 2 --repeats 1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("machine: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("objective worst_robot, K = 3 tiers per robot"), std::string::npos)
      << r.output;
  // One row per robot count, every solve optimal.
  EXPECT_NE(r.output.find("\n  1   3 "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\n  3   3 "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(" 2/2 "), std::string::npos) << r.output;
  const CommandResult w = RunFogslam("offload bench --robots 2 --weighted --instances 1 --repeats 1");
  ASSERT_EQ(w.exit_code, 0) << w.output;
  EXPECT_NE(w.output.find("objective weighted_sum"), std::string::npos) << w.output;
  CommandResult bad = RunFogslam("offload bench --robots 2,x");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--robots must be a comma-separated list of robot counts, got '2,x'"),
            std::string::npos)
      << bad.output;
  bad = RunFogslam("offload bench --robots 0");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("robots must be in [1, 64], got 0"), std::string::npos) << bad.output;
  bad = RunFogslam("offload bench --robots 2 --tiers 1");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("tiers must be in [2, 16], got 1"), std::string::npos) << bad.output;
  bad = RunFogslam("offload bench --robots 2 --json");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.output.find("--json is not available with --robots"), std::string::npos)
      << bad.output;
}

}  // namespace
}  // namespace fogslam_offload
