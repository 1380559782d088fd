// One tier: a Worker on every tier, the Coordinator on the edge, the scan streamer on
// the robot; heartbeats and statistics on LCM; on a thread of its own (tier.h).
#include "fogslam_tiers/tier.h"

#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "coordinator.h"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/link_stats_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/tier_stats_t.hpp"
#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_rbpf/coordination.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_rbpf/scan_matcher.h"
#include "fogslam_tiers/compute_cgroup.h"
#include "fogslam_tiers/lcm_url.h"
#include "fogslam_tiers/tier_config.h"
#include "robot_parts.h"
#include "worker.h"

namespace fogslam_tiers {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double RssMb() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss / 1024.0;
}

// The motion gate's decision for one scan read.
struct GateDecision {
  bool pass = false;
  bool first = false;
  fogslam_io::Pose2D u;
};

// The motion gate over the log as the streamer reads it (up to max_scans, 0: all), one
// decision per scan read. The robot gates the log once when it starts, so that it can
// tell the edge how many steps the run has (a battery is paced over them), and the streamer
// replays these decisions rather than gating again: with scan_odometry the gate matches
// every scan read (intel: about 4 s), work worth doing once.
std::vector<GateDecision> GateLog(const std::string& path, int64_t max_scans,
                                  const fogslam_io::ReaderOptions& reader,
                                  const fogslam_rbpf::FilterOptions& options) {
  auto source = CreateLogScanSource(path, max_scans, reader);
  fogslam_rbpf::MotionGate gate(options);
  fogslam_io::LaserScan scan;
  std::vector<GateDecision> decisions;
  while (source->Next(&scan) == ScanSourceInterface::Status::kScan) {
    GateDecision d;
    d.pass = gate.Offer(scan, &d.u, &d.first);
    decisions.push_back(d);
  }
  return decisions;
}

int64_t PassCount(const std::vector<GateDecision>& decisions) {
  return std::count_if(decisions.begin(), decisions.end(),
                       [](const GateDecision& d) { return d.pass; });
}

// The robot's streamer: takes the scans from its source, applies the motion gate (or,
// for a log, replays GateLog's decisions) and sends each scan that passes to the edge,
// one at a time (the next after the pose for the last came back: as fast as the pipeline
// allows).
class Streamer {
 public:
  Streamer(const TierConfig& config, const fogslam_rbpf::FilterOptions& options, SecureLcm* lcm,
           std::shared_ptr<ScanSourceInterface> source, bool from_log,
           std::vector<GateDecision> gated,
           std::function<void(const fogslam::location_update_t&)> on_pose)
      : config_(config),
        lcm_(lcm),
        gate_(options),
        source_(std::move(source)),
        from_log_(from_log),
        gated_(std::move(gated)),
        run_steps_(PassCount(gated_)),
        on_pose_(std::move(on_pose)) {
    lcm_->Subscribe<fogslam::location_update_t>(
        kPoseChannel,
        [this](const fogslam::location_update_t& m) {
          if (m.step == waiting_) waiting_ = -1;
          last_pose_ = m;
          if (on_pose_) on_pose_(m);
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
      ScanSourceInterface::Status status = ScanSourceInterface::Status::kEnd;
      if (!(config_.max_scans > 0 && read_ >= config_.max_scans)) status = source_->Next(&scan);
      if (status == ScanSourceInterface::Status::kPending) return;
      if (status == ScanSourceInterface::Status::kEnd) {
        if (step_ == 0)
          throw std::runtime_error((from_log_ ? config_.log : "the scan source") +
                                   ": no laser scans");
        fogslam::control_t end{};
        end.command = "end";
        end.step = step_ - 1;
        lcm_->PublishReliable(kEndChannel, &end, config_.edge_id, [this] { failed_ = true; });
        finished_ = true;
        return;
      }
      ++read_;
      GateDecision gate;
      if (gated_.empty()) {
        gate.pass = gate_.Offer(scan, &gate.u, &gate.first);
      } else if (static_cast<size_t>(read_) <= gated_.size()) {
        gate = gated_[static_cast<size_t>(read_ - 1)];
      } else {
        throw std::logic_error(config_.log + ": more scans than when the log was gated");
      }
      if (!gate.pass) continue;
      const fogslam_io::Pose2D& u = gate.u;
      if (gate.first) {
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
      m.run_steps = run_steps_;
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
  fogslam_rbpf::MotionGate gate_;  // live sources only
  std::shared_ptr<ScanSourceInterface> source_;
  bool from_log_;
  std::vector<GateDecision> gated_;  // a log's decisions, one per scan read; empty: live
  int64_t run_steps_;                // 0: not known
  std::function<void(const fogslam::location_update_t&)> on_pose_;
  int64_t read_ = 0, step_ = 0, waiting_ = -1;
  bool finished_ = false, failed_ = false;
  bool held_ = false;  // a scan waiting for its recorded time
  fogslam::scan_t held_scan_;
  double first_ts_ = 0.0, start_s_ = 0.0;
  fogslam::location_update_t last_pose_;
};

// The edge's bridge between the robot-edge link (A) and the edge-cloud link (B), when
// they are separate LCM buses. The edge's own SecureLcm is on both (its messages to a
// cloud worker, and its acks of theirs, go straight onto B), so the bridge carries what
// the robot and the cloud send each other, the edge's broadcasts (heartbeats, decisions)
// for the cloud, and, for watchers on A (lcm-spy, lcm-logger), every message of a cloud
// worker. It relays byte for byte (the HMAC stays valid: it covers channel and payload),
// and only away from the side the sender lives on, so nothing loops. Only authentic
// messages are relayed (their HMAC checked first): a foreign sender on one link cannot
// put its traffic on the other.
//
// On A it listens through the edge's own LCM instance (handled by the tier's loop, which
// waits at most 2 ms at a time and steps particles on other threads), subscribed to the
// channels it may relay only: LCM's udpm provider takes in every datagram sent to a bus
// once per instance, in a thread of its own, so a second instance on A would take in all
// the robot-edge traffic (and a flood on it) a second time. LCM's receive thread drops the
// channels not subscribed to before they are queued. On B, which carries only the tiers'
// own traffic, it has an instance and a thread of its own.
class Bridge {
 public:
  // `a` is the edge's instance on A; it must outlive the bridge and be handled (its
  // handlers run) on one thread.
  // `prefix`: the channel prefix of the robot whose tiers it bridges (SecureLcmOptions),
  // "" for a run of one robot; another robot's channels are not relayed.
  Bridge(lcm::LCM* a, const std::string& b_url, const std::vector<std::string>& b,
         const std::string& edge_id, const std::string& key, const std::string& prefix = "")
      : b_url_(b_url),
        a_(a),
        b_(b_url),
        b_workers_(b.begin(), b.end()),
        edge_id_(edge_id),
        prefix_(prefix),
        auth_(key) {
    if (!b_.good()) throw std::runtime_error("bridge: cannot open LCM at '" + b_url + "'");
    a_sub_ = a_->subscribeFunction(prefix + RelayedFromA(b), &Bridge::FromA, this);
    b_.subscribeFunction(prefix + ".*", &Bridge::FromB, this);
    thread_ = std::thread([this] { Loop(); });
  }
  ~Bridge() {
    stop_.store(true);
    thread_.join();
    a_->unsubscribe(a_sub_);
  }
  int64_t relayed() const { return relayed_.load(); }

  // One LCM subscription (a regular expression LCM anchors at both ends) for the channels
  // FromA may relay: acks, decisions, heartbeats, and every channel addressed to a worker
  // on B ("..._<worker>"). One, not one per pattern: two that matched the same channel
  // would relay its messages twice.
  static std::string RelayedFromA(const std::vector<std::string>& b) {
    std::string workers;
    for (const auto& w : b) {
      if (!workers.empty()) workers += "|";
      for (const char c : w) {
        if (!std::isalnum(static_cast<unsigned char>(c))) workers += '\\';
        workers += c;
      }
    }
    return std::string("(?:") + kAckChannel + "|" + kDecisionChannel + "|" + kHeartbeatChannel +
           "|.*_(?:" + workers + "))";
  }

 private:
  static void FromA(const lcm::ReceiveBuffer* rb, const std::string& channel, Bridge* self) {
    const std::string sender = MessageSender(rb);
    if (sender.empty() || self->b_workers_.count(sender)) return;  // came from B: not back
    // The edge's acks on A answer the robot; those for the cloud went onto B directly.
    const std::string& p = self->prefix_;
    bool wanted = (channel == p + kAckChannel && sender != self->edge_id_) ||
                  channel == p + kDecisionChannel ||
                  (channel == p + kHeartbeatChannel && sender == self->edge_id_);
    for (const auto& w : self->b_workers_) {
      const std::string suffix = "_" + w;
      wanted =
          wanted || (channel.size() > suffix.size() &&
                     channel.compare(channel.size() - suffix.size(), suffix.size(), suffix) == 0);
    }
    if (!wanted || !self->Authentic(rb, channel)) return;
    self->b_.publish(channel, rb->data, rb->data_size);
    ++self->relayed_;
  }
  static void FromB(const lcm::ReceiveBuffer* rb, const std::string& channel, Bridge* self) {
    if (!self->b_workers_.count(MessageSender(rb))) return;  // relayed by us, or foreign
    if (!self->Authentic(rb, channel)) return;
    self->a_->publish(channel, rb->data, rb->data_size);
    ++self->relayed_;
  }
  bool Authentic(const lcm::ReceiveBuffer* rb, const std::string& channel) const {
    return auth_.VerifyEncoded(channel, static_cast<const uint8_t*>(rb->data), rb->data_size);
  }
  void Loop() {
    const bool b_tcpq = IsTcpqUrl(b_url_);
    int b_tuned = -1;
    while (!stop_.load()) {
      // Each time: LCM's TCP provider opens a new socket when it reconnects.
      if (b_tcpq) TuneTcpq(b_, &b_tuned);
      struct pollfd fd = {b_.getFileno(), POLLIN, 0};
      if (poll(&fd, 1, 20) <= 0) continue;
      if (fd.revents & POLLIN) b_.handle();
    }
  }

  std::string b_url_;
  lcm::LCM* a_;
  lcm::Subscription* a_sub_ = nullptr;
  lcm::LCM b_;
  std::set<std::string> b_workers_;
  std::string edge_id_;
  std::string prefix_;
  MessageAuthenticator auth_;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> relayed_{0};
  std::thread thread_;
};

class LogScanSource : public ScanSourceInterface {
 public:
  LogScanSource(const std::string& path, int64_t max_scans, const fogslam_io::ReaderOptions& reader)
      : reader_(fogslam_io::OpenLog(path, reader)), max_scans_(max_scans) {}
  Status Next(fogslam_io::LaserScan* scan) override {
    if (max_scans_ > 0 && read_ >= max_scans_) return Status::kEnd;
    if (!reader_->Next(scan)) return Status::kEnd;
    ++read_;
    return Status::kScan;
  }

 private:
  std::unique_ptr<fogslam_io::LogReaderInterface> reader_;
  int64_t max_scans_, read_ = 0;
};

// Forwards to a policy owned elsewhere (the Coordinator owns its policy).
class SharedPolicy : public fogslam_offload::PolicyInterface {
 public:
  explicit SharedPolicy(std::shared_ptr<const fogslam_offload::PolicyInterface> policy)
      : policy_(std::move(policy)) {}
  std::string Name() const override { return policy_->Name(); }
  fogslam_offload::SolveResult Decide(const fogslam_offload::Model& model,
                                      const fogslam_offload::Migration* migration) const override {
    return policy_->Decide(model, migration);
  }
  bool AdaptsToEstimates() const override { return policy_->AdaptsToEstimates(); }
  bool SharedLoadChanged() const override { return policy_->SharedLoadChanged(); }

 private:
  std::shared_ptr<const fogslam_offload::PolicyInterface> policy_;
};

TierEstimate ToEstimate(const fogslam::location_update_t& m) {
  TierEstimate e;
  e.step = m.step;
  e.ipc_timestamp = m.ipc_timestamp;
  e.pose = {m.x, m.y, m.theta};
  e.map_to_odom = {m.map_to_odom[0], m.map_to_odom[1], m.map_to_odom[2]};
  e.odom = fogslam_io::Compose(fogslam_io::Inverse(e.map_to_odom), e.pose);
  for (int i = 0; i < 9; ++i) e.covariance[i] = m.covariance[i];
  e.neff = m.neff;
  return e;
}

class Tier : public TierInterface {
 public:
  Tier(const TierConfig& config, TierOptions options)
      : config_(config), options_(std::move(options)) {}
  ~Tier() override { Stop(); }

  void Start() override;
  void Stop() override;
  int Wait() override;
  bool running() const override { return running_.load(); }
  void RequestMap() override { map_requested_.store(true); }

 private:
  int Loop();
  void OnEstimate(const fogslam::location_update_t& m);
  // on_map with a held copy of the best particle, when one is here; on the edge, when
  // none is (not final), starts rebuilding the best particle's map from its lineage off
  // this thread (true: done or started).
  bool MaybeMap(bool final);
  // (edge) on_map with the rebuilt map once it is ready; with wait, after waiting for it
  // and without calling on_map (the run's end).
  void CollectRebuiltMap(bool wait);
  void StopHeartbeats();

  const TierConfig config_;
  TierOptions options_;
  bool started_ = false;
  std::unique_ptr<SecureLcm> lcm_, hb_lcm_;
  std::unique_ptr<Bridge> bridge_;
  std::unique_ptr<Worker> worker_;
  std::unique_ptr<Coordinator> coordinator_;
  std::unique_ptr<Streamer> streamer_;
  std::thread loop_thread_, heartbeat_thread_;
  std::atomic<bool> stop_{false}, stop_heartbeats_{false}, running_{false};
  std::atomic<bool> map_requested_{false};
  std::atomic<int> worker_particles_{0};
  std::atomic<int64_t> worker_last_step_{-1};
  std::atomic<double> worker_step_s_{0.0};
  // Loop thread only.
  double last_edge_s_ = 0.0;
  bool edge_heard_ = false;
  std::optional<TierEstimate> estimate_;  // the newest
  int64_t mapped_step_ = -1;              // step of the last on_map
  double last_map_s_ = -1e300;
  double map_resolution_m_ = 0.05;
  // (edge) The best particle's map being rebuilt from its lineage on map_thread_, for the
  // estimate it was started at; map_ready_ once it is in rebuilt_map_ (null: it failed).
  std::thread map_thread_;
  std::atomic<bool> map_ready_{false};
  std::mutex map_mutex_;
  std::unique_ptr<mrpt::maps::COccupancyGridMap2D> rebuilt_map_;
  std::optional<TierEstimate> rebuilt_for_;
  // The loop's end.
  std::mutex mutex_;
  std::condition_variable ended_cv_;
  bool ended_ = false;
  int exit_code_ = 0;
  std::exception_ptr error_;
};

void Tier::Start() {
  if (started_) throw std::logic_error("tier " + config_.worker_id + ": Start() called twice");
  started_ = true;
  const auto errors = ValidateTierConfig(config_, options_.source != nullptr);
  if (!errors.empty()) throw std::runtime_error("tier config: " + errors.front());
  fogslam_rbpf::FilterOptions filter;
  if (options_.filter) {
    filter = *options_.filter;
  } else if (!config_.filter_config.empty()) {
    filter = fogslam_rbpf::LoadOptions(config_.filter_config);
  }
  map_resolution_m_ = filter.resolution_m;
  SecureLcmOptions so;
  so.url = config_.url;
  so.sender = config_.worker_id;
  so.key = config_.key;
  so.retransmit_after_s = config_.retransmit_after_s;
  so.max_attempts = config_.max_attempts;
  so.drop_probability = config_.drop_probability;
  so.drop_seed = std::hash<std::string>()(config_.worker_id);
  so.channel_prefix = RobotChannelPrefix(config_.robot_index);
  const bool two_buses =
      config_.role == "edge" && !config_.cloud_url.empty() && config_.cloud_url != config_.url;
  if (two_buses) {
    // The edge talks to its cloud workers on their bus directly; the bridge carries only
    // what the robot and the cloud send each other, and the cloud's traffic for watchers.
    so.far_url = config_.cloud_url;
    so.far_senders = config_.cloud_workers;
  }
  lcm_ = std::make_unique<SecureLcm>(so);
  if (two_buses)
    bridge_ = std::make_unique<Bridge>(&lcm_->raw(), config_.cloud_url, config_.cloud_workers,
                                       config_.worker_id, config_.key, so.channel_prefix);
  worker_ = std::make_unique<Worker>(config_, filter, lcm_.get());
  if (config_.role == "edge") {
    // The coordinator shares this thread: its worker steps on another one, so the other
    // tiers' results are taken in (and timed) while the edge's particles are stepped.
    worker_->SetAsyncStep(config_.edge_async_step);
    coordinator_ = std::make_unique<Coordinator>(config_, filter, lcm_.get(), worker_.get());
    if (options_.policy) coordinator_->SetPolicy(std::make_unique<SharedPolicy>(options_.policy));
    coordinator_->on_update = [this](const fogslam::location_update_t& m) { OnEstimate(m); };
    // Losses are declared on a thread of their own, on time however busy this loop is.
    SecureLcmOptions wo = so;
    wo.sender = config_.worker_id + "-liveness";
    wo.drop_seed = std::hash<std::string>()(wo.sender);
    coordinator_->WatchLiveness(wo, [this](const LivenessWatcher::Event& e) {
      if (e.worker == config_.edge_id) return;
      std::fprintf(stderr, "%s: liveness: %s lost (silent %.3f s > loss_timeout_s %.3f s)\n",
                   config_.worker_id.c_str(), e.worker.c_str(), e.silent_s, config_.loss_timeout_s);
      if (options_.callbacks.on_tier_lost) options_.callbacks.on_tier_lost(e.worker, e.silent_s);
    });
  }
  if (config_.role == "robot") {
    const bool from_log = options_.source == nullptr;
    std::shared_ptr<ScanSourceInterface> source = options_.source;
    // The log as `fogslam slam` reads it: the filter config's [reader] section applies
    // (e.g. mit-killian.ini's odometry_lead_s).
    std::vector<GateDecision> gated;
    if (from_log) {
      const fogslam_io::ReaderOptions reader =
          config_.filter_config.empty() ? fogslam_io::ReaderOptions{}
                                        : fogslam_rbpf::LoadReaderOptions(config_.filter_config);
      source = CreateLogScanSource(config_.log, 0, reader);
      // The scans tell the edge where the run ends (battery pacing).
      gated = GateLog(config_.log, config_.max_scans, reader, filter);
      std::fprintf(stderr, "%s: %s: %lld steps to process%s\n", config_.worker_id.c_str(),
                   config_.log.c_str(), static_cast<long long>(PassCount(gated)),
                   config_.max_scans > 0 ? " (max_scans applied)" : "");
    }
    streamer_ = std::make_unique<Streamer>(
        config_, filter, lcm_.get(), std::move(source), from_log, std::move(gated),
        [this](const fogslam::location_update_t& m) { OnEstimate(m); });
  }
  lcm_->Subscribe<fogslam::heartbeat_t>(kHeartbeatChannel, [this](const fogslam::heartbeat_t& m) {
    if (m.sender == config_.edge_id) {
      edge_heard_ = true;
      last_edge_s_ = Now();
    }
    if (coordinator_) coordinator_->OnHeartbeat(m);
  });
  // Heartbeats come from their own thread and LCM instance, so a tier busy stepping
  // particles for longer than the loss timeout is still heard.
  SecureLcmOptions hbo = so;
  hbo.drop_probability = 0.0;
  hbo.far_url.clear();  // heartbeats are broadcasts: on `url`, bridged to the cloud's bus
  hbo.far_senders.clear();
  // Publish only: a receiving instance would take in every datagram on the bus for nothing.
  hbo.receive = ReceiveMode::kPublishOnly;
  hb_lcm_ = std::make_unique<SecureLcm>(hbo);
  running_.store(true);
  heartbeat_thread_ = std::thread([this] {
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    while (!stop_heartbeats_.load()) {
      fogslam::heartbeat_t hb{};
      hb.role = config_.role;
      hb.cores = cores;
      hb.memory_mb = RssMb();
      hb.max_particles = 0;
      const int n = worker_particles_.load();
      hb.particle_step_s = n > 0 ? worker_step_s_.load() / n : 0.0;
      hb.num_particles = n;
      hb.last_step = worker_last_step_.load();
      try {
        hb_lcm_->Publish(kHeartbeatChannel, &hb);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: heartbeat: %s\n", config_.worker_id.c_str(), e.what());
      }
      // Sleeps in short pieces so Stop() does not wait a whole period.
      const double until = Now() + config_.heartbeat_period_s;
      while (!stop_heartbeats_.load() && Now() < until)
        std::this_thread::sleep_for(
            std::chrono::duration<double>(std::min(0.02, std::max(0.0, until - Now()))));
    }
  });
  loop_thread_ = std::thread([this] {
    int code = 1;
    std::exception_ptr error;
    try {
      code = Loop();
      // What this tier refused, for benchmarks of hostile senders (the edge's summary.json
      // has its own).
      const RejectionCounters& r = lcm_->rejected();
      std::fprintf(stderr,
                   "%s: rejected %lld messages (bad HMAC %lld, undecodable %lld, replayed %lld)\n",
                   config_.worker_id.c_str(), static_cast<long long>(r.Total()),
                   static_cast<long long>(r.bad_hmac), static_cast<long long>(r.undecodable),
                   static_cast<long long>(r.replayed));
    } catch (const std::exception& e) {
      // Said here: unwinding tears down LCM, which can abort on its own.
      std::fprintf(stderr, "%s: %s\n", config_.worker_id.c_str(), e.what());
      error = std::current_exception();
    } catch (...) {
      error = std::current_exception();
    }
    StopHeartbeats();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      ended_ = true;
      exit_code_ = code;
      error_ = error;
    }
    running_.store(false);
    ended_cv_.notify_all();
    if (!stop_.load() && options_.callbacks.on_finished) options_.callbacks.on_finished(code);
  });
}

void Tier::StopHeartbeats() {
  stop_heartbeats_.store(true);
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
}

void Tier::Stop() {
  stop_.store(true);
  if (loop_thread_.joinable()) loop_thread_.join();
  if (map_thread_.joinable()) map_thread_.join();
  StopHeartbeats();
  running_.store(false);
  // Reverse order of construction: nothing is left that could use the LCM links.
  streamer_.reset();
  coordinator_.reset();
  worker_.reset();
  hb_lcm_.reset();
  bridge_.reset();
  lcm_.reset();
}

int Tier::Wait() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!started_) throw std::logic_error("tier " + config_.worker_id + ": Wait() before Start()");
  ended_cv_.wait(lock, [this] { return ended_; });
  if (error_) std::rethrow_exception(error_);
  return exit_code_;
}

void Tier::OnEstimate(const fogslam::location_update_t& m) {
  estimate_ = ToEstimate(m);
  if (options_.callbacks.on_estimate) options_.callbacks.on_estimate(*estimate_);
}

bool Tier::MaybeMap(bool final) {
  if (!estimate_ || !options_.callbacks.on_map) return false;
  // The particle that gave the estimate, or a copy of it made by resampling: same pose
  // (the estimate carries the pose bit for bit), so same map.
  const fogslam_rbpf::Particle* best = nullptr;
  for (const auto& [id, p] : worker_->held()) {
    if (p.pose.x == estimate_->pose.x && p.pose.y == estimate_->pose.y &&
        p.pose.theta == estimate_->pose.theta) {
      best = &p;
      break;
    }
  }
  if (best != nullptr) {
    mrpt::maps::COccupancyGridMap2D grid;
    best->map.ExportTo(&grid);
    options_.callbacks.on_map(grid, *estimate_, final);
    mapped_step_ = estimate_->step;
    return true;
  }
  // The edge holds every scan and every particle's lineage (poses): it maps the best
  // particle wherever that is, as RebuildLineage does, on a thread of its own and at its
  // compute rate, so that this loop goes on relaying and the map is the held one's cell
  // for cell. The final map is the final best particle, brought here.
  if (final || !coordinator_ || map_thread_.joinable()) return false;
  std::shared_ptr<const fogslam_rbpf::TrajectoryNode> head = coordinator_->BestHead();
  if (!head || static_cast<int64_t>(head->step) != estimate_->step ||
      head->pose.x != estimate_->pose.x || head->pose.y != estimate_->pose.y ||
      head->pose.theta != estimate_->pose.theta)
    return false;
  auto scans = worker_->LineageScans(head.get());
  if (scans.empty()) return false;
  rebuilt_for_ = *estimate_;
  map_ready_.store(false);
  map_thread_ = std::thread([this, head, scans = std::move(scans)] {
    std::unique_ptr<mrpt::maps::COccupancyGridMap2D> grid;
    try {
      ComputeScope compute;
      fogslam_rbpf::TiledGrid map(map_resolution_m_);
      const auto lineage = fogslam_rbpf::LineageOf(head.get());
      for (size_t k = 0; k < lineage.size(); ++k)
        fogslam_rbpf::InsertScan(*scans[k], lineage[k]->pose, &map);
      grid = std::make_unique<mrpt::maps::COccupancyGridMap2D>();
      map.ExportTo(grid.get());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: rebuilding the best particle's map: %s\n",
                   config_.worker_id.c_str(), e.what());
      grid.reset();
    }
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      rebuilt_map_ = std::move(grid);
    }
    map_ready_.store(true);
  });
  return true;
}

void Tier::CollectRebuiltMap(bool wait) {
  if (!map_thread_.joinable() || (!wait && !map_ready_.load())) return;
  map_thread_.join();
  std::unique_ptr<mrpt::maps::COccupancyGridMap2D> grid;
  {
    std::lock_guard<std::mutex> lock(map_mutex_);
    grid = std::move(rebuilt_map_);
  }
  // (A held copy may have given a later step's map meanwhile.)
  if (wait || !grid || !rebuilt_for_ || rebuilt_for_->step <= mapped_step_) return;
  options_.callbacks.on_map(*grid, *rebuilt_for_, false);
  mapped_step_ = rebuilt_for_->step;
}

int Tier::Loop() {
  const double t0 = Now();
  double next_link_stats = 0.0, shutdown_s = 0.0;
  int64_t stats_step = -1;
  int stats_particles = -1;
  int64_t tiles_in_memory = 0;
  double tiles_counted_s = -1e300;
  SecureLcm& lcm = *lcm_;
  Worker& worker = *worker_;
  while (!stop_.load()) {
    // While the edge's own worker steps off this thread, its end wakes this loop.
    if (lcm.Handle(2, worker.stepping() ? worker.wake_fd() : -1) < 0) {
      std::fprintf(stderr, "%s: LCM error\n", config_.worker_id.c_str());
      return 1;
    }
    worker.Poll();  // installs particles whose rebuilt maps are ready
    const double now = Now();
    if (config_.exit_after_s > 0.0 && now - t0 > config_.exit_after_s) raise(SIGKILL);
    worker_particles_.store(worker.num_particles());
    worker_last_step_.store(worker.last_step());
    worker_step_s_.store(worker.last_step_s());
    // (Not while a step is in flight: the particles are being written.)
    if (!worker.stepping() &&
        (worker.last_step() != stats_step || worker.num_particles() != stats_particles)) {
      stats_step = worker.last_step();
      stats_particles = worker.num_particles();
      fogslam::tier_stats_t ts{};
      ts.role = config_.role;
      ts.step = stats_step;
      ts.num_particles = worker.num_particles();
      ts.step_ms = 1000.0 * worker.last_step_s();
      ts.per_particle_ms = ts.num_particles > 0 ? ts.step_ms / ts.num_particles : 0.0;
      ts.rss_mb = RssMb();
      // Counted over every particle's map: at most once a second.
      if (now - tiles_counted_s >= 1.0) {
        tiles_in_memory = worker.tiles_in_memory();
        tiles_counted_s = now;
      }
      ts.tiles_held = tiles_in_memory;
      ts.rejected_messages = lcm.rejected().Total();
      lcm.Publish(kTierStatsChannel, &ts);
    }
    if (now >= next_link_stats) {
      next_link_stats = now + 0.5;
      fogslam::link_stats_t ls{};
      ls.link = config_.role == "robot"  ? "robot-edge"
                : config_.role == "edge" ? "edge"
                                         : "edge-" + config_.worker_id;
      for (const auto& [ch, b] : lcm.bytes_sent()) ls.bytes_sent += b;
      for (const auto& [ch, b] : lcm.bytes_received()) ls.bytes_received += b;
      ls.retransmissions = lcm.retransmissions();
      ls.bandwidth_mbps =
          config_.role == "cloud" ? config_.edge_cloud_mbps : config_.robot_edge_mbps;
      lcm.Publish(kLinkStatsChannel, &ls);
    }
    CollectRebuiltMap(false);
    if (options_.callbacks.on_map && estimate_ && estimate_->step != mapped_step_ &&
        !worker.stepping()) {
      const bool requested = map_requested_.load();
      const bool due = options_.map_period_s > 0.0 && now - last_map_s_ >= options_.map_period_s;
      if ((requested || due) && MaybeMap(false)) {
        map_requested_.store(false);
        last_map_s_ = now;
      }
    }
    if (streamer_) {
      streamer_->Poll(edge_heard_);
      if (streamer_->failed()) {
        std::fprintf(stderr, "%s: the edge never acknowledged a scan\n", config_.worker_id.c_str());
        return 1;
      }
    }
    if (coordinator_) {
      coordinator_->Poll();
      if (coordinator_->done()) {
        CollectRebuiltMap(true);
        if (coordinator_->exit_code() == 0) MaybeMap(true);
        return coordinator_->exit_code();
      }
    } else {
      if (worker.shutdown()) {
        if (shutdown_s == 0.0) shutdown_s = now;
        if (lcm.pending_reliable() == 0 || now - shutdown_s > 1.0) return 0;
      }
      const double silence_limit = std::max(10.0, 20.0 * config_.loss_timeout_s);
      if (edge_heard_ && now - last_edge_s_ > silence_limit) {
        std::fprintf(stderr, "%s: the edge has been silent for %.1f s; exiting\n",
                     config_.worker_id.c_str(), now - last_edge_s_);
        return 1;
      }
      if (!edge_heard_ && now - t0 > 60.0) {
        std::fprintf(stderr, "%s: never heard the edge; exiting\n", config_.worker_id.c_str());
        return 1;
      }
    }
  }
  return 0;  // Stop()
}

}  // namespace

PushScanSource::PushScanSource(size_t max_queued) : max_queued_(std::max<size_t>(1, max_queued)) {}

void PushScanSource::Push(const fogslam_io::LaserScan& scan) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (closed_) return;
  ++pushed_;
  if (queue_.size() >= max_queued_) {
    queue_.pop_front();
    ++dropped_;
  }
  queue_.push_back(scan);
}

void PushScanSource::Close() {
  std::lock_guard<std::mutex> lock(mutex_);
  closed_ = true;
}

int64_t PushScanSource::pushed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return pushed_;
}

int64_t PushScanSource::dropped() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dropped_;
}

ScanSourceInterface::Status PushScanSource::Next(fogslam_io::LaserScan* scan) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (queue_.empty()) return closed_ ? Status::kEnd : Status::kPending;
  *scan = std::move(queue_.front());
  queue_.pop_front();
  return Status::kScan;
}

std::unique_ptr<ScanSourceInterface> CreateLogScanSource(const std::string& path, int64_t max_scans,
                                                         const fogslam_io::ReaderOptions& reader) {
  return std::make_unique<LogScanSource>(path, max_scans, reader);
}

std::vector<std::string> ValidateTierConfig(const TierConfig& config, bool has_scan_source) {
  std::vector<std::string> errors = config.Validate();
  if (config.robots > 1)
    errors.push_back("robots: a tier is one robot's; a process serving " +
                     std::to_string(config.robots) + " robots runs one tier per robot (RunTier)");
  if (has_scan_source && config.role == "robot" && config.log.empty()) {
    // TierConfig::Validate's "log: ..." is about the log the robot would read.
    errors.erase(std::remove_if(errors.begin(), errors.end(),
                                [](const std::string& e) { return e.rfind("log:", 0) == 0; }),
                 errors.end());
  }
  return errors;
}

std::unique_ptr<TierInterface> CreateTier(const TierConfig& config, TierOptions options) {
  const auto errors = ValidateTierConfig(config, options.source != nullptr);
  if (!errors.empty()) throw std::runtime_error("tier config: " + errors.front());
  return std::make_unique<Tier>(config, std::move(options));
}

int RunTier(const TierConfig& config) {
  if (config.robots > 1) return RunRobotParts(config);
  auto tier = CreateTier(config);
  tier->Start();
  return tier->Wait();
}

}  // namespace fogslam_tiers
