// fogslam run: a whole distributed run on this machine: the robot, the edge and the
// cloud worker(s) as separate `fogslam tier` processes over LCM (loopback by default).
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_io/progress.h"
#include "fogslam_offload/policy.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_tiers/key_file.h"
#include "fogslam_tiers/tier_config.h"

namespace fogslam_cli {
namespace {

bool MakeDir(const std::string& dir) {
  struct stat st;
  if (::stat(dir.c_str(), &st) == 0) return S_ISDIR(st.st_mode);
  return ::mkdir(dir.c_str(), 0755) == 0;
}

std::string RandomHex(size_t bytes) {
  std::ifstream in("/dev/urandom", std::ios::binary);
  std::string out;
  static const char* kHex = "0123456789abcdef";
  for (size_t i = 0; i < bytes; ++i) {
    const int c = in.get();
    if (c < 0) throw std::runtime_error("/dev/urandom: cannot read");
    out += kHex[(c >> 4) & 15];
    out += kHex[c & 15];
  }
  return out;
}

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

// --links FILE: `key = value` lines overriding the link settings of every tier.
void ApplyLinks(const std::string& path, fogslam_tiers::TierConfig* base,
                std::map<std::string, double>* cloud_drop) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    const std::string where = path + ":" + std::to_string(n) + ": ";
    if (eq == std::string::npos) throw std::runtime_error(where + "expected 'key = value'");
    const std::string k = Trim(line.substr(0, eq)), v = Trim(line.substr(eq + 1));
    auto num = [&]() {
      try {
        size_t used = 0;
        const double d = std::stod(v, &used);
        if (used == v.size()) return d;
      } catch (...) {
      }
      throw std::runtime_error(where + k + ": not a number: '" + v + "'");
    };
    if (k == "url")
      base->url = v;
    else if (k == "edge_cloud_url")
      base->cloud_url = v;
    else if (k == "robot_edge_mbps")
      base->robot_edge_mbps = num();
    else if (k == "edge_cloud_mbps")
      base->edge_cloud_mbps = num();
    else if (k == "drop_probability")
      base->drop_probability = num();
    else if (k == "cloud_drop_probability")
      (*cloud_drop)["cloud"] = num();
    else if (k == "heartbeat_period_s")
      base->heartbeat_period_s = num();
    else if (k == "loss_timeout_s")
      base->loss_timeout_s = num();
    else if (k == "retransmit_after_s")
      base->retransmit_after_s = num();
    else if (k == "join_wait_s")
      base->join_wait_s = num();
    else if (k == "migrate_by_replay")
      base->migrate_by_replay = num() != 0.0;
    else if (k == "replay_recompute")
      base->replay_recompute = num() != 0.0;
    else if (k == "joint_decision")
      base->joint_decision = num() != 0.0;
    else if (const auto* f = fogslam_offload::FindBrokerOption(k)) {
      const std::string bad = fogslam_offload::SetBrokerOption(*f, v, &base->broker);
      if (!bad.empty()) throw std::runtime_error(where + k + ": " + bad);
    } else
      throw std::runtime_error(where + "unknown key '" + k + "'");
  }
}

pid_t Spawn(const std::string& self, const std::string& role, const std::string& config,
            const std::string& log_path) {
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    execl(self.c_str(), self.c_str(), "tier", "--role", role.c_str(), "--config", config.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Follows the edge's DIR/steps.jsonl as it grows: the complete lines so far and the
// run's step count from their "run_steps" field (0 until a line says).
class StepsFollower {
 public:
  explicit StepsFollower(std::string path) : path_(std::move(path)) {}

  void Poll() {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path_, ec);
    if (ec) return;  // not written yet
    if (static_cast<std::streamoff>(size) < offset_) *this = StepsFollower(path_);  // rewritten
    std::ifstream in(path_, std::ios::binary);
    if (!in) return;
    in.seekg(offset_);
    char buf[65536];
    while (in.read(buf, sizeof(buf)) || in.gcount() > 0) {
      const std::streamsize n = in.gcount();
      offset_ += n;
      for (std::streamsize i = 0; i < n; ++i) {
        if (buf[i] != '\n') {
          if (partial_.size() < 65536) partial_.push_back(buf[i]);
          continue;
        }
        ++lines_;
        const size_t at = partial_.find("\"run_steps\":");
        if (at != std::string::npos)
          run_steps_ = std::strtoll(partial_.c_str() + at + 12, nullptr, 10);
        partial_.clear();
      }
    }
  }
  int64_t lines() const { return lines_; }
  int64_t run_steps() const { return run_steps_; }

 private:
  std::string path_;
  std::streamoff offset_ = 0;
  std::string partial_;
  int64_t lines_ = 0, run_steps_ = 0;
};

// One tier process of the run: its role, worker id, the name of its files in DIR/tiers/
// and (several robots) the robot it is, 1..R (0: the run's only robot, or a tier serving
// every robot).
struct TierProcess {
  std::string role, id, name;
  int robot_index = 0;
};

// The robot(s), the edge, the clouds. With several robots each robot is "robot" on its own
// channels (robot_index), its files robot-<i>.*.
std::vector<TierProcess> TierProcesses(int robots, int64_t clouds) {
  std::vector<TierProcess> tiers;
  if (robots == 1) tiers.push_back({"robot", "robot", "robot", 0});
  for (int i = 1; robots > 1 && i <= robots; ++i)
    tiers.push_back({"robot", "robot", "robot-" + std::to_string(i), i});
  tiers.push_back({"edge", "edge", "edge", 0});
  for (int64_t i = 1; i <= clouds; ++i) {
    const std::string id = clouds == 1 ? "cloud" : "cloud-" + std::to_string(i);
    tiers.push_back({"cloud", id, id, 0});
  }
  return tiers;
}

// Checks every log has scans; returns the filter config every robot uses: `config_path`,
// or the one `fogslam slam` chooses for the logs, which must agree (one edge process runs
// every robot's filter with one config). Throws std::runtime_error naming the log.
std::string CheckLogs(const std::vector<std::string>& logs, const std::string& config_path) {
  std::string chosen;
  for (size_t i = 0; i < logs.size(); ++i) {
    auto reader = fogslam_io::OpenLog(logs[i]);
    fogslam_io::LaserScan scan;
    if (!reader->Next(&scan)) throw std::runtime_error(logs[i] + ": no laser scans");
    if (!config_path.empty()) continue;
    const std::string c = fogslam_rbpf::ChooseConfig(logs[i], reader->info().header);
    if (i > 0 && c != chosen) {
      throw std::runtime_error("the logs take different filter configs (" + logs[0] + ": '" +
                               chosen + "', " + logs[i] + ": '" + c +
                               "'); one edge runs every robot's filter: give one with --config");
    }
    chosen = c;
  }
  const std::string config = config_path.empty() ? chosen : config_path;
  if (!config.empty()) fogslam_rbpf::LoadOptions(config);  // fail early
  return config;
}

// The tier processes, so a SIGTERM or Ctrl-C of `fogslam run` takes them along.
pid_t g_children[64];
volatile sig_atomic_t g_num_children = 0;

void KillChildren(int sig) {
  for (int i = 0; i < g_num_children; ++i) kill(g_children[i], SIGKILL);
  signal(sig, SIG_DFL);
  raise(sig);
}

}  // namespace

int RunRun(int argc, char** argv, int first) {
  std::vector<std::string> logs;
  std::string out_dir, policy = "ilp", links_path, config_path;
  int64_t particles = 30, seed = 1, max_scans = 0, clouds = 1, threads = 1, min_particles = 0;
  FlagParser flags(
      "fogslam run",
      "Runs the robot, the edge and the cloud worker(s) as separate `fogslam tier` processes "
      "over LCM and writes what `fogslam slam` writes (DIR/trajectory.txt, map.pgm + map.yaml, "
      "map.bt, map.png, stats.json; byte-identical for the same seed, whatever the policy) plus "
      "DIR/steps.jsonl (per processed scan) and DIR/summary.json. The tiers' configs, the "
      "run's key and their logs are in DIR/tiers/. Several --log: one robot per log (robot i "
      "streams the i-th), one edge and the clouds serving them all; robot i's outputs go to "
      "DIR/robot-<i>/.");
  flags.AddStrings("log", &logs,
                   "input log (.clf/.log[.gz|.bz2], .rawlog, .bag); once per robot (the same log "
                   "twice is two robots)",
                   true);
  std::vector<std::string> start_poses;
  flags.AddStrings("start-pose", &start_poses,
                   "several robots: robot i's pose at its first scan in a frame common to them, "
                   "x,y,theta (m, m, rad), once per --log in the same order; the edge then "
                   "writes their best maps as one, DIR/merged.pgm + .yaml, .bt and .png");
  flags.AddInt("particles", &particles, "number of particles (of each robot)", true);
  flags.AddInt("min-particles", &min_particles,
               "X_min: when no split of --particles meets broker_deadline_s, the broker runs "
               "the largest count down to this that does, and grows back when the tiers allow "
               "(the broker key min_particles; 0: never fewer)");
  flags.AddInt("seed", &seed,
               "run seed; every robot runs with it, so robot i's outputs equal `fogslam slam "
               "--log <its log> --seed <this>`",
               true);
  flags.AddString("policy", &policy,
                  "static_robot | static_edge | static_cloud | ilp (several robots: the joint "
                  "decision of every robot's broker; `--links` joint_decision = 0: each alone)");
  flags.AddString("out", &out_dir, "output directory (created)", true);
  flags.AddInt("max-scans", &max_scans, "stop after this many scans read (0: whole log)");
  flags.AddString(
      "links", &links_path,
      "link settings, 'key = value' lines: url (robot-edge link), edge_cloud_url "
      "(the same as url: one bus), robot_edge_mbps, edge_cloud_mbps, "
      "drop_probability, cloud_drop_probability, heartbeat_period_s, "
      "loss_timeout_s, retransmit_after_s, join_wait_s, migrate_by_replay (1: "
      "migrations as trajectories rebuilt from scans), replay_recompute (1: the receiver "
      "recomputes the steps, only ids travel; 0, the default: the poses travel), "
      "joint_decision (several robots with --policy ilp: 1, the default: their brokers decide "
      "together; 0: each alone), and any broker key (docs/offload.md), e.g. broker_rho, "
      "broker_deadline_s");
  flags.AddString("config", &config_path, "filter .ini (default: chosen as `fogslam slam` does)");
  flags.AddInt("clouds", &clouds, "cloud workers to start (0: the no-cloud model)");
  flags.AddInt("threads", &threads, "threads per tier stepping particles");
  bool realtime = false;
  flags.AddBool("realtime", &realtime,
                "the robot sends each scan at its recorded time (default: as fast as the "
                "pipeline allows); a step slower than broker_deadline_s counts as a miss");
  bool no_progress = false;
  flags.AddBool("no-progress", &no_progress,
                "no progress bar (by default one is drawn on stderr when it is a terminal: "
                "steps done / total from DIR/steps.jsonl, ms per step, ETA; "
                "FOGSLAM_PROGRESS=0 also turns it off, =1 draws it even when stderr is not a "
                "terminal)");
  if (auto code = ParseOrExit(flags, argc, argv, first)) return *code;
  fogslam_io::ProgressMode progress_mode;
  try {
    progress_mode = fogslam_io::ProgressModeFromEnv(no_progress);
  } catch (const std::exception& e) {
    std::cerr << "fogslam run: error: " << e.what() << "\n";
    return 2;
  }
  if (particles < 1 || particles > 100000) {
    std::cerr << "fogslam run: error: --particles must be in [1, 100000], got " << particles
              << "\n";
    return 2;
  }
  if (min_particles < 0 || min_particles > particles) {
    std::cerr << "fogslam run: error: --min-particles must be in [0, --particles=" << particles
              << "], got " << min_particles << "\n";
    return 2;
  }
  if (seed < 0 || max_scans < 0 || clouds < 0 || clouds > 16 || threads < 1) {
    std::cerr << "fogslam run: error: need --seed >= 0, --max-scans >= 0, --clouds in [0, 16], "
                 "--threads >= 1\n";
    return 2;
  }
  const auto policies = fogslam_offload::PolicyNames();
  if (std::find(policies.begin(), policies.end(), policy) == policies.end()) {
    std::cerr << "fogslam run: error: --policy must be one of";
    for (const auto& n : policies) std::cerr << " " << n;
    std::cerr << ", got '" << policy << "'\n";
    return 2;
  }
  const int robots = static_cast<int>(logs.size());
  if (robots > 16) {
    std::cerr << "fogslam run: error: at most 16 robots (--log), got " << robots << "\n";
    return 2;
  }
  if (!start_poses.empty() && (robots < 2 || start_poses.size() != logs.size())) {
    std::cerr << "fogslam run: error: --start-pose: one per --log, with two or more logs; got "
              << start_poses.size() << " for " << robots << " log(s)\n";
    return 2;
  }
  try {
    config_path = CheckLogs(logs, config_path);
  } catch (const std::exception& e) {
    std::cerr << "fogslam run: error: " << e.what() << "\n";
    return 1;
  }
  if (!MakeDir(out_dir) || !MakeDir(out_dir + "/tiers")) {
    std::cerr << "fogslam run: error: " << out_dir << ": cannot create directory\n";
    return 1;
  }
  fogslam_tiers::TierConfig base;
  base.key = RandomHex(16);
  const int port = 20000 + std::stoi(base.key.substr(0, 4), nullptr, 16) % 10000;
  // One bus per link: robot-edge on `port`, edge-cloud on the next port; the edge
  // bridges them.
  base.url = "udpm://239.255.76.67:" + std::to_string(port) + "?ttl=0";
  base.cloud_url = "udpm://239.255.76.67:" + std::to_string(port + 1) + "?ttl=0";
  base.seed = seed;
  base.filter_config = config_path;
  base.threads = static_cast<int>(threads);
  base.particles = particles;
  base.policy = policy;
  base.out_dir = out_dir;
  base.log = logs[0];
  for (const std::string& p : start_poses)
    base.start_poses += (base.start_poses.empty() ? "" : ";") + p;
  base.max_scans = max_scans;
  base.realtime = realtime;
  std::map<std::string, double> cloud_drop;
  if (!links_path.empty()) {
    try {
      ApplyLinks(links_path, &base, &cloud_drop);
    } catch (const std::exception& e) {
      std::cerr << "fogslam run: error: " << e.what() << "\n";
      return 2;
    }
  }
  // The flag wins over a min_particles key in --links.
  if (flags.IsSet("min-particles")) base.broker.min_particles = static_cast<int>(min_particles);
  const std::vector<TierProcess> tiers = TierProcesses(robots, clouds);
  for (const TierProcess& t : tiers) {
    if (std::find(base.workers.begin(), base.workers.end(), t.id) == base.workers.end())
      base.workers.push_back(t.id);
    if (t.role == "cloud") base.cloud_workers.push_back(t.id);
  }
  if (base.cloud_workers.empty()) base.cloud_url.clear();  // no cloud link to bridge
  // The key goes to the tiers in a file only the user can read; their configs name the
  // file, and no command line (visible in `ps`) carries it.
  base.key_file = std::filesystem::absolute(out_dir + "/tiers/key").string();
  try {
    fogslam_tiers::WriteKeyFile(base.key_file, base.key);
  } catch (const std::exception& e) {
    std::cerr << "fogslam run: error: " << e.what() << "\n";
    return 1;
  }
  {
    std::ofstream u(out_dir + "/tiers/url");  // the robot-edge link (sees every tier)
    u << base.url << "\n";
    std::ofstream cu(out_dir + "/tiers/cloud_url");
    cu << (base.cloud_url.empty() ? base.url : base.cloud_url) << "\n";
  }
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (len <= 0) throw std::runtime_error("/proc/self/exe: cannot resolve this binary");
  self[len] = '\0';
  {
    // The edge writes a new one; an older run's must not count for the progress bar.
    std::error_code ec;
    std::filesystem::remove(out_dir + "/steps.jsonl", ec);
    for (int i = 1; robots > 1 && i <= robots; ++i)
      std::filesystem::remove(out_dir + "/robot-" + std::to_string(i) + "/steps.jsonl", ec);
  }
  std::map<pid_t, std::string> running;
  pid_t edge_pid = -1;
  signal(SIGTERM, KillChildren);
  signal(SIGINT, KillChildren);
  for (const TierProcess& t : tiers) {
    const std::string &role = t.role, &id = t.id;
    fogslam_tiers::TierConfig c = base;
    c.role = role;
    c.worker_id = id;
    if (role == "robot" && t.robot_index > 0) {
      c.robot_index = t.robot_index;
      c.log = logs[t.robot_index - 1];
    }
    if (role != "robot") c.robots = robots;
    if (role != "edge") c.start_poses.clear();
    if (role == "cloud") {
      if (!c.cloud_url.empty()) c.url = c.cloud_url;  // the cloud's link is edge-cloud
    }
    if (role != "edge") {
      c.cloud_url.clear();
      c.cloud_workers.clear();
    }
    if (role == "cloud" && cloud_drop.count("cloud")) c.drop_probability = cloud_drop["cloud"];
    const auto errors = c.Validate();
    if (!errors.empty()) {
      std::cerr << "fogslam run: error: " << t.name << ": " << errors.front() << "\n";
      for (const auto& [pid, name] : running) kill(pid, SIGKILL);
      return 2;
    }
    const std::string conf = out_dir + "/tiers/" + t.name + ".conf";
    std::ofstream(conf) << fogslam_tiers::TierConfigToText(c);
    const pid_t pid = Spawn(self, role, conf, out_dir + "/tiers/" + t.name + ".log");
    std::ofstream(out_dir + "/tiers/" + t.name + ".pid") << pid << "\n";
    running[pid] = t.name;
    if (g_num_children < 64) {
      g_children[g_num_children] = pid;
      g_num_children = g_num_children + 1;
    }
    if (role == "edge") edge_pid = pid;
  }
  std::printf(
      "fogslam run: %zu tiers on %s (key in %s/tiers/key); watch with: fogslam monitor "
      "--lcm-url '%s' --key-file %s/tiers/key\n",
      tiers.size(), base.url.c_str(), out_dir.c_str(), base.url.c_str(), out_dir.c_str());
  std::fflush(stdout);
  fogslam_io::ProgressBar bar("run", "step", 0, progress_mode);
  // The edge's steps.jsonl, one per robot.
  std::vector<StepsFollower> steps;
  if (robots == 1) steps.emplace_back(out_dir + "/steps.jsonl");
  for (int i = 1; robots > 1 && i <= robots; ++i)
    steps.emplace_back(out_dir + "/robot-" + std::to_string(i) + "/steps.jsonl");
  auto update_bar = [&] {
    int64_t lines = 0, total = 0;
    for (StepsFollower& f : steps) {
      f.Poll();
      lines += f.lines();
      total += f.run_steps();
    }
    bar.set_total(total);
    bar.Update(lines);
  };
  int edge_status = -1;
  bool robot_failed = false;
  auto edge_done_at = std::chrono::steady_clock::time_point::max();
  while (!running.empty()) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      const std::string id = running[pid];
      running.erase(pid);
      const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
      if (!ok) {
        std::fprintf(stderr, "fogslam run: %s exited with %s %d (log: %s/tiers/%s.log)\n",
                     id.c_str(), WIFEXITED(status) ? "status" : "signal",
                     WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status), out_dir.c_str(),
                     id.c_str());
      }
      if (pid == edge_pid) {
        edge_status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        edge_done_at = std::chrono::steady_clock::now();
      }
      if (id.rfind("robot", 0) == 0 && !ok) robot_failed = true;
      // One robot of several: its part of the edge ends by itself, the others go on.
      if (robot_failed && robots == 1 && edge_pid > 0 && running.count(edge_pid))
        kill(edge_pid, SIGTERM);
      continue;
    }
    if (std::chrono::steady_clock::now() - edge_done_at > std::chrono::seconds(5)) {
      for (const auto& [p, id] : running) {
        std::fprintf(stderr, "fogslam run: %s still running 5 s after the edge; killing it\n",
                     id.c_str());
        kill(p, SIGKILL);
      }
    }
    if (bar.enabled()) update_bar();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (bar.enabled()) update_bar();
  bar.Finish();
  if (edge_status != 0 || robot_failed) {
    std::fprintf(stderr, "fogslam run: failed (see %s/tiers/*.log)\n", out_dir.c_str());
    return 1;
  }
  std::printf("fogslam run: done -> %s\n", out_dir.c_str());
  return 0;
}

}  // namespace fogslam_cli
