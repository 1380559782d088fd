// Three-tier runs as real processes over LCM (udpm on loopback inside a private network
// namespace): `fogslam run` must give byte for byte what `fogslam slam` gives under every
// policy, with two cloud workers, with lossy links and forged traffic, and must survive a
// cloud killed with SIGKILL.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "fogslam/control_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"
#include "fogslam_tiers/secure_lcm.h"
#include "test_util.h"

namespace {

using fogslam_test::ExpectSameOutputs;
using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::RunShell;
using fogslam_test::TempDir;

constexpr int kSimScans = 300;
constexpr int kParticles = 10;
// The fault tests compare the final error with fault-free runs. A fault changes which
// particles survive from the step it is detected at, which timing decides, so from there it
// acts like another seed, and losing half the particles at a bad moment can lose the best
// hypotheses: measured with 20 particles, fault-free seeds 7-11 give 0.035-0.051 m, a cloud
// silenced past the loss timeout 0.037-0.114 m over five runs, every particle lost 0.065 m.
// So the simulated runs are checked against a bound a broken refill or map would exceed
// (three times the worst fault-free seed), and "within 10 % of a fault-free run" is
// asserted on real data (TiersIntel.CloudKilledAndRestartedOnAnIntelPrefix). With 10
// particles the seeds alone spread 0.034-0.176 m (seeds 7-16), too wide to test against.
constexpr int kFaultParticles = 20;
constexpr int kReferenceSeeds[] = {7, 8, 9, 10, 11};

// A number field of a one-line JSON object ("key":value).
double JsonNumber(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\":(-?[0-9.eE+-]+)");
  std::smatch m;
  if (!std::regex_search(json, m, re)) {
    ADD_FAILURE() << "no number '" << key << "' in " << json;
    return -1.0;
  }
  return std::stod(m[1]);
}

std::vector<std::string> ReadLines(const std::string& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

// The numbers of a flat JSON object field of a one-line object ("field":{"a":1,"b":2.5});
// empty when the field is absent.
std::map<std::string, double> ObjectField(const std::string& line, const std::string& field) {
  std::map<std::string, double> out;
  const size_t at = line.find("\"" + field + "\":{");
  if (at == std::string::npos) return out;
  const std::string body = line.substr(at, line.find('}', at) - at);
  const std::regex kv("\"([^\"]+)\":(-?[0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), kv); it != std::sregex_iterator();
       ++it)
    out[(*it)[1]] = std::stod((*it)[2]);
  return out;
}

bool HasField(const std::string& line, const std::string& field) {
  return line.find("\"" + field + "\":") != std::string::npos;
}

class TiersTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const auto sim = RunFogslam("simulate --out " + (*dir_ / "sim"));
    ASSERT_EQ(sim.exit_code, 0) << sim.output;
    const auto slam = RunFogslam("slam --log " + Log() + " --particles " +
                                 std::to_string(kParticles) + " --seed 7 --threads 1 --max-scans " +
                                 std::to_string(kSimScans) + " --out " + (*dir_ / "slam"));
    ASSERT_EQ(slam.exit_code, 0) << slam.output;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static std::string Log() { return *dir_ / "sim/sim.clf"; }
  static std::string Slam() { return *dir_ / "slam"; }
  static std::string Out(const std::string& name) { return *dir_ / name; }

  // fogslam run on the simulated log; returns its exit code.
  static fogslam_test::CommandResult Run(const std::string& name, const std::string& policy,
                                         const std::string& extra = "") {
    // A hung run fails the test instead of the whole suite (SIGTERM takes its tiers).
    return RunShell(std::string("timeout 180 ") + std::getenv("FOGSLAM_BIN_DIR") +
                    "/fogslam run --log " + Log() + " --particles " + std::to_string(kParticles) +
                    " --seed 7 --max-scans " + std::to_string(kSimScans) + " --policy " + policy +
                    " --out " + Out(name) + " " + extra + " 2>&1");
  }

  static TempDir* dir_;

  // The translational error of the run in `out` is at most three times (+ 5 mm) the worst
  // of the fault-free runs (fogslam slam, kFaultParticles, one thread, whole simulated log)
  // over kReferenceSeeds (made once): see kFaultParticles.
  static void ExpectErrorNearFaultFree(const std::string& out, const char* what) {
    auto error_of = [](const std::string& traj) {
      const auto e = RunFogslam("eval --json --log " + Log() + " --traj " + traj + " --relations " +
                                (*dir_ / "sim/sim.relations"));
      EXPECT_EQ(e.exit_code, 0) << e.output;
      return JsonNumber(e.output, "trans_mean_m");
    };
    static double worst_ref_m = -1.0;
    if (worst_ref_m < 0.0) {
      for (const int seed : kReferenceSeeds) {
        const std::string ref = Out("slam-full-" + std::to_string(seed));
        const auto r =
            RunFogslam("slam --log " + Log() + " --particles " + std::to_string(kFaultParticles) +
                       " --seed " + std::to_string(seed) + " --threads 1 --out " + ref);
        ASSERT_EQ(r.exit_code, 0) << r.output;
        const double m = error_of(ref + "/trajectory.txt");
        std::printf("fault-free, seed %d: %.4f m\n", seed, m);
        worst_ref_m = std::max(worst_ref_m, m);
      }
    }
    const double run_m = error_of(out + "/trajectory.txt");
    std::printf("translational error: fault-free seeds up to %.4f m, %s %.4f m\n", worst_ref_m,
                what, run_m);
    EXPECT_LE(run_m, 3.0 * worst_ref_m + 0.005);
  }

  // In steps.jsonl of the run in `out`: some step lost particles, and cloud-1 stepped
  // particles after that.
  static void ExpectCloudSteppedAfterLoss(const std::string& out, const char* failure) {
    std::ifstream steps(out + "/steps.jsonl");
    bool lost_seen = false, cloud_back = false;
    for (std::string l; std::getline(steps, l);) {
      if (l.find("\"lost_particles\":0") == std::string::npos) lost_seen = true;
      if (lost_seen && l.find("\"compute_s\":{\"cloud-1\"") != std::string::npos) cloud_back = true;
    }
    EXPECT_TRUE(lost_seen);
    EXPECT_TRUE(cloud_back) << failure;
  }

  // The run in `out` resent scans that a returning cloud (its log: `cloud_log` under
  // `out`) had never seen, and every particle migrated in the run was rebuilt by replay:
  // none needed its whole state and tiles.
  static void ExpectRebuiltFromResentScans(const std::string& out, const std::string& cloud_log) {
    const std::string summary = ReadFile(out + "/summary.json");
    const std::string log = ReadFile(out + cloud_log);
    EXPECT_GT(JsonNumber(summary, "history_scans_resent"), 0) << summary;
    EXPECT_EQ(JsonNumber(summary, "history_scans_unavailable"), 0) << summary;
    EXPECT_NE(log.find("asked the edge for"), std::string::npos) << log;
    EXPECT_GT(JsonNumber(summary, "migrations_rebuilt"), 0) << summary;
    EXPECT_EQ(JsonNumber(summary, "migrations_fallback"), 0) << summary << log;
  }
};
TempDir* TiersTest::dir_ = nullptr;

TEST_F(TiersTest, EveryPolicyGivesTheSingleProcessResult) {
  for (const char* policy : {"static_robot", "static_edge", "static_cloud", "ilp"}) {
    const auto r = Run(std::string("run-") + policy, policy);
    ASSERT_EQ(r.exit_code, 0) << policy << ": " << r.output;
    ExpectSameOutputs(Slam(), Out(std::string("run-") + policy));
    const std::string summary = ReadFile(Out(std::string("run-") + policy) + "/summary.json");
    const std::string stats = ReadFile(Slam() + "/stats.json");
    EXPECT_EQ(JsonNumber(summary, "resamplings"), JsonNumber(stats, "resamplings")) << policy;
    EXPECT_EQ(JsonNumber(summary, "processed_scans"), JsonNumber(stats, "processed_scans"));
    // The robot counted the log's steps when it started (battery pacing) and got
    // what it then streamed.
    EXPECT_EQ(JsonNumber(summary, "run_steps_announced"), JsonNumber(stats, "processed_scans"))
        << policy;
    // One steps.jsonl line per processed scan.
    std::ifstream steps(Out(std::string("run-") + policy) + "/steps.jsonl");
    int lines = 0;
    for (std::string l; std::getline(steps, l);) ++lines;
    EXPECT_EQ(lines, JsonNumber(stats, "processed_scans")) << policy;
  }
  // A static policy with one tier of its kind keeps every child where its parent is.
  const std::string robot = ReadFile(Out("run-static_robot") + "/summary.json");
  EXPECT_NE(robot.find("\"robot\":10"), std::string::npos) << robot;
  EXPECT_EQ(JsonNumber(robot, "migrations"), 0);
  // The edge's coordinator and its own worker hand over scans, plans and results
  // in-process: one scan and one result per processed scan at least, when the edge holds
  // every particle.
  const std::string edge = ReadFile(Out("run-static_edge") + "/summary.json");
  EXPECT_GE(JsonNumber(edge, "in_process_messages"), 2 * JsonNumber(edge, "processed_scans"))
      << edge;
  // The edge hears the cloud on the edge-cloud bus directly: the bridge's copy of each of
  // the cloud's results on the robot-edge bus is dropped unread.
  const std::string cloud = ReadFile(Out("run-static_cloud") + "/summary.json");
  EXPECT_GE(JsonNumber(cloud, "relayed_copies_dropped"), JsonNumber(cloud, "processed_scans"))
      << cloud;
  EXPECT_EQ(JsonNumber(cloud, "edge_cloud_publish_failures"), 0) << cloud;
  // A drift re-decision moves particles only for a modelled gain, its moves paid for
  // (decisions.jsonl).
  int drift_decisions = 0;
  for (const std::string& l : ReadLines(Out("run-ilp") + "/decisions.jsonl")) {
    if (l.find("\"trigger\":\"drift\"") == std::string::npos) continue;
    ++drift_decisions;
    if (l.find("\"drift\":\"moved") == std::string::npos) continue;
    EXPECT_GT(JsonNumber(l, "drift_gain_s"), 0.0) << l;
  }
  EXPECT_EQ(drift_decisions,
            JsonNumber(ReadFile(Out("run-ilp") + "/summary.json"), "drift_decisions"));
}

TEST_F(TiersTest, TwoCloudWorkers) {
  // Migration by tile (migrate_by_replay = 0). static_cloud splits the particles between the two
  // clouds; after each resampling the families of one cloud's best particles are rebalanced onto
  // the other: migrations, with only the tiles the receiver lacks.
  {
    std::ofstream links(Out("tiles.links"));
    links << "migrate_by_replay = 0\n";
  }
  const auto r = Run("two-clouds", "static_cloud", "--clouds 2 --links " + Out("tiles.links"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out("two-clouds"));
  const std::string summary = ReadFile(Out("two-clouds") + "/summary.json");
  EXPECT_NE(summary.find("\"cloud-1\":"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"cloud-2\":"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"cloud-1\":0"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"cloud-2\":0"), std::string::npos) << summary;
  EXPECT_GT(JsonNumber(summary, "migrations"), 0) << summary;
  EXPECT_GT(JsonNumber(summary, "migrated_bytes"), 0) << summary;
  EXPECT_GT(JsonNumber(summary, "full_map_bytes_equivalent"), 0) << summary;
}

TEST_F(TiersTest, TwoCloudWorkersMigrateByReplay) {
  // The same run with migrations as trajectories: each migrating particle carries only
  // the ancestry nodes its receiver lacks (siblings none), the receiver rebuilds the map
  // from the scans it holds and checks its digest. Same outputs, far fewer bytes.
  {
    std::ofstream links(Out("replay.links"));
    links << "migrate_by_replay = 1\n";
  }
  const auto r =
      Run("two-clouds-replay", "static_cloud", "--clouds 2 --links " + Out("replay.links"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out("two-clouds-replay"));
  const std::string summary = ReadFile(Out("two-clouds-replay") + "/summary.json");
  EXPECT_GT(JsonNumber(summary, "migrations"), 0) << summary;
  EXPECT_GT(JsonNumber(summary, "migrations_rebuilt"), 0) << summary;
  EXPECT_EQ(JsonNumber(summary, "migrations_fallback"), 0) << summary;
  const std::string tiles = ReadFile(Out("two-clouds") + "/summary.json");
  const double per_replay =
      JsonNumber(summary, "migrated_bytes") / JsonNumber(summary, "migrations");
  const double per_tiles = JsonNumber(tiles, "migrated_bytes") / JsonNumber(tiles, "migrations");
  std::printf("bytes per migration: by tiles %.0f, by replay %.0f\n", per_tiles, per_replay);
  EXPECT_LT(per_replay, 0.5 * per_tiles) << summary;
}

TEST_F(TiersTest, TwoCloudWorkersMigrateByReplayRecomputed) {
  // replay_recompute = 1: only the ids of the steps after the anchor travel and the
  // receiver recomputes them (the default sends their poses). Same outputs, fewer bytes
  // than with the poses.
  {
    std::ofstream links(Out("recompute.links"));
    links << "migrate_by_replay = 1\nreplay_recompute = 1\n";
  }
  const auto r =
      Run("two-clouds-recompute", "static_cloud", "--clouds 2 --links " + Out("recompute.links"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out("two-clouds-recompute"));
  const std::string summary = ReadFile(Out("two-clouds-recompute") + "/summary.json");
  EXPECT_GT(JsonNumber(summary, "migrations_rebuilt"), 0) << summary;
  EXPECT_EQ(JsonNumber(summary, "migrations_fallback"), 0) << summary;
  const std::string poses = ReadFile(Out("two-clouds-replay") + "/summary.json");
  const double per_recompute =
      JsonNumber(summary, "migrated_bytes") / JsonNumber(summary, "migrations");
  const double per_poses = JsonNumber(poses, "migrated_bytes") / JsonNumber(poses, "migrations");
  std::printf("bytes per migration: poses %.0f, recomputed %.0f\n", per_poses, per_recompute);
  EXPECT_LT(per_recompute, per_poses) << summary;
}

// The replay charge's insert fraction is measured at step 5, and the factors learnt from
// measured replay stalls are reported within their clamp.
TEST_F(TiersTest, ReplayChargesAreMeasured) {
  const auto r = Run("replay-charges", "ilp", "");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out("replay-charges"));
  const std::string summary = ReadFile(Out("replay-charges") + "/summary.json");
  EXPECT_NE(summary.find("step 5: replay insert fraction"), std::string::npos) << summary;
  EXPECT_GT(JsonNumber(summary, "replay_insert_fraction"), 0.0) << summary;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(summary, m, std::regex("\"replay_scales\": *\\{([^}]*)\\}")))
      << summary;
  const std::string body = m[1].str();
  const std::regex kv("\"[a-z0-9_-]+\": *([0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), kv); it != std::sregex_iterator();
       ++it) {
    const double v = std::stod((*it)[1].str());
    EXPECT_GE(v, 0.25) << body;
    EXPECT_LE(v, 20.0) << body;
  }
}

// The robot counts the log's steps when it starts and its scans say so (a battery is
// paced over the steps left); the robot's measured energy is in every step.
TEST_F(TiersTest, RunStepsAnnouncedAndTheRobotsEnergyMeasured) {
  const std::string name = "run-steps";
  const auto r = Run(name, "ilp", "");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out(name));
  const std::string summary = ReadFile(Out(name) + "/summary.json");
  const int64_t steps = static_cast<int64_t>(JsonNumber(summary, "processed_scans"));
  EXPECT_EQ(JsonNumber(summary, "run_steps_announced"), steps) << summary;
  // Every step has some energy (idle power over the step at least), and summary.json's
  // total is their sum; likewise the price.
  double energy_j = 0.0, price_usd = 0.0;
  for (const std::string& l : ReadLines(Out(name) + "/steps.jsonl")) {
    const double e = JsonNumber(l, "robot_energy_j");
    EXPECT_GT(e, 0.0) << l;
    energy_j += e;
    price_usd += JsonNumber(l, "price_usd");
  }
  EXPECT_NEAR(JsonNumber(summary, "robot_energy_j"), energy_j, 1e-9 * energy_j + 1e-12);
  EXPECT_GT(price_usd, 0.0);
  EXPECT_NEAR(JsonNumber(summary, "price_usd"), price_usd, 1e-9 * price_usd + 1e-15);
}

TEST_F(TiersTest, ADeadlineNoSplitMeetsShedsParticlesAndSlamReplaysTheCounts) {
  // No split of any count steps in 1 us: from the first resampling on, the broker runs
  // min_particles. fogslam slam, given the run's particle counts, writes the same outputs.
  const std::string links = Out("degrade.links");
  std::ofstream(links) << "broker_deadline_s = 0.000001\n";
  const auto r = Run("degrade", "ilp", "--min-particles 4 --links " + links);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> steps = ReadLines(Out("degrade") + "/steps.jsonl");
  ASSERT_GT(steps.size(), 10u);
  EXPECT_EQ(JsonNumber(steps[0], "particle_count"), kParticles) << steps[0];
  EXPECT_EQ(JsonNumber(steps[1], "particle_count"), kParticles) << steps[1];
  for (size_t i = 2; i < steps.size(); ++i) {
    EXPECT_EQ(JsonNumber(steps[i], "particle_count"), 4) << steps[i];
    double held = 0.0;
    for (const auto& [tier, n] : ObjectField(steps[i], "particles")) held += n;
    EXPECT_EQ(held, 4) << steps[i];
  }
  const std::string decisions = ReadFile(Out("degrade") + "/decisions.jsonl");
  EXPECT_NE(decisions.find("\"degraded\":{\"particles\":4,\"run_particles\":10}"),
            std::string::npos)
      << decisions;
  EXPECT_GT(JsonNumber(ReadFile(Out("degrade") + "/summary.json"), "degraded_decisions"), 0);
  const auto slam = RunFogslam("slam --log " + Log() + " --particles " +
                               std::to_string(kParticles) + " --seed 7 --threads 1 --max-scans " +
                               std::to_string(kSimScans) + " --particle-counts " + Out("degrade") +
                               "/steps.jsonl --out " + Out("degrade-slam"));
  ASSERT_EQ(slam.exit_code, 0) << slam.output;
  ExpectSameOutputs(Out("degrade-slam"), Out("degrade"));
  // Bad counts are refused with the flag named.
  const auto bad = Run("degrade-bad", "ilp", "--min-particles 11");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--min-particles must be in [0, --particles=10], got 11"),
            std::string::npos)
      << bad.output;
  const auto negative = Run("degrade-negative", "ilp", "--min-particles -1");
  EXPECT_EQ(negative.exit_code, 2) << negative.output;
  EXPECT_NE(negative.output.find("got -1"), std::string::npos) << negative.output;
}

TEST_F(TiersTest, NoCloudModel) {
  // static_cloud without a cloud falls back to the broker over the tiers there are.
  const auto r = Run("no-cloud", "static_cloud", "--clouds 0");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out("no-cloud"));
  const std::string summary = ReadFile(Out("no-cloud") + "/summary.json");
  EXPECT_EQ(summary.find("cloud\":"), std::string::npos) << summary;
  EXPECT_NE(summary.find("static_cloud->ilp"), std::string::npos) << summary;
}

TEST_F(TiersTest, CloudUnreachableAtStartGivesTheNoCloudModel) {
  // The tiers of an earlier run, started by hand without their cloud: the edge waits
  // join_wait_s for it, then places every particle on the robot and the edge.
  const std::string from = Out("run-ilp") + "/tiers";
  ASSERT_FALSE(ReadFile(from + "/edge.conf").empty());
  const std::string out = Out("cloudless");
  ASSERT_EQ(RunShell("mkdir -p " + out + " && sed 's|^out_dir = .*|out_dir = " + out +
                     "|; s|^join_wait_s = .*|join_wait_s = 1|' " + from + "/edge.conf > " + out +
                     "/edge.conf")
                .exit_code,
            0);
  const std::string bin = std::getenv("FOGSLAM_BIN_DIR");
  const auto r = RunShell(bin + "/fogslam tier --role robot --config " + from + "/robot.conf > " +
                          out + "/robot.log 2>&1 & " + bin + "/fogslam tier --role edge --config " +
                          out + "/edge.conf > " + out + "/edge.log 2>&1; e=$?; wait; exit $e");
  ASSERT_EQ(r.exit_code, 0) << ReadFile(out + "/edge.log");
  ExpectSameOutputs(Slam(), out);
  const std::string summary = ReadFile(out + "/summary.json");
  EXPECT_NE(summary.find("start: cloud unreachable"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"cloud\":"), std::string::npos) << summary;
}

TEST_F(TiersTest, LossyLinksLoseNothing) {
  // 15 % of the messages every tier receives are dropped before they are looked at;
  // acknowledged resends must make the run identical anyway.
  {
    std::ofstream links(Out("lossy.links"));
    links << "drop_probability = 0.15\nretransmit_after_s = 0.02\n"
             "loss_timeout_s = 2.0\n";
  }
  const auto r = Run("lossy", "ilp", "--links " + Out("lossy.links"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ExpectSameOutputs(Slam(), Out("lossy"));
  const std::string summary = ReadFile(Out("lossy") + "/summary.json");
  EXPECT_GT(JsonNumber(summary, "retransmissions"), 0) << summary;
  EXPECT_EQ(JsonNumber(summary, "tiers_lost"), 0) << summary;
}

// Starts `fogslam run` in the background; returns its pid (the shell's).
pid_t StartRun(const std::string& args, const std::string& log) {
  const char* bin = std::getenv("FOGSLAM_BIN_DIR");
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string cmd =
        "timeout 180 " + std::string(bin) + "/fogslam run " + args + " > " + log + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

int WaitRun(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// Lines in a file (0 when missing).
int Lines(const std::string& path) {
  std::ifstream in(path);
  int n = 0;
  for (std::string l; std::getline(in, l);) ++n;
  return n;
}

bool WaitFor(const std::function<bool()>& done, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return true;
}

TEST_F(TiersTest, ForgedTruncatedAndForeignMessagesAreDropped) {
  const std::string out = Out("attacked");
  const pid_t pid = StartRun("--log " + Log() + " --particles " + std::to_string(kParticles) +
                                 " --seed 7 --max-scans " + std::to_string(kSimScans) +
                                 " --policy ilp --out " + out,
                             Out("attacked.log"));
  ASSERT_TRUE(WaitFor([&] { return Lines(out + "/steps.jsonl") >= 3; }, 60.0));
  const std::string url = fogslam_test::ReadFile(out + "/tiers/url");
  fogslam_tiers::SecureLcmOptions o;
  o.url = url.substr(0, url.find('\n'));
  o.sender = "robot";  // impersonates the robot, without the run's key
  o.key = "not-the-run-key-at-all";
  fogslam_tiers::SecureLcm intruder(o);
  fogslam_tiers::MessageAuthenticator real_key_unknown("guess");
  int sent = 0;
  for (int i = 0; i < 20; ++i) {
    // Foreign key: a plausible scan for the edge and a result claiming every particle.
    fogslam::scan_t s{};
    s.step = 1000 + i;
    s.num_ranges = 1;
    s.ranges = {1.0f};
    s.valid = {1};
    intruder.Publish("FOGSLAM_SCAN", &s);
    fogslam::step_result_t r{};
    r.step = 5 + i;
    intruder.Publish("FOGSLAM_RESULT", &r);
    // Truncated: the same bytes cut short.
    auto bytes = fogslam_tiers::MessageAuthenticator::EncodeMessage(r);
    intruder.raw().publish("FOGSLAM_RESULT", bytes.data(), static_cast<unsigned>(bytes.size() / 2));
    // Garbage on the shutdown channel of the cloud.
    const char junk[] = "shutdown now, please";
    intruder.raw().publish("FOGSLAM_CONTROL_cloud", junk, sizeof(junk));
    sent += 4;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_EQ(WaitRun(pid), 0) << ReadFile(Out("attacked.log"));
  ExpectSameOutputs(Slam(), out);
  const std::string summary = ReadFile(out + "/summary.json");
  // The edge saw 40 messages signed with a foreign key and 20 truncated ones (loopback
  // UDP may lose a few), all refused by their HMAC before decoding; none changed the run.
  EXPECT_GE(JsonNumber(summary, "rejected_bad_hmac"), 45) << summary << " (sent " << sent << ")";
}

TEST_F(TiersTest, CloudKilledMidRunIsReplacedAndRejoins) {
  const std::string out = Out("killed");
  {
    std::ofstream links(Out("kill.links"));
    links << "heartbeat_period_s = 0.05\nloss_timeout_s = 0.3\n";
  }
  // Two clouds under static_cloud: both hold particles, so when cloud-1 goes the
  // survivor's particles refill its slots; once it is back the broker re-solves and
  // gives it particles again.
  const pid_t pid = StartRun("--log " + Log() + " --particles " + std::to_string(kFaultParticles) +
                                 " --seed 7 --clouds 2 --policy static_cloud --links " +
                                 Out("kill.links") + " --out " + out,
                             Out("killed.log"));
  ASSERT_TRUE(WaitFor([&] { return Lines(out + "/steps.jsonl") >= 20; }, 60.0));
  const std::string cloud_pid = ReadFile(out + "/tiers/cloud-1.pid");
  ASSERT_FALSE(cloud_pid.empty());
  ASSERT_EQ(kill(std::stoi(cloud_pid), SIGKILL), 0);
  const auto killed_at = std::chrono::steady_clock::now();
  // Detected: the edge logs the loss.
  ASSERT_TRUE(WaitFor(
      [&] { return ReadFile(out + "/tiers/edge.log").find("cloud-1 lost") != std::string::npos; },
      20.0));
  const double detect_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count();
  std::printf("cloud-1 loss detected after %.3f s (loss_timeout_s 0.3)\n", detect_s);
  // Restart the cloud with its config: it rejoins and gets particles again.
  const std::string bin = std::getenv("FOGSLAM_BIN_DIR");
  const pid_t again = fork();
  if (again == 0) {
    const std::string cmd = bin + "/fogslam tier --role cloud --config " + out +
                            "/tiers/cloud-1.conf > " + out + "/tiers/cloud-restarted.log 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_EQ(WaitRun(pid), 0) << ReadFile(Out("killed.log"));
  // The restarted cloud leaves on the edge's shutdown; never leave it behind.
  int status = 0;
  if (!WaitFor([&] { return waitpid(again, &status, WNOHANG) == again; }, 10.0)) {
    kill(again, SIGKILL);
    waitpid(again, &status, 0);
    ADD_FAILURE() << "the restarted cloud did not exit after the run";
  }
  const std::string summary = ReadFile(out + "/summary.json");
  EXPECT_EQ(JsonNumber(summary, "tiers_lost"), 1) << summary;
  EXPECT_NE(summary.find("cloud-1 joined"), std::string::npos) << summary;
  // After rejoining, the cloud held particles again.
  ExpectCloudSteppedAfterLoss(out, "the restarted cloud never stepped particles");
  // The restarted cloud had no scans: it asked the edge for them and rebuilt the
  // particles it was given from their poses, none from its whole state and tiles.
  ExpectRebuiltFromResentScans(out, "/tiers/cloud-restarted.log");
  ExpectErrorNearFaultFree(out, "cloud killed");
}

TEST_F(TiersTest, CloudSilencedPastTheLossTimeoutResyncsWhenHeardAgain) {
  // A cut link that comes back: cloud-1 is stopped (SIGSTOP: it neither hears nor is
  // heard, and keeps its state) for longer than the loss timeout while the run resamples
  // without it, then resumes with its old particles and plan position. The edge has
  // declared it lost; once heard again it must drop its old state, take the plans made
  // after its return and hold particles again, and the run must complete.
  const std::string out = Out("silenced");
  {
    std::ofstream links(Out("silenced.links"));
    links << "heartbeat_period_s = 0.05\nloss_timeout_s = 0.3\n";
  }
  const pid_t pid = StartRun("--log " + Log() + " --particles " + std::to_string(kFaultParticles) +
                                 " --seed 7 --clouds 2 --policy static_cloud --links " +
                                 Out("silenced.links") + " --out " + out,
                             Out("silenced.log"));
  ASSERT_TRUE(WaitFor([&] { return Lines(out + "/steps.jsonl") >= 20; }, 60.0));
  const std::string cloud_pid = ReadFile(out + "/tiers/cloud-1.pid");
  ASSERT_FALSE(cloud_pid.empty());
  const pid_t cloud = std::stoi(cloud_pid);
  ASSERT_EQ(kill(cloud, SIGSTOP), 0);
  // Never leave it stopped, whatever fails below.
  std::unique_ptr<void, std::function<void(void*)>> resume(
      reinterpret_cast<void*>(1), [cloud](void*) { kill(cloud, SIGCONT); });
  ASSERT_TRUE(WaitFor(
      [&] { return ReadFile(out + "/tiers/edge.log").find("cloud-1 lost") != std::string::npos; },
      20.0));
  // Several steps (each one a resampling: particles are missing) go by without it.
  const int lost_at = Lines(out + "/steps.jsonl");
  ASSERT_TRUE(WaitFor([&] { return Lines(out + "/steps.jsonl") >= lost_at + 5; }, 60.0));
  resume.reset();
  ASSERT_EQ(WaitRun(pid), 0) << ReadFile(Out("silenced.log")) << ReadFile(out + "/tiers/edge.log");
  const std::string summary = ReadFile(out + "/summary.json");
  EXPECT_EQ(JsonNumber(summary, "tiers_lost"), 1) << summary;
  EXPECT_NE(summary.find("cloud-1 joined"), std::string::npos) << summary;
  // After it was heard again, the same (never restarted) cloud stepped particles.
  ExpectCloudSteppedAfterLoss(out, "the returned cloud never stepped particles again");
  // It was told it had been declared lost, and dropped the state it kept.
  const std::string cloud_log = ReadFile(out + "/tiers/cloud-1.log");
  EXPECT_NE(cloud_log.find("the edge had declared this tier lost"), std::string::npos) << cloud_log;
  // The scans that went by while it was silent came again from the edge.
  ExpectRebuiltFromResentScans(out, "/tiers/cloud-1.log");
  ExpectErrorNearFaultFree(out, "cloud silenced");
}

TEST_F(TiersTest, EveryParticleLostIsRefilledFromTheEdgesCopy) {
  // static_cloud with one cloud: every particle is on the cloud. When it is killed the
  // edge rebuilds the best particle from its own copy of the lineages (poses from the
  // step results, scans from the robot) and refills every slot with it; the run goes on
  // without the cloud (the broker falls back to the robot and the edge).
  const std::string out = Out("all-lost");
  {
    std::ofstream links(Out("all-lost.links"));
    links << "heartbeat_period_s = 0.05\nloss_timeout_s = 0.3\n";
  }
  const pid_t pid = StartRun("--log " + Log() + " --particles " + std::to_string(kFaultParticles) +
                                 " --seed 7 --clouds 1 --policy static_cloud --links " +
                                 Out("all-lost.links") + " --out " + out,
                             Out("all-lost.log"));
  ASSERT_TRUE(WaitFor([&] { return Lines(out + "/steps.jsonl") >= 30; }, 60.0));
  const std::string cloud_pid = ReadFile(out + "/tiers/cloud.pid");
  ASSERT_FALSE(cloud_pid.empty());
  ASSERT_EQ(kill(std::stoi(cloud_pid), SIGKILL), 0);
  ASSERT_EQ(WaitRun(pid), 0) << ReadFile(Out("all-lost.log")) << ReadFile(out + "/tiers/edge.log");
  const std::string summary = ReadFile(out + "/summary.json");
  EXPECT_EQ(JsonNumber(summary, "tiers_lost"), 1) << summary;
  EXPECT_NE(summary.find("slots refilled on the edge"), std::string::npos) << summary;
  EXPECT_EQ(summary.find("\"cloud\":"), std::string::npos) << summary;  // not in the final split
  ExpectErrorNearFaultFree(out, "every particle lost");
}

TEST(TiersIntel, FirstScansOfIntelAreIdentical) {
  FOGSLAM_REQUIRE_DATASET(intel, "intel.clf.gz");
  TempDir dir;
  const std::string common = "--log " + intel + " --particles 20 --seed 3 --max-scans 600 --out ";
  const auto slam = RunFogslam("slam " + common + (dir / "slam") + " --threads 1");
  ASSERT_EQ(slam.exit_code, 0) << slam.output;
  for (const char* policy : {"static_edge", "ilp"}) {
    const auto run = RunFogslam("run " + common + (dir / policy) + " --policy " + policy);
    ASSERT_EQ(run.exit_code, 0) << run.output;
    ExpectSameOutputs(dir / "slam", dir / policy);
  }
}

TEST(TiersKillian, TheRobotReadsTheLogAsSlamDoes) {
  // mit-killian.ini has a [reader] section (odometry_lead_s: its odometry runs 0.63 s
  // ahead of its laser). The robot tier must read the log with it, as fogslam slam does,
  // or the tiers step other odometry and the outputs differ.
  FOGSLAM_REQUIRE_DATASET(killian, "mit-killian.reconstructed.clf.gz");
  TempDir dir;
  const std::string common = "--log " + killian + " --particles 10 --seed 1 --max-scans 400 --out ";
  const auto slam = RunFogslam("slam " + common + (dir / "slam") + " --threads 1");
  ASSERT_EQ(slam.exit_code, 0) << slam.output;
  const auto run = RunFogslam("run " + common + (dir / "run") + " --policy ilp");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  ExpectSameOutputs(dir / "slam", dir / "run");
}

TEST(TiersIntel, CloudKilledAndRestartedOnAnIntelPrefix) {
  // The first 5000 scans of intel (about 350 processed), two clouds under static_cloud:
  // cloud-1 is SIGKILLed at step 100 and restarted once the edge declares it lost. The
  // run completes, the cloud rejoins and steps particles again, and the final relation
  // error is within 10 % of the fault-free run's (fogslam slam, the same arguments).
  FOGSLAM_REQUIRE_DATASET(intel, "intel.clf.gz");
  const std::string relations = fogslam_test::DatasetPath("intel.relations");
  ASSERT_FALSE(relations.empty()) << "intel.relations missing";
  TempDir dir;
  const std::string common = "--log " + intel + " --particles 30 --seed 1 --max-scans 5000";
  const auto slam = RunFogslam("slam " + common + " --out " + (dir / "slam"));
  ASSERT_EQ(slam.exit_code, 0) << slam.output;
  const std::string out = dir / "killed";
  {
    std::ofstream links(dir / "kill.links");
    links << "heartbeat_period_s = 0.05\nloss_timeout_s = 0.3\n";
  }
  const pid_t pid = StartRun(common + " --clouds 2 --policy static_cloud --links " +
                                 (dir / "kill.links") + " --out " + out,
                             dir / "killed.log");
  ASSERT_TRUE(WaitFor([&] { return Lines(out + "/steps.jsonl") >= 100; }, 120.0));
  const std::string cloud_pid = ReadFile(out + "/tiers/cloud-1.pid");
  ASSERT_FALSE(cloud_pid.empty());
  ASSERT_EQ(kill(std::stoi(cloud_pid), SIGKILL), 0);
  const auto killed_at = std::chrono::steady_clock::now();
  ASSERT_TRUE(WaitFor(
      [&] { return ReadFile(out + "/tiers/edge.log").find("cloud-1 lost") != std::string::npos; },
      20.0));
  std::printf("cloud-1 loss detected after %.3f s (loss_timeout_s 0.3)\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - killed_at).count());
  const pid_t again = fork();
  if (again == 0) {
    const std::string cmd = std::string(std::getenv("FOGSLAM_BIN_DIR")) +
                            "/fogslam tier --role cloud --config " + out +
                            "/tiers/cloud-1.conf > " + out + "/tiers/cloud-restarted.log 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_EQ(WaitRun(pid), 0) << ReadFile(dir / "killed.log") << ReadFile(out + "/tiers/edge.log");
  int status = 0;
  if (!WaitFor([&] { return waitpid(again, &status, WNOHANG) == again; }, 10.0)) {
    kill(again, SIGKILL);
    waitpid(again, &status, 0);
    ADD_FAILURE() << "the restarted cloud did not exit after the run";
  }
  const std::string summary = ReadFile(out + "/summary.json");
  EXPECT_EQ(JsonNumber(summary, "tiers_lost"), 1) << summary;
  EXPECT_NE(summary.find("cloud-1 joined"), std::string::npos) << summary;
  // After rejoining, cloud-1 held and stepped particles again.
  std::ifstream steps(out + "/steps.jsonl");
  bool lost_seen = false, cloud_back = false;
  for (std::string l; std::getline(steps, l);) {
    if (l.find("\"lost_particles\":0") == std::string::npos) lost_seen = true;
    if (lost_seen && l.find("\"compute_s\":{\"cloud-1\"") != std::string::npos) cloud_back = true;
  }
  EXPECT_TRUE(lost_seen);
  EXPECT_TRUE(cloud_back) << "the restarted cloud never stepped particles";
  // Only the relations within the prefix (after it, eval would extend by odometry).
  double last_t = 0.0;
  {
    std::ifstream traj(dir / "slam/trajectory.txt");
    for (std::string l; std::getline(traj, l);) {
      std::istringstream in(l);
      double t = 0.0;
      if (in >> t) last_t = t;
    }
  }
  ASSERT_GT(last_t, 0.0);
  int kept = 0;
  {
    std::ifstream all(relations);
    std::ofstream prefix(dir / "prefix.relations");
    for (std::string l; std::getline(all, l);) {
      std::istringstream in(l);
      double ta = 0.0, tb = 0.0;
      if (!(in >> ta >> tb) || std::max(ta, tb) > last_t) continue;
      prefix << l << "\n";
      ++kept;
    }
  }
  ASSERT_GT(kept, 50);
  const auto e_ref = RunFogslam("eval --json --log " + intel + " --traj " + (dir / "slam") +
                                "/trajectory.txt --relations " + (dir / "prefix.relations"));
  const auto e_run = RunFogslam("eval --json --log " + intel + " --traj " + out +
                                "/trajectory.txt --relations " + (dir / "prefix.relations"));
  ASSERT_EQ(e_ref.exit_code, 0) << e_ref.output;
  ASSERT_EQ(e_run.exit_code, 0) << e_run.output;
  const double ref_m = JsonNumber(e_ref.output, "trans_mean_m");
  const double run_m = JsonNumber(e_run.output, "trans_mean_m");
  std::printf(
      "intel prefix (%d relations), translational error: fault-free %.4f m, cloud killed "
      "%.4f m\n",
      kept, ref_m, run_m);
  EXPECT_LE(run_m, 1.10 * ref_m);
}

}  // namespace
