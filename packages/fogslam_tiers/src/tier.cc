// One tier process: a Worker on every tier, the Coordinator on the edge, the log
// streamer on the robot; heartbeats and statistics on LCM.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <set>
#include <thread>

#include "coordinator.h"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/link_stats_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/tier_stats_t.hpp"
#include "fogslam_io/log_reader.h"
#include "fogslam_rbpf/coordination.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_tiers/tier_config.h"
#include "worker.h"

namespace fogslam_tiers {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double RssMb() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;
}

// The robot's source of scans: reads the log, applies the motion gate and sends each
// scan that passes to the edge, one at a time (the next after the pose for the last
// came back: as fast as the pipeline allows).
class Streamer {
 public:
  Streamer(const TierConfig& config, const fogslam_rbpf::FilterOptions& options, SecureLcm* lcm)
      : config_(config), lcm_(lcm), gate_(options), reader_(fogslam_io::OpenLog(config.log)) {
    lcm_->Subscribe<fogslam::location_update_t>(
        kPoseChannel,
        [this](const fogslam::location_update_t& m) {
          if (m.step == waiting_) waiting_ = -1;
          last_pose_ = m;
        },
        true);
  }

  void Poll(bool edge_heard) {
    if (finished_ || !edge_heard || waiting_ >= 0 || failed_) return;
    if (held_) {
      // --realtime: the scan goes out at its recorded time after the first one.
      if (Now() - start_s_ < held_scan_.ipc_timestamp - first_ts_) return;
      held_ = false;
      Send(held_scan_);
      return;
    }
    fogslam_io::LaserScan scan;
    for (;;) {
      if ((config_.max_scans > 0 && read_ >= config_.max_scans) || !reader_->Next(&scan)) {
        if (step_ == 0) throw std::runtime_error(config_.log + ": no laser scans");
        fogslam::control_t end{};
        end.command = "end";
        end.step = step_ - 1;
        lcm_->PublishReliable(kEndChannel, &end, config_.edge_id, [this] { failed_ = true; });
        finished_ = true;
        return;
      }
      ++read_;
      fogslam_io::Pose2D u;
      bool first = false;
      if (!gate_.Offer(scan.odom, &u, &first)) continue;
      if (first) {
        first_ts_ = scan.ipc_timestamp;
        start_s_ = Now();
      }
      fogslam::scan_t m{};
      m.step = step_++;
      m.ipc_timestamp = scan.ipc_timestamp;
      m.odom_x = scan.odom.x;
      m.odom_y = scan.odom.y;
      m.odom_theta = scan.odom.theta;
      m.laser_x = scan.laser_offset.x;
      m.laser_y = scan.laser_offset.y;
      m.laser_theta = scan.laser_offset.theta;
      m.angle_min = scan.angle_min_rad;
      m.angle_increment = scan.angle_increment_rad;
      m.max_range = scan.max_range_m;
      m.u_x = u.x;
      m.u_y = u.y;
      m.u_theta = u.theta;
      m.plan_step = -1;
      m.ranges = scan.ranges_m;
      m.valid.assign(scan.valid.begin(), scan.valid.end());
      m.num_ranges = static_cast<int32_t>(m.ranges.size());
      if (config_.realtime && Now() - start_s_ < m.ipc_timestamp - first_ts_) {
        held_scan_ = m;
        held_ = true;
        return;
      }
      Send(m);
      return;
    }
  }
  void Send(fogslam::scan_t m) {
    lcm_->PublishReliable(kScanChannel, &m, config_.edge_id, [this] { failed_ = true; });
    waiting_ = m.step;
  }
  bool failed() const { return failed_; }

 private:
  TierConfig config_;
  SecureLcm* lcm_;
  fogslam_rbpf::MotionGate gate_;
  std::unique_ptr<fogslam_io::LogReaderInterface> reader_;
  int64_t read_ = 0, step_ = 0, waiting_ = -1;
  bool finished_ = false, failed_ = false;
  bool held_ = false;  // a scan waiting for its recorded time
  fogslam::scan_t held_scan_;
  double first_ts_ = 0.0, start_s_ = 0.0;
  fogslam::location_update_t last_pose_;
};

// The edge's bridge between the robot-edge link (A) and the edge-cloud link (B), when
// they are separate LCM buses: relays, byte for byte (the HMAC stays valid, it covers
// channel and payload), every message of a cloud worker from B to A, and from A to B the
// messages cloud workers consume (their own channels, acks, the edge's heartbeats and
// decisions). A message is relayed only away from the side its sender lives on, so
// nothing loops. Runs on its own thread with its own LCM instances.
class Bridge {
 public:
  Bridge(const std::string& a_url, const std::string& b_url, const std::vector<std::string>& b,
         const std::string& edge_id)
      : a_(a_url), b_(b_url), b_workers_(b.begin(), b.end()), edge_id_(edge_id) {
    if (!a_.good()) throw std::runtime_error("bridge: cannot open LCM at '" + a_url + "'");
    if (!b_.good()) throw std::runtime_error("bridge: cannot open LCM at '" + b_url + "'");
    a_.subscribeFunction(".*", &Bridge::FromA, this);
    b_.subscribeFunction(".*", &Bridge::FromB, this);
    thread_ = std::thread([this] { Loop(); });
  }
  ~Bridge() {
    stop_.store(true);
    thread_.join();
  }
  int64_t relayed() const { return relayed_.load(); }

 private:
  // The `sender` field: LCM encodes big-endian; after the 8-byte fingerprint come utime
  // (8 bytes) and the string's length (4 bytes, with its NUL) and characters.
  static std::string SenderOf(const lcm::ReceiveBuffer* rb) {
    const auto* d = static_cast<const uint8_t*>(rb->data);
    if (rb->data_size < 21) return "";
    const uint32_t len = (uint32_t{d[16]} << 24) | (uint32_t{d[17]} << 16) |
                         (uint32_t{d[18]} << 8) | uint32_t{d[19]};
    if (len < 1 || 20u + len > rb->data_size) return "";
    return std::string(reinterpret_cast<const char*>(d) + 20, len - 1);
  }
  static void FromA(const lcm::ReceiveBuffer* rb, const std::string& channel, Bridge* self) {
    const std::string sender = SenderOf(rb);
    if (sender.empty() || self->b_workers_.count(sender)) return;  // came from B: not back
    bool wanted = channel == kAckChannel || channel == kDecisionChannel ||
                  (channel == kHeartbeatChannel && sender == self->edge_id_);
    for (const auto& w : self->b_workers_) {
      const std::string suffix = "_" + w;
      wanted = wanted || (channel.size() > suffix.size() &&
                          channel.compare(channel.size() - suffix.size(), suffix.size(), suffix) == 0);
    }
    if (!wanted) return;
    self->b_.publish(channel, rb->data, rb->data_size);
    ++self->relayed_;
  }
  static void FromB(const lcm::ReceiveBuffer* rb, const std::string& channel, Bridge* self) {
    if (!self->b_workers_.count(SenderOf(rb))) return;  // relayed by us, or foreign
    self->a_.publish(channel, rb->data, rb->data_size);
    ++self->relayed_;
  }
  void Loop() {
    struct pollfd fds[2] = {{a_.getFileno(), POLLIN, 0}, {b_.getFileno(), POLLIN, 0}};
    while (!stop_.load()) {
      if (poll(fds, 2, 20) <= 0) continue;
      if (fds[0].revents & POLLIN) a_.handle();
      if (fds[1].revents & POLLIN) b_.handle();
    }
  }

  lcm::LCM a_, b_;
  std::set<std::string> b_workers_;
  std::string edge_id_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> relayed_{0};
  std::thread thread_;
};

}  // namespace

int RunTier(const TierConfig& config) {
  const auto errors = config.Validate();
  if (!errors.empty()) throw std::runtime_error("tier config: " + errors.front());
  fogslam_rbpf::FilterOptions options;
  if (!config.filter_config.empty()) options = fogslam_rbpf::LoadOptions(config.filter_config);
  SecureLcmOptions so;
  so.url = config.url;
  so.sender = config.worker_id;
  so.key = config.key;
  so.retransmit_after_s = config.retransmit_after_s;
  so.max_attempts = config.max_attempts;
  so.drop_probability = config.drop_probability;
  so.drop_seed = std::hash<std::string>()(config.worker_id);
  SecureLcm lcm(so);
  std::unique_ptr<Bridge> bridge;
  if (config.role == "edge" && !config.cloud_url.empty() && config.cloud_url != config.url)
    bridge = std::make_unique<Bridge>(config.url, config.cloud_url, config.cloud_workers,
                                      config.worker_id);
  Worker worker(config, options, &lcm);
  std::unique_ptr<Coordinator> coordinator;
  if (config.role == "edge") coordinator = std::make_unique<Coordinator>(config, options, &lcm, &worker);
  std::unique_ptr<Streamer> streamer;
  if (config.role == "robot") streamer = std::make_unique<Streamer>(config, options, &lcm);

  const double t0 = Now();
  std::atomic<int> worker_particles{0};
  std::atomic<int64_t> worker_last_step{-1};
  std::atomic<double> worker_step_s{0.0};
  double last_edge_s = 0.0;
  bool edge_heard = false;
  lcm.Subscribe<fogslam::heartbeat_t>(kHeartbeatChannel, [&](const fogslam::heartbeat_t& m) {
    if (m.sender == config.edge_id) {
      edge_heard = true;
      last_edge_s = Now();
    }
    if (coordinator) coordinator->OnHeartbeat(m);
  });
  // Heartbeats come from their own thread and LCM instance, so a tier busy stepping
  // particles for longer than the loss timeout is still heard.
  std::atomic<bool> stop_heartbeats{false};
  SecureLcmOptions hbo = so;
  hbo.drop_probability = 0.0;
  SecureLcm hb_lcm(hbo);
  std::thread heartbeats([&] {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    while (!stop_heartbeats.load()) {
      fogslam::heartbeat_t hb{};
      hb.role = config.role;
      hb.cores = cores;
      hb.memory_mb = RssMb();
      hb.max_particles = 0;
      const int n = worker_particles.load();
      hb.particle_step_s = n > 0 ? worker_step_s.load() / n : 0.0;
      hb.num_particles = n;
      hb.last_step = worker_last_step.load();
      try {
        hb_lcm.Publish(kHeartbeatChannel, &hb);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: heartbeat: %s\n", config.worker_id.c_str(), e.what());
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(config.heartbeat_period_s));
    }
  });
  struct Joiner {
    std::atomic<bool>* stop;
    std::thread* t;
    ~Joiner() {
      stop->store(true);
      t->join();
    }
  } joiner{&stop_heartbeats, &heartbeats};
  double next_link_stats = 0.0, shutdown_s = 0.0;
  int64_t stats_step = -1;
  int stats_particles = -1;
  for (;;) {
    if (lcm.Handle(2) < 0) {
      std::fprintf(stderr, "%s: LCM error\n", config.worker_id.c_str());
      return 1;
    }
    const double now = Now();
    if (config.exit_after_s > 0.0 && now - t0 > config.exit_after_s) raise(SIGKILL);
    worker_particles.store(worker.num_particles());
    worker_last_step.store(worker.last_step());
    worker_step_s.store(worker.last_step_s());
    if (worker.last_step() != stats_step || worker.num_particles() != stats_particles) {
      stats_step = worker.last_step();
      stats_particles = worker.num_particles();
      fogslam::tier_stats_t ts{};
      ts.role = config.role;
      ts.step = stats_step;
      ts.num_particles = worker.num_particles();
      ts.step_ms = 1000.0 * worker.last_step_s();
      ts.per_particle_ms = ts.num_particles > 0 ? ts.step_ms / ts.num_particles : 0.0;
      ts.rss_mb = RssMb();
      ts.tiles_held = worker.tiles_held();
      ts.rejected_messages = lcm.rejected().Total();
      lcm.Publish(kTierStatsChannel, &ts);
    }
    if (now >= next_link_stats) {
      next_link_stats = now + 0.5;
      fogslam::link_stats_t ls{};
      ls.link = config.role == "robot" ? "robot-edge" : config.role == "edge" ? "edge" : "edge-" + config.worker_id;
      for (const auto& [ch, b] : lcm.bytes_sent()) ls.bytes_sent += b;
      for (const auto& [ch, b] : lcm.bytes_received()) ls.bytes_received += b;
      ls.retransmissions = lcm.retransmissions();
      ls.bandwidth_mbps = config.role == "cloud" ? config.edge_cloud_mbps : config.robot_edge_mbps;
      lcm.Publish(kLinkStatsChannel, &ls);
    }
    if (streamer) {
      streamer->Poll(edge_heard);
      if (streamer->failed()) {
        std::fprintf(stderr, "%s: the edge never acknowledged a scan\n", config.worker_id.c_str());
        return 1;
      }
    }
    if (coordinator) {
      coordinator->Poll();
      if (coordinator->done()) return coordinator->exit_code();
    } else {
      if (worker.shutdown()) {
        if (shutdown_s == 0.0) shutdown_s = now;
        if (lcm.pending_reliable() == 0 || now - shutdown_s > 1.0) return 0;
      }
      const double silence_limit = std::max(10.0, 20.0 * config.loss_timeout_s);
      if (edge_heard && now - last_edge_s > silence_limit) {
        std::fprintf(stderr, "%s: the edge has been silent for %.1f s; exiting\n",
                     config.worker_id.c_str(), now - last_edge_s);
        return 1;
      }
      if (!edge_heard && now - t0 > 60.0) {
        std::fprintf(stderr, "%s: never heard the edge; exiting\n", config.worker_id.c_str());
        return 1;
      }
    }
  }
}

}  // namespace fogslam_tiers
