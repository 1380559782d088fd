// The tier API (fogslam_tiers/tier.h): scan sources, validation, and the three tiers in
// one process over LCM (ctest runs this in a private network namespace) with pushed
// scans, an injected policy and the estimate/map callbacks; Start/Stop leave no thread.
#include <dirent.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "fogslam_io/log_reader.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_tiers/tier.h"
#include "test_key_file.h"
#include "test_util.h"

namespace fogslam_tiers {
namespace {

using fogslam_test::ReadFile;
using fogslam_test::RunFogslam;
using fogslam_test::TempDir;

fogslam_io::LaserScan ScanAt(double t) {
  fogslam_io::LaserScan s;
  s.ipc_timestamp = t;
  s.ranges_m = {1.0f, 2.0f};
  s.valid = {1, 1};
  return s;
}

TEST(PushScanSource, QueuesDropsTheOldestAndEnds) {
  PushScanSource source(2);
  fogslam_io::LaserScan s;
  EXPECT_EQ(source.Next(&s), ScanSourceInterface::Status::kPending);
  source.Push(ScanAt(1.0));
  source.Push(ScanAt(2.0));
  source.Push(ScanAt(3.0));  // full: 1.0 goes
  EXPECT_EQ(source.pushed(), 3);
  EXPECT_EQ(source.dropped(), 1);
  ASSERT_EQ(source.Next(&s), ScanSourceInterface::Status::kScan);
  EXPECT_EQ(s.ipc_timestamp, 2.0);
  source.Close();
  source.Push(ScanAt(4.0));  // after Close: ignored
  ASSERT_EQ(source.Next(&s), ScanSourceInterface::Status::kScan);
  EXPECT_EQ(s.ipc_timestamp, 3.0);
  EXPECT_EQ(source.Next(&s), ScanSourceInterface::Status::kEnd);
}

TierConfig Base(const std::string& role, const std::string& id) {
  TierConfig c;
  c.role = role;
  c.worker_id = id;
  c.url = "udpm://239.255.76.67:7695?ttl=0";
  c.key = "tier-api-test-key-0123";
  c.key_file = TestKeyFile(c.key);
  return c;
}

TEST(ValidateTierConfig, ARobotWithAScanSourceNeedsNoLog) {
  const TierConfig robot = Base("robot", "robot");
  const auto without = ValidateTierConfig(robot, false);
  ASSERT_EQ(without.size(), 1u);
  EXPECT_EQ(without[0].rfind("log:", 0), 0u) << without[0];
  EXPECT_TRUE(ValidateTierConfig(robot, true).empty());
  EXPECT_THROW(CreateTier(robot), std::runtime_error);
  TierOptions o;
  o.source = std::make_shared<PushScanSource>();
  EXPECT_NO_THROW(CreateTier(robot, std::move(o)));
  TierConfig bad = Base("cloud", "cloud-1");
  bad.key = "short";
  try {
    CreateTier(bad);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("key:"), std::string::npos) << e.what();
  }
}

int Threads() {
  // ThreadSanitizer's runtime starts a background thread of its own when the process creates
  // its first thread: have it started before anything is counted.
  static const bool warmed_up = [] {
    std::thread([] {}).join();
    return true;
  }();
  (void)warmed_up;
  int n = 0;
  if (DIR* d = opendir("/proc/self/task")) {
    while (const dirent* e = readdir(d))
      if (e->d_name[0] != '.') ++n;
    closedir(d);
  }
  return n;
}

TEST(Tier, StopEndsARunningTierAndJoinsItsThreads) {
  const int before = Threads();
  auto cloud = CreateTier(Base("cloud", "cloud-1"));
  cloud->Start();
  EXPECT_TRUE(cloud->running());
  EXPECT_THROW(cloud->Start(), std::logic_error);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_GE(Threads(), before + 2);  // at least the loop and the heartbeats
  const auto t0 = std::chrono::steady_clock::now();
  cloud->Stop();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  EXPECT_FALSE(cloud->running());
  EXPECT_EQ(cloud->Wait(), 0);
  EXPECT_EQ(Threads(), before);
  cloud->Stop();  // idempotent
}

// Counts the broker's calls, deciding as the built-in ilp does.
class CountingPolicy : public fogslam_offload::PolicyInterface {
 public:
  CountingPolicy() : ilp_(fogslam_offload::CreatePolicy("static_edge")) {}
  std::string Name() const override { return "static_edge"; }
  fogslam_offload::SolveResult Decide(const fogslam_offload::Model& model,
                                      const fogslam_offload::Migration* migration) const override {
    ++calls;
    return ilp_->Decide(model, migration);
  }
  mutable std::atomic<int> calls{0};

 private:
  std::unique_ptr<fogslam_offload::PolicyInterface> ilp_;
};

// The three tiers of a run in this process (edge, cloud-1, robot), started.
struct ThreeTiers {
  ThreeTiers(const TierConfig& e, TierOptions eo, const TierConfig& c, const TierConfig& r,
             TierOptions ro)
      : edge(CreateTier(e, std::move(eo))),
        cloud(CreateTier(c)),
        robot(CreateTier(r, std::move(ro))) {
    edge->Start();
    cloud->Start();
    robot->Start();
  }
  // Each run ends with exit code 0; then the tiers are destroyed (their threads joined).
  void WaitAndDestroy() {
    EXPECT_EQ(edge->Wait(), 0);
    EXPECT_EQ(robot->Wait(), 0);
    EXPECT_EQ(cloud->Wait(), 0);
    edge.reset();
    robot.reset();
    cloud.reset();
  }
  std::unique_ptr<TierInterface> edge, cloud, robot;
};

TEST(Tier, ThreeTiersInOneProcessWithPushedScans) {
  TempDir dir;
  constexpr int kScans = 150, kParticles = 10;
  const std::string config =
      std::string(std::getenv("FOGSLAM_SOURCE_DIR")) + "/packages/fogslam_rbpf/config/sim.ini";
  auto r = RunFogslam("simulate --out " + dir / "sim");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = RunFogslam("slam --log " + dir / "sim/sim.clf" + " --config " + config + " --particles " +
                 std::to_string(kParticles) + " --seed 1 --max-scans " + std::to_string(kScans) +
                 " --out " + dir / "ref");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const int before = Threads();

  TierConfig edge = Base("edge", "edge");
  edge.filter_config = config;
  edge.particles = kParticles;
  edge.out_dir = dir.path();
  edge.workers = {"robot", "cloud-1"};
  TierConfig cloud = Base("cloud", "cloud-1");
  cloud.filter_config = config;
  TierConfig robot = Base("robot", "robot");
  robot.filter_config = config;

  auto source = std::make_shared<PushScanSource>();
  std::mutex mutex;
  std::vector<TierEstimate> robot_estimates, edge_estimates;
  int maps = 0, final_maps = 0;
  unsigned final_width = 0, final_height = 0;
  auto policy = std::make_shared<CountingPolicy>();

  TierOptions eo;
  eo.policy = policy;
  eo.callbacks.on_estimate = [&](const TierEstimate& e) {
    std::lock_guard<std::mutex> lock(mutex);
    edge_estimates.push_back(e);
  };
  eo.callbacks.on_map = [&](const mrpt::maps::COccupancyGridMap2D& m, const TierEstimate&,
                            bool final) {
    std::lock_guard<std::mutex> lock(mutex);
    ++maps;
    if (final) {
      ++final_maps;
      final_width = m.getSizeX();
      final_height = m.getSizeY();
    }
  };
  TierOptions ro;
  ro.source = source;
  ro.callbacks.on_estimate = [&](const TierEstimate& e) {
    std::lock_guard<std::mutex> lock(mutex);
    robot_estimates.push_back(e);
  };
  ThreeTiers tiers(edge, std::move(eo), cloud, robot, std::move(ro));
  // The robot's software pushes the log's scans while the tiers run, then says it is done.
  auto reader = fogslam_io::OpenLog(dir / "sim/sim.clf");
  fogslam_io::LaserScan s;
  for (int k = 0; k < kScans && reader->Next(&s); ++k) source->Push(s);
  source->Close();
  tiers.WaitAndDestroy();
  EXPECT_EQ(Threads(), before);

  for (const std::string f : {"trajectory.txt", "map.pgm", "map.bt"})
    EXPECT_EQ(ReadFile(dir / f), ReadFile(dir / ("ref/" + f))) << f;
  EXPECT_GT(policy->calls.load(), 0);
  // One estimate per processed scan on both sides, the last being the trajectory's end.
  std::istringstream traj(ReadFile(dir / "ref/trajectory.txt"));
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(traj, line);) {
    std::istringstream l(line);
    std::vector<double> row(4);
    if (l >> row[0] >> row[1] >> row[2] >> row[3]) rows.push_back(row);
  }
  ASSERT_FALSE(rows.empty());
  EXPECT_EQ(edge_estimates.size(), rows.size());
  EXPECT_EQ(robot_estimates.size(), rows.size());
  ASSERT_FALSE(robot_estimates.empty());
  const TierEstimate& last = robot_estimates.back();
  EXPECT_NEAR(last.pose.x, rows.back()[1], 2e-6);
  EXPECT_NEAR(last.pose.y, rows.back()[2], 2e-6);
  EXPECT_EQ(last.step, static_cast<int64_t>(rows.size()) - 1);
  // The pose's covariance is the particle set's: symmetric, non-negative variances, not
  // all zero once the particles have spread, and small on this well-mapped world.
  int spread = 0;
  for (const TierEstimate& e : robot_estimates) {
    for (int r = 0; r < 3; ++r) {
      EXPECT_GE(e.covariance[r * 3 + r], 0.0) << "step " << e.step;
      for (int k = 0; k < 3; ++k)
        EXPECT_DOUBLE_EQ(e.covariance[r * 3 + k], e.covariance[k * 3 + r]) << "step " << e.step;
    }
    EXPECT_LT(e.covariance[0] + e.covariance[4], 0.25) << "step " << e.step;
    if (e.covariance[0] > 0.0 && e.covariance[8] > 0.0) ++spread;
  }
  EXPECT_GT(spread, 0);
  // map_to_odom (+) odom == pose.
  const double c = std::cos(last.map_to_odom.theta), sn = std::sin(last.map_to_odom.theta);
  EXPECT_NEAR(last.map_to_odom.x + c * last.odom.x - sn * last.odom.y, last.pose.x, 1e-9);
  EXPECT_NEAR(last.map_to_odom.y + sn * last.odom.x + c * last.odom.y, last.pose.y, 1e-9);
  // map_period_s 0: no periodic maps, only the final one, of the written map's size.
  EXPECT_EQ(maps, 1);
  EXPECT_EQ(final_maps, 1);
  std::istringstream pgm(ReadFile(dir / "map.pgm"));
  std::string magic, comment;
  unsigned w = 0, h = 0;
  std::getline(pgm, magic);
  std::getline(pgm, comment);
  pgm >> w >> h;
  EXPECT_EQ(final_width, w);
  EXPECT_EQ(final_height, h);
}

// Under static_cloud neither the edge nor the robot holds a particle, so the edge maps the
// best particle from its lineage and the scans it keeps (off its loop). A map requested
// once the tiers are idle after a batch of scans is, byte for byte, the map.pgm that
// `fogslam slam` writes after the same scans.
TEST(Tier, TheEdgeMapsTheBestParticleWhereverItIsHeld) {
  TempDir dir;
  constexpr int kParticles = 10;
  const std::vector<int> batches = {60, 110, 150};  // scans pushed by each batch's end
  const std::string config =
      std::string(std::getenv("FOGSLAM_SOURCE_DIR")) + "/packages/fogslam_rbpf/config/sim.ini";
  auto r = RunFogslam("simulate --out " + dir / "sim");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (size_t b = 0; b + 1 < batches.size(); ++b) {
    r = RunFogslam("slam --log " + dir / "sim/sim.clf" + " --config " + config + " --particles " +
                   std::to_string(kParticles) + " --seed 1 --max-scans " +
                   std::to_string(batches[b]) + " --out " + dir / ("ref" + std::to_string(b)));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  TierConfig edge = Base("edge", "edge");
  edge.url = "udpm://239.255.76.69:7697?ttl=0";
  edge.filter_config = config;
  edge.particles = kParticles;
  edge.policy = "static_cloud";
  edge.out_dir = dir.path();
  edge.workers = {"robot", "cloud-1"};
  TierConfig cloud = Base("cloud", "cloud-1");
  cloud.url = edge.url;
  cloud.filter_config = config;
  TierConfig robot = Base("robot", "robot");
  robot.url = edge.url;
  robot.filter_config = config;

  std::mutex mutex;
  std::condition_variable changed;
  int64_t last_step = -1;
  int estimates = 0;
  struct Map {
    int64_t step;
    bool final;
    std::string pgm;
  };
  std::vector<Map> maps;
  TierOptions eo;
  eo.callbacks.on_estimate = [&](const TierEstimate& e) {
    std::lock_guard<std::mutex> lock(mutex);
    ++estimates;
    last_step = e.step;
  };
  eo.callbacks.on_map = [&](const mrpt::maps::COccupancyGridMap2D& m, const TierEstimate& e,
                            bool final) {
    const std::string stem = dir / ("map-" + std::to_string(e.step) + (final ? "-final" : ""));
    fogslam_io::WriteMapPgmYaml(m, stem);
    std::lock_guard<std::mutex> lock(mutex);
    maps.push_back({e.step, final, ReadFile(stem + ".pgm")});
    changed.notify_all();
  };
  auto source = std::make_shared<PushScanSource>();
  TierOptions ro;
  ro.source = source;
  ThreeTiers tiers(edge, std::move(eo), cloud, robot, std::move(ro));
  auto reader = fogslam_io::OpenLog(dir / "sim/sim.clf");
  fogslam_io::LaserScan s;
  int pushed = 0;
  for (size_t b = 0; b < batches.size(); ++b) {
    for (; pushed < batches[b] && reader->Next(&s); ++pushed) source->Push(s);
    if (b + 1 == batches.size()) break;
    // Idle: no estimate for a second after the batch.
    std::unique_lock<std::mutex> lock(mutex);
    for (int seen = -1, waited = 0; seen != estimates && waited < 60; ++waited) {
      seen = estimates;
      lock.unlock();
      std::this_thread::sleep_for(std::chrono::seconds(1));
      lock.lock();
    }
    const int64_t step = last_step;
    const size_t before = maps.size();
    lock.unlock();
    tiers.edge->RequestMap();
    lock.lock();
    ASSERT_TRUE(
        changed.wait_for(lock, std::chrono::seconds(30), [&] { return maps.size() > before; }))
        << "no map after RequestMap at step " << step;
    const Map& got = maps.back();
    EXPECT_EQ(got.step, step);
    EXPECT_FALSE(got.final);
    const std::string ref = dir / ("ref" + std::to_string(b));
    const std::string traj = ReadFile(ref + "/trajectory.txt");
    EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), step + 1)
        << "fogslam slam processed another number of the first " << batches[b] << " scans";
    EXPECT_TRUE(got.pgm == ReadFile(ref + "/map.pgm"))
        << "the map at step " << step << " differs from " << ref << "/map.pgm";
  }
  source->Close();
  tiers.WaitAndDestroy();
  // Two maps on request and the final one, which is the run's map.pgm.
  ASSERT_EQ(maps.size(), 3u);
  EXPECT_TRUE(maps.back().final);
  EXPECT_TRUE(maps.back().pgm == ReadFile(dir / "map.pgm"));
  EXPECT_LT(maps[0].step, maps[1].step);
  EXPECT_LT(maps[1].step, maps[2].step);
}

// Decides as static_cloud does; once armed, the next decision first blocks the edge's
// loop for stall_s (a long plan).
class StallingPolicy : public fogslam_offload::PolicyInterface {
 public:
  explicit StallingPolicy(double stall_s)
      : inner_(fogslam_offload::CreatePolicy("static_cloud")), stall_s_(stall_s) {}
  std::string Name() const override { return "static_cloud"; }
  fogslam_offload::SolveResult Decide(const fogslam_offload::Model& model,
                                      const fogslam_offload::Migration* migration) const override {
    ++calls;
    if (armed.exchange(false)) {
      stalling.store(true);
      std::this_thread::sleep_for(std::chrono::duration<double>(stall_s_));
      stalling.store(false);
      stalled.store(true);
    }
    return inner_->Decide(model, migration);
  }
  mutable std::atomic<int> calls{0};
  mutable std::atomic<bool> armed{false}, stalling{false}, stalled{false};

 private:
  std::unique_ptr<fogslam_offload::PolicyInterface> inner_;
  double stall_s_;
};

TEST(Tier, ACloudKilledWhileTheEdgeLoopIsBusyIsDeclaredLostAtOnce) {
  // The edge's loop is stuck in the broker for 5 s; the cloud (a real process) is
  // killed with SIGKILL meanwhile. The loss must be declared while the loop is still
  // stuck (liveness runs on a thread of its own), and the run must complete.
  TempDir dir;
  constexpr int kScans = 300, kParticles = 10;
  constexpr double kStallS = 5.0;
  const std::string config =
      std::string(std::getenv("FOGSLAM_SOURCE_DIR")) + "/packages/fogslam_rbpf/config/sim.ini";
  auto r = RunFogslam("simulate --out " + dir / "sim");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto with_liveness = [&](TierConfig c) {
    c.filter_config = config;
    c.url = "udpm://239.255.76.67:7696?ttl=0";
    c.heartbeat_period_s = 0.05;
    c.loss_timeout_s = 0.3;
    return c;
  };
  TierConfig edge = with_liveness(Base("edge", "edge"));
  edge.particles = kParticles;
  edge.out_dir = dir.path();
  edge.workers = {"robot", "cloud-1"};
  edge.policy = "static_cloud";
  const TierConfig robot = with_liveness(Base("robot", "robot"));
  {
    std::ofstream conf(dir / "cloud.conf");
    conf << TierConfigToText(with_liveness(Base("cloud", "cloud-1")));
  }
  const pid_t cloud = fork();
  if (cloud == 0) {
    const std::string bin = std::string(std::getenv("FOGSLAM_BIN_DIR")) + "/fogslam";
    const std::string conf = dir / "cloud.conf", log = dir / "cloud.log";
    const std::string cmd =
        "exec " + bin + " tier --role cloud --config " + conf + " > " + log + " 2>&1";
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  ASSERT_GT(cloud, 0);
  // Never leave the cloud behind, whatever fails below.
  std::unique_ptr<void, std::function<void(void*)>> reap(reinterpret_cast<void*>(1),
                                                         [cloud](void*) {
                                                           kill(cloud, SIGKILL);
                                                           waitpid(cloud, nullptr, 0);
                                                         });

  auto policy = std::make_shared<StallingPolicy>(kStallS);
  std::mutex mutex;
  std::vector<std::string> lost;
  bool lost_while_stalled = false;
  std::chrono::steady_clock::time_point lost_at;
  std::atomic<int> estimates{0};
  TierOptions eo;
  eo.policy = policy;
  eo.callbacks.on_estimate = [&](const TierEstimate&) { ++estimates; };
  eo.callbacks.on_tier_lost = [&](const std::string& worker, double) {
    std::lock_guard<std::mutex> lock(mutex);
    lost.push_back(worker);
    lost_at = std::chrono::steady_clock::now();
    lost_while_stalled = policy->stalling.load();
  };
  auto source = std::make_shared<PushScanSource>(kScans);
  TierOptions ro;
  ro.source = source;
  auto edge_tier = CreateTier(edge, std::move(eo));
  auto robot_tier = CreateTier(robot, std::move(ro));
  edge_tier->Start();
  robot_tier->Start();
  auto reader = fogslam_io::OpenLog(dir / "sim/sim.clf");
  fogslam_io::LaserScan s;
  for (int k = 0; k < kScans && reader->Next(&s); ++k) source->Push(s);
  source->Close();
  auto wait_for = [](const std::function<bool()>& done, double limit_s) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(limit_s);
    while (!done()) {
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  };
  // The cloud holds every particle (static_cloud) and has stepped some; the next
  // decision (a resampling) stalls the edge's loop.
  ASSERT_TRUE(wait_for([&] { return estimates.load() >= 20; }, 120.0));
  policy->armed.store(true);
  ASSERT_TRUE(wait_for([&] { return policy->stalling.load(); }, 120.0))
      << "no decision after the 20th step";
  ASSERT_EQ(kill(cloud, SIGKILL), 0);
  const auto killed_at = std::chrono::steady_clock::now();
  const int estimates_at_kill = estimates.load();
  EXPECT_EQ(edge_tier->Wait(), 0);
  EXPECT_EQ(robot_tier->Wait(), 0);
  edge_tier.reset();
  robot_tier.reset();
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(lost, std::vector<std::string>{"cloud-1"});
  EXPECT_TRUE(policy->stalled.load());
  EXPECT_TRUE(lost_while_stalled) << "the loss was declared only after the edge's loop was free";
  std::printf(
      "cloud-1 SIGKILLed -> declared lost: %.3f s (loss_timeout_s 0.3, edge loop "
      "stalled %.1f s)\n",
      std::chrono::duration<double>(lost_at - killed_at).count(), kStallS);
  EXPECT_GT(estimates.load(), estimates_at_kill);  // went on without the cloud
}

}  // namespace
}  // namespace fogslam_tiers
