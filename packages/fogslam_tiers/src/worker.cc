#include "worker.h"

#include <mrpt/io/CMemoryStream.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <mrpt/serialization/CArchive.h>
#include <sys/eventfd.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <future>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <unordered_set>

#include "fogslam/step_result_t.hpp"
#include "fogslam_rbpf/coordination.h"
#include "fogslam_tiers/compute_cgroup.h"
#include "fogslam_tiers/tile_codec.h"

namespace fogslam_tiers {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Tiles per reply message: keeps each LCM message well under a megabyte, so one lost
// fragment costs one batch, not the whole transfer.
constexpr size_t kTilesPerMessage = 96;

fogslam_io::LaserScan LaserScanOf(const fogslam::scan_t& m) {
  fogslam_io::LaserScan scan;
  scan.ipc_timestamp = m.ipc_timestamp;
  scan.odom = {m.odom_x, m.odom_y, m.odom_theta};
  scan.laser_offset = {m.laser_x, m.laser_y, m.laser_theta};
  scan.angle_min_rad = m.angle_min;
  scan.angle_increment_rad = m.angle_increment;
  scan.max_range_m = m.max_range;
  scan.ranges_m = m.ranges;
  scan.valid.assign(m.valid.begin(), m.valid.end());
  return scan;
}

// CPU seconds the calling thread has used.
double ThreadCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

bool SamePose(const fogslam_io::Pose2D& a, const fogslam_io::Pose2D& b) {
  return std::memcmp(&a.x, &b.x, sizeof(double)) == 0 &&
         std::memcmp(&a.y, &b.y, sizeof(double)) == 0 &&
         std::memcmp(&a.theta, &b.theta, sizeof(double)) == 0;
}

}  // namespace

Worker::Worker(const TierConfig& config, const fogslam_rbpf::FilterOptions& options, SecureLcm* lcm)
    : config_(config),
      options_(options),
      lcm_(lcm),
      // Only the pool's threads step particles, and they stay in the compute group: a
      // cgroup move per step costs a grace period (0.1-4 ms measured here under load),
      // on the step's critical path.
      pool_(
          config.threads,
          [] {
            try {
              ComputeCgroup::Enter();
            } catch (const std::exception& e) {  // reported by the check below
            }
          },
          /*caller_computes=*/false) {
  ComputeCgroup::CheckOrThrow();                      // the testbed's cgroups, when it set them
  wake_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);  // -1: the loop polls instead
  const std::string& me = config_.worker_id;
  lcm_->Subscribe<fogslam::particle_assignment_t>(
      For(kAssignPrefix, me), [this](const auto& m) { Run([this, m] { OnAssignment(m); }); }, true);
  lcm_->Subscribe<fogslam::scan_t>(
      For(kWorkPrefix, me), [this](const auto& m) { Run([this, m] { OnScan(m); }); }, true);
  lcm_->Subscribe<fogslam::resampling_plan_t>(
      For(kPlanPrefix, me), [this](const auto& m) { Run([this, m] { OnPlan(m); }); }, true);
  lcm_->Subscribe<fogslam::particle_migration_t>(
      For(kMigrationPrefix, me), [this](const auto& m) { Run([this, m] { OnMigration(m); }); },
      true);
  lcm_->Subscribe<fogslam::tile_request_t>(
      For(kTileRequestPrefix, me), [this](const auto& m) { Run([this, m] { OnTileRequest(m); }); },
      true);
  lcm_->Subscribe<fogslam::particle_migration_t>(
      For(kTilesPrefix, me), [this](const auto& m) { Run([this, m] { OnTiles(m); }); }, true);
  lcm_->Subscribe<fogslam::control_t>(
      For(kControlPrefix, me), [this](const auto& m) { Run([this, m] { OnControl(m); }); }, true);
}

Worker::~Worker() {
  if (step_job_ && step_job_->done.valid()) step_job_->done.wait();  // it reads the particles
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

const fogslam_rbpf::Particle* Worker::Find(uint64_t id) const {
  auto it = held_.find(id);
  return it == held_.end() ? nullptr : &it->second;
}

Worker::MigrationBytes Worker::migration_bytes() const {
  MigrationBytes b;
  b.migrations = migrated_bytes_;
  b.requests = request_bytes_;
  b.replies = reply_bytes_;
  auto migration_channel = [](const std::string& ch) {
    for (const char* prefix : {kMigrationPrefix, kTileRequestPrefix, kTilesPrefix})
      if (ch.rfind(std::string(prefix) + "_", 0) == 0) return true;
    return false;
  };
  int64_t sent = 0;
  for (const auto& [ch, n] : lcm_->bytes_sent())
    if (migration_channel(ch)) sent += n;
  b.resends = sent - b.migrations - b.requests - b.replies;
  for (const auto& [ch, n] : lcm_->ack_bytes_sent())
    if (migration_channel(ch)) b.acks += n;
  return b;
}

int64_t Worker::tiles_held() const { return static_cast<int64_t>(store_.size()); }

int64_t Worker::tiles_in_memory() const {
  std::unordered_set<const fogslam_rbpf::Tile*> tiles;
  for (const auto& [id, p] : held_) {
    for (int j = 0; j < p.map.tiles_h(); ++j)
      for (int i = 0; i < p.map.tiles_w(); ++i)
        if (const auto& t = p.map.tile_slot(i, j)) tiles.insert(t.get());
  }
  for (const fogslam_rbpf::TileStore* s : {&store_, &received_tiles_})
    for (const auto& [h, t] : *s) tiles.insert(t.get());
  return static_cast<int64_t>(tiles.size());
}

void Worker::RebuildStore() {
  store_.clear();
  for (const auto& [id, p] : held_) fogslam_rbpf::AddTiles(p.map, &store_);
  for (const auto& [h, t] : received_tiles_) store_.emplace(h, t);
}

void Worker::OnAssignment(const fogslam::particle_assignment_t& m) {
  if (m.worker != config_.worker_id) return;
  held_.clear();
  expected_.clear();
  incoming_.clear();
  for (int32_t id : m.particle_ids) {
    fogslam_rbpf::Particle p;
    p.id = static_cast<uint64_t>(id);
    p.map = fogslam_rbpf::TiledGrid(options_.resolution_m);
    held_.emplace(p.id, std::move(p));
  }
  next_step_ = m.step;
  plan_step_ = -1;
  prev_heads_.clear();
  RebuildStore();
  Progress();
}

void Worker::OnScan(const fogslam::scan_t& m) {
  if (m.plan_step == kHistoryPlanStep) {  // a scan this worker asked for: never stepped
    scans_.emplace(m.step, m);
    if (history_wanted_.erase(m.step) > 0) {
      ++history_received_;
      history_activity_s_ = Now();
      Progress();  // a rebuild that waited for it
    }
    return;
  }
  scans_.emplace(m.step, m);
  if (m.step < next_step_ && next_step_ >= 0) return;  // already stepped (a late resend)
  queued_[m.step] = m;
  Progress();
}

void Worker::OnPlan(const fogslam::resampling_plan_t& m) {
  if (m.step <= plan_step_) return;
  // A plan builds on the particles of the one before: it waits until that one was
  // carried out and its migrations have all arrived (under loss the final fetch can
  // overtake the last resampling). A worker holding nothing (a rejoined one) takes
  // whatever comes: it can be nobody's holder.
  const bool holds = !held_.empty() || !expected_.empty();
  if (!expected_.empty() || (holds && m.previous_step > plan_step_)) {
    pending_plans_[m.step] = m;
    return;
  }
  plan_step_ = m.step;
  // Receivers of the previous plan's migrations may still ask for tiles (the final
  // fetch follows the last resampling at once): keep that plan's tiles one plan longer.
  outbox_prev_ = std::move(outbox_);
  outbox_.clear();
  expected_.clear();
  // The particles held now are the anchors of this plan's replays.
  prev_heads_.clear();
  for (const auto& [id, p] : held_) prev_heads_[id] = p.head;
  sent_prev_ = std::move(sent_);
  sent_.clear();
  rebuilt_maps_.clear();
  const bool anchored = config_.migrate_by_replay &&
                        m.anchor_ids.size() == static_cast<size_t>(m.num_children) &&
                        m.anchor_steps.size() == static_cast<size_t>(m.num_children);
  std::map<uint64_t, fogslam_rbpf::Particle> next;
  const std::string& me = config_.worker_id;
  for (int k = 0; k < m.num_children; ++k) {
    const uint64_t child_id = static_cast<uint64_t>(m.child_ids[k]);
    const uint64_t parent_id = static_cast<uint64_t>(m.parent_ids[k]);
    const std::string& dest = m.destinations[k];
    auto it = held_.find(parent_id);
    if (it == held_.end()) {
      if (dest == me) expected_.insert(child_id);
      continue;
    }
    const fogslam_rbpf::Particle& parent = it->second;
    fogslam_rbpf::Particle child;
    child.id = child_id;
    child.pose = parent.pose;
    // A child with its parent's id is the same particle moved (keeps its weight); a new
    // id is a resampled copy (weight reset), exactly as Filter::Resample.
    child.log_weight = child_id == parent_id ? parent.log_weight : 0.0;
    child.map = parent.map;
    child.head = parent.head;
    if (dest == me) {
      next.emplace(child_id, std::move(child));
      continue;
    }
    fogslam::particle_migration_t mig{};
    mig.destination = dest;
    mig.step = m.step;
    mig.particle_id = static_cast<int32_t>(child_id);
    mig.log_weight = child.log_weight;
    mig.x = child.pose.x;
    mig.y = child.pose.y;
    mig.theta = child.pose.theta;
    mig.trajectory_head = child.head ? static_cast<int64_t>(child.head->step) : -1;
    mig.resolution = static_cast<float>(child.map.resolution());
    mig.tile_size = fogslam_rbpf::kTileSize;
    mig.num_tile_refs = 0;  // the hashes travel inside `state` (SerializeParticle)
    mig.num_tiles = 0;      // the receiver asks for the tiles it lacks
    // By replay where the lineage allows (the receiver rebuilds the map from its scans
    // and the trajectory nodes it lacks), else the whole state with the tile hashes.
    std::string raw;
    try {
      if (!config_.migrate_by_replay) throw std::invalid_argument("replay off");
      raw = fogslam_rbpf::SerializeReplay(child, anchored ? m.anchor_ids[k] : -1,
                                          anchored ? m.anchor_steps[k] : -1, Odometry(),
                                          config_.replay_recompute);
    } catch (const std::invalid_argument&) {
      raw = fogslam_rbpf::SerializeParticle(child);
    }
    mig.state = Pack(raw);
    mig.state_bytes = static_cast<int32_t>(mig.state.size());
    migrated_bytes_ +=
        lcm_->PublishReliable(For(kMigrationPrefix, dest), &mig, dest,
                              LogGiveUp(config_.worker_id, For(kMigrationPrefix, dest)));
    ++migrations_sent_;
    fogslam_rbpf::AddTiles(child.map, &outbox_);
    sent_.emplace(child_id, child);
    if (config_.measure_full_map) {
      const auto key = std::make_pair(m.step, parent_id);
      auto c = full_map_cache_.find(key);
      if (c == full_map_cache_.end()) c = full_map_cache_.emplace(key, FullMapBytes(child)).first;
      full_map_bytes_ += c->second;
    }
  }
  held_.swap(next);
  next_step_ = m.step + 1;
  // Migrations of an older plan that never completed are void now.
  for (auto it = incoming_.begin(); it != incoming_.end();) {
    if (it->second.step < m.step)
      it = incoming_.erase(it);
    else
      ++it;
  }
  // Tiles that came before this plan (its migrations can overtake it) are kept.
  RebuildStore();
  full_map_cache_.clear();
  for (const auto& [id, in] : incoming_) RequestMissing(in);
  Progress();
}

const fogslam_rbpf::PreparedScan* Worker::Prepared(int64_t step) {
  auto it = prepared_.find(step);
  if (it != prepared_.end()) return it->second.get();
  auto s = scans_.find(step);
  if (s == scans_.end()) return nullptr;
  auto p = std::make_shared<fogslam_rbpf::PreparedScan>(
      fogslam_rbpf::PrepareScan(LaserScanOf(s->second), options_));
  return prepared_.emplace(step, std::move(p)).first->second.get();
}

bool Worker::MeasureInsertCost(int64_t step, double* insert_s, double* step_s) {
  if (stepping_ || step < 1) return false;
  const fogslam_rbpf::PreparedScan* first = Prepared(0);
  const fogslam_rbpf::PreparedScan* scan = Prepared(step);
  auto s0 = scans_.find(0), s = scans_.find(step);
  if (first == nullptr || scan == nullptr || s0 == scans_.end() || s == scans_.end()) return false;
  ComputeScope compute;  // at this tier's rate, as its steps and replays run
  fogslam_rbpf::Particle base;
  const fogslam_io::LaserScan scan0 = LaserScanOf(s0->second);
  fogslam_rbpf::InitParticle(*first, scan0.odom, scan0.ipc_timestamp, &base);
  const fogslam_io::Pose2D u{s->second.u_x, s->second.u_y, s->second.u_theta};
  std::vector<double> inserts, steps;
  for (int k = 0; k < 5; ++k) {
    fogslam_rbpf::Particle a = base;
    a.id = static_cast<uint64_t>(k);
    double t0 = Now();
    fogslam_rbpf::StepParticle(options_, *scan, u, static_cast<uint64_t>(config_.seed),
                               static_cast<uint64_t>(step), &a);
    steps.push_back(Now() - t0);
    fogslam_rbpf::Particle b = base;
    t0 = Now();
    fogslam_rbpf::InsertScan(*scan, a.pose, &b.map);
    inserts.push_back(Now() - t0);
  }
  // The fastest of each: a timing can only come out longer than the work (preempted, or
  // throttled when the quota ran out mid-way: a 0.07 ms insertion then reads as the rest
  // of the 5 ms period). The median of five did not hold: aces at 60, once in 106 runs,
  // read 2.9 ms for an insertion of 0.06-0.11, so the broker took every replay as 5
  // particle steps an insertion and kept each resampling's children where they were.
  *insert_s = *std::min_element(inserts.begin(), inserts.end());
  *step_s = *std::min_element(steps.begin(), steps.end());
  return *step_s > 0.0;
}

fogslam_rbpf::OdometryLookup Worker::Odometry() const {
  return [this](uint64_t step, fogslam_io::Pose2D* u) {
    auto it = scans_.find(static_cast<int64_t>(step));
    if (it == scans_.end()) return false;
    *u = {it->second.u_x, it->second.u_y, it->second.u_theta};
    return true;
  };
}

Worker::RebuildResult Worker::Rebuild(const std::string& bytes, fogslam_rbpf::Particle* out,
                                      std::vector<int64_t>* missing) {
  using fogslam_rbpf::TrajectoryNode;
  const fogslam_rbpf::ReplayRecord rec = fogslam_rbpf::ParseReplay(bytes);
  auto job = jobs_.find(rec.id);
  if (job == jobs_.end()) {
    std::shared_ptr<const TrajectoryNode> head;
    if (rec.anchor_id == -2) {
      auto it = provided_.find(rec.id);
      if (it == provided_.end()) return RebuildResult::kFailed;
      head = it->second;
    } else if (rec.anchor_id >= 0) {
      // A particle held before the plan, or a child of this plan installed here already.
      const uint64_t a = static_cast<uint64_t>(rec.anchor_id);
      auto it = prev_heads_.find(a);
      if (it != prev_heads_.end()) {
        head = it->second;
      } else if (held_.count(a)) {
        head = held_.at(a).head;
      } else {
        return expected_.count(a) ? RebuildResult::kWait : RebuildResult::kFailed;
      }
      while (head && static_cast<int64_t>(head->step) > rec.anchor_step) head = head->parent;
    }
    if (rec.anchor_step >= 0 && (!head || static_cast<int64_t>(head->step) != rec.anchor_step))
      return RebuildResult::kFailed;
    if (rec.anchor_step < 0) head.reset();
    // Everything the job reads, gathered here (the LCM handlers own these maps).
    RebuildJob in;
    in.anchor = head;
    const auto lineage = fogslam_rbpf::LineageOf(head.get());
    // Scans this tier never saw (it was cut off or restarted while they went by): the
    // edge has them all.
    missing->clear();
    for (int64_t step = 0; step <= rec.head_step; ++step)
      if (!scans_.count(step)) missing->push_back(step);
    if (!missing->empty()) return RebuildResult::kNeedScans;
    for (int64_t step = 0; step <= rec.head_step; ++step) {
      if (step < static_cast<int64_t>(lineage.size()) &&
          static_cast<int64_t>(lineage[step]->step) != step)
        return RebuildResult::kFailed;
      auto scan = scans_.find(step);
      if (scan == scans_.end() || Prepared(step) == nullptr) return RebuildResult::kFailed;
      in.scans.push_back(prepared_.at(step));
      in.u.push_back({scan->second.u_x, scan->second.u_y, scan->second.u_theta});
      in.odom.push_back({scan->second.odom_x, scan->second.odom_y, scan->second.odom_theta});
      in.timestamps.push_back(scan->second.ipc_timestamp);
    }
    auto cached = rebuilt_maps_.find(rec.map_digest);
    if (rec.anchor_step == rec.head_step && head && cached != rebuilt_maps_.end()) {
      // Nothing travels (a sibling of a particle rebuilt here): its map is that one's.
      if (!SamePose(head->pose, rec.pose)) return RebuildResult::kFailed;
      out->id = rec.id;
      out->pose = rec.pose;
      out->log_weight = rec.log_weight;
      out->map = cached->second;
      out->head = std::move(head);
      return RebuildResult::kDone;
    }
    // The steps run on their own thread (a long lineage takes a while; the LCM handlers
    // must stay short): Poll() picks the result up.
    const fogslam_rbpf::FilterOptions options = options_;
    const uint64_t seed = static_cast<uint64_t>(config_.seed);
    jobs_.emplace(rec.id, std::async(std::launch::async, [rec, in = std::move(in), options, seed] {
                    ComputeScope compute;  // a replay is the tier's computation
                    return RunRebuild(rec, in, options, seed);
                  }));
    return RebuildResult::kWait;
  }
  if (job->second.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
    return RebuildResult::kWait;
  fogslam_rbpf::Particle p = job->second.get();
  jobs_.erase(job);
  if (!p.head || static_cast<int64_t>(p.head->step) != rec.head_step ||
      !SamePose(p.head->pose, rec.pose) ||
      fogslam_rbpf::TrajectoryDigest(p.head.get(), rec.anchor_step) != rec.trajectory_digest ||
      fogslam_rbpf::MapDigest(p.map) != rec.map_digest)
    return RebuildResult::kFailed;
  rebuilt_maps_.emplace(rec.map_digest, p.map);
  out->id = rec.id;
  out->pose = rec.pose;
  out->log_weight = rec.log_weight;
  out->map = std::move(p.map);
  out->head = std::move(p.head);
  return RebuildResult::kDone;
}

bool Worker::AwaitScans(const std::vector<int64_t>& steps) {
  const double now = Now();
  std::vector<int64_t> ask;
  bool waiting = false;
  for (int64_t s : steps) {
    if (history_wanted_.count(s))
      waiting = true;
    else
      ask.push_back(s);
  }
  if (history_given_up_) return false;
  if (waiting && now - history_activity_s_ > kHistoryWaitS) {
    history_wanted_.clear();  // the edge does not answer: whole states from now on
    history_given_up_ = true;
    return false;
  }
  if (ask.empty()) return true;
  fogslam::control_t c{};
  c.command = "scans";
  c.step = ask.back();
  for (size_t i = 0; i < ask.size();) {  // runs of consecutive steps, as [first, last] pairs
    size_t j = i;
    while (j + 1 < ask.size() && ask[j + 1] == ask[j] + 1) ++j;
    c.particle_ids.push_back(static_cast<int32_t>(ask[i]));
    c.particle_ids.push_back(static_cast<int32_t>(ask[j]));
    i = j + 1;
  }
  c.num_ids = static_cast<int32_t>(c.particle_ids.size());
  lcm_->PublishReliable(kScanRequestChannel, &c, config_.edge_id,
                        LogGiveUp(config_.worker_id, kScanRequestChannel));
  history_wanted_.insert(ask.begin(), ask.end());
  history_requested_ += static_cast<int64_t>(ask.size());
  history_activity_s_ = now;
  std::fprintf(stderr, "%s: asked the edge for %zu scans this tier never saw (steps %lld-%lld)\n",
               config_.worker_id.c_str(), ask.size(), static_cast<long long>(ask.front()),
               static_cast<long long>(ask.back()));
  return true;
}

fogslam_rbpf::Particle Worker::RunRebuild(const fogslam_rbpf::ReplayRecord& rec,
                                          const RebuildJob& in,
                                          const fogslam_rbpf::FilterOptions& options,
                                          uint64_t seed) {
  using fogslam_rbpf::TrajectoryNode;
  fogslam_rbpf::Particle p;
  p.map = fogslam_rbpf::TiledGrid(rec.resolution);
  // The anchor's map: its lineage's scans at its poses.
  const auto lineage = fogslam_rbpf::LineageOf(in.anchor.get());
  for (size_t k = 0; k < lineage.size(); ++k)
    fogslam_rbpf::InsertScan(*in.scans[k], lineage[k]->pose, &p.map);
  p.head = in.anchor;
  if (in.anchor) p.pose = in.anchor->pose;
  const fogslam_rbpf::OdometryLookup odometry = [&in](uint64_t step, fogslam_io::Pose2D* u) {
    if (step >= in.u.size()) return false;
    *u = in.u[step];
    return true;
  };
  size_t sent = 0;
  for (int64_t step = rec.anchor_step + 1; step <= rec.head_step; ++step) {
    const uint64_t id = rec.step_ids[static_cast<size_t>(step - rec.anchor_step - 1)];
    const fogslam_rbpf::PreparedScan& scan = *in.scans[static_cast<size_t>(step)];
    if (id == TrajectoryNode::kUnknownParticle) {
      fogslam_io::Pose2D q;
      if (!fogslam_rbpf::DecodeReplayPose(rec, sent++, static_cast<uint64_t>(step), p.pose,
                                          odometry, &q)) {
        p.head.reset();  // fails the checks
        return p;
      }
      fogslam_rbpf::InsertScan(scan, q, &p.map);
      p.pose = q;
      p.head = std::make_shared<const TrajectoryNode>(
          std::move(p.head), static_cast<uint64_t>(step), in.timestamps[step], q);
      continue;
    }
    // The step exactly as the tier that made it ran it.
    p.id = id;
    if (step == 0)
      fogslam_rbpf::InitParticle(scan, in.odom[0], in.timestamps[0], &p);
    else
      fogslam_rbpf::StepParticle(options, scan, in.u[static_cast<size_t>(step)], seed,
                                 static_cast<uint64_t>(step), &p);
    auto node = std::make_shared<TrajectoryNode>(p.head->parent, p.head->step, p.head->timestamp,
                                                 p.head->pose);
    node->particle_id = id;
    p.head = std::move(node);
  }
  return p;
}

std::vector<std::shared_ptr<const fogslam_rbpf::PreparedScan>> Worker::LineageScans(
    const fogslam_rbpf::TrajectoryNode* head) {
  std::vector<std::shared_ptr<const fogslam_rbpf::PreparedScan>> scans;
  if (head == nullptr) return scans;
  const auto lineage = fogslam_rbpf::LineageOf(head);
  scans.reserve(lineage.size());
  for (size_t k = 0; k < lineage.size(); ++k) {
    const int64_t step = static_cast<int64_t>(lineage[k]->step);
    if (lineage[k]->step != k || Prepared(step) == nullptr) return {};
    scans.push_back(prepared_.at(step));
  }
  return scans;
}

bool Worker::RebuildLineage(const std::shared_ptr<const fogslam_rbpf::TrajectoryNode>& head,
                            fogslam_rbpf::Particle* out) {
  if (!head) return false;
  fogslam_rbpf::TiledGrid map(options_.resolution_m);
  const auto lineage = fogslam_rbpf::LineageOf(head.get());
  for (size_t k = 0; k < lineage.size(); ++k) {
    const fogslam_rbpf::PreparedScan* scan = Prepared(static_cast<int64_t>(lineage[k]->step));
    if (lineage[k]->step != k || scan == nullptr) return false;
    fogslam_rbpf::InsertScan(*scan, lineage[k]->pose, &map);
  }
  out->pose = head->pose;
  out->log_weight = 0.0;
  out->map = std::move(map);
  out->head = head;
  return true;
}

void Worker::Restore(const std::vector<uint64_t>& ids, const fogslam_rbpf::Particle& p,
                     int64_t next_step, int64_t plan_step) {
  plan_step_ = std::max(plan_step_, plan_step);
  while (!pending_plans_.empty() && pending_plans_.begin()->first <= plan_step_)
    pending_plans_.erase(pending_plans_.begin());
  held_.clear();
  expected_.clear();
  incoming_.clear();
  for (uint64_t id : ids) {
    fogslam_rbpf::Particle copy = p;
    copy.id = id;
    held_.emplace(id, std::move(copy));
  }
  next_step_ = next_step;
  RebuildStore();
  Progress();
}

void Worker::Run(std::function<void()> handler) {
  if (stepping_) {
    deferred_.push_back(std::move(handler));
  } else {
    handler();
  }
}

void Worker::Poll() {
  if (stepping_) {
    // Once the step's thread said it is done, only its return is left: wait for that.
    if (!step_job_->finished.load() &&
        step_job_->done.wait_for(std::chrono::seconds(0)) != std::future_status::ready)
      return;
    last_step_s_ = step_job_->done.get();
    last_cpu_s_ = std::accumulate(step_job_->cpu_s.begin(), step_job_->cpu_s.end(), 0.0);
    std::unique_ptr<StepJob> job = std::move(step_job_);
    stepping_ = false;
    FinishStep(job->scan, job->ps, job->results);
    // What came in meanwhile, in order (a handler may start the next step: the rest wait
    // for that one).
    std::deque<std::function<void()>> later;
    later.swap(deferred_);
    while (!later.empty()) {
      std::function<void()> h = std::move(later.front());
      later.pop_front();
      Run(std::move(h));
    }
    if (!stepping_) Progress();  // the next queued scan, if its turn came
    return;
  }
  // Rebuilds waiting for scans from the edge: once the wait is over they fall back.
  if (!history_wanted_.empty() && Now() - history_activity_s_ > kHistoryWaitS) {
    history_wanted_.clear();  // (also when the rebuilds that wanted them were abandoned)
    history_given_up_ = true;
    Progress();
    return;
  }
  for (auto it = jobs_.begin(); it != jobs_.end();) {
    if (it->second.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      ++it;
    } else if (!incoming_.count(it->first)) {
      it = jobs_.erase(it);  // its migration was abandoned or superseded
    } else {
      Progress();
      return;
    }
  }
}

void Worker::RequestMissing(const Incoming& in) {
  if (fogslam_rbpf::IsReplayRecord(in.state)) return;  // rebuilt, not assembled from tiles
  fogslam::tile_request_t req{};
  req.holder = in.holder;
  for (uint64_t h : fogslam_rbpf::MissingTiles(in.state, store_)) {
    if (requested_.insert(h).second) req.hashes.push_back(static_cast<int64_t>(h));
  }
  req.num_hashes = static_cast<int32_t>(req.hashes.size());
  if (req.num_hashes > 0)
    request_bytes_ +=
        lcm_->PublishReliable(For(kTileRequestPrefix, in.holder), &req, in.holder,
                              LogGiveUp(config_.worker_id, For(kTileRequestPrefix, in.holder)));
}

int64_t Worker::FullMapBytes(const fogslam_rbpf::Particle& p) {
  mrpt::maps::COccupancyGridMap2D grid;
  p.map.ExportTo(&grid);
  mrpt::io::CMemoryStream buf;
  auto arch = mrpt::serialization::archiveFrom(buf);
  arch << grid;
  const std::string raw(static_cast<const char*>(buf.getRawBufferData()),
                        static_cast<size_t>(buf.getTotalBytesCount()));
  return static_cast<int64_t>(Pack(raw).size());  // the same zlib level as the tiles
}

void Worker::OnMigration(const fogslam::particle_migration_t& m) {
  if (m.destination != config_.worker_id) return;
  Incoming in;
  in.holder = m.sender;
  in.step = m.step;
  const uint64_t id = static_cast<uint64_t>(m.particle_id);
  try {
    in.state = Unpack(m.state);
    if (fogslam_rbpf::IsReplayRecord(in.state)) {
      if (fogslam_rbpf::ParseReplay(in.state).id != id)
        throw std::runtime_error("replay record for another particle");
    } else {
      fogslam_rbpf::MissingTiles(in.state, store_);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: dropped a malformed migration from %s: %s\n",
                 config_.worker_id.c_str(), m.sender.c_str(), e.what());
    return;
  }
  if (m.step < plan_step_) return;  // of a plan already superseded
  if (!fogslam_rbpf::IsReplayRecord(in.state)) RequestMissing(in);
  incoming_[id] = std::move(in);
  Progress();
}

void Worker::OnTileRequest(const fogslam::tile_request_t& m) {
  if (m.holder != config_.worker_id) return;
  // Whole states for particles whose rebuild failed at the receiver.
  for (int32_t id : m.state_ids) {
    const fogslam_rbpf::Particle* p = nullptr;
    for (const auto* sent : {&sent_, &sent_prev_}) {
      auto it = sent->find(static_cast<uint64_t>(id));
      if (it != sent->end()) p = &it->second;
    }
    if (p == nullptr) continue;  // not ours (any more): the receiver's plan is void
    fogslam::particle_migration_t r{};
    r.destination = m.sender;
    r.particle_id = id;
    r.tile_size = fogslam_rbpf::kTileSize;
    r.state = Pack(fogslam_rbpf::SerializeParticle(*p));
    r.state_bytes = static_cast<int32_t>(r.state.size());
    reply_bytes_ +=
        lcm_->PublishReliable(For(kTilesPrefix, m.sender), &r, m.sender,
                              LogGiveUp(config_.worker_id, For(kTilesPrefix, m.sender)));
  }
  fogslam::particle_migration_t reply{};
  reply.destination = m.sender;
  reply.particle_id = -1;
  reply.tile_size = fogslam_rbpf::kTileSize;
  std::vector<const fogslam_rbpf::Tile*> batch;
  auto flush = [&] {
    if (reply.tiles.empty()) return;
    reply.num_tiles = static_cast<int32_t>(reply.tiles.size());
    reply.batch = CompressTiles(batch);
    reply.batch_bytes = static_cast<int32_t>(reply.batch.size());
    reply_bytes_ +=
        lcm_->PublishReliable(For(kTilesPrefix, m.sender), &reply, m.sender,
                              LogGiveUp(config_.worker_id, For(kTilesPrefix, m.sender)));
    reply.tiles.clear();
    batch.clear();
  };
  auto find = [&](uint64_t h) -> const fogslam_rbpf::Tile* {
    for (const fogslam_rbpf::TileStore* s : {&outbox_, &outbox_prev_, &store_}) {
      auto it = s->find(h);
      if (it != s->end()) return it->second.get();
    }
    return nullptr;
  };
  for (int64_t h : m.hashes) {
    const fogslam_rbpf::Tile* tile = find(static_cast<uint64_t>(h));
    if (tile == nullptr) continue;  // not ours (any more): the receiver's plan is void
    fogslam::tile_t t{};
    t.hash = h;
    t.num_bytes = 0;  // the cells travel in the batch
    reply.tiles.push_back(std::move(t));
    batch.push_back(tile);
    if (reply.tiles.size() >= kTilesPerMessage) flush();
  }
  flush();
}

void Worker::OnTiles(const fogslam::particle_migration_t& m) {
  if (m.particle_id >= 0 && m.state_bytes > 0) {  // a whole state asked for
    auto it = incoming_.find(static_cast<uint64_t>(m.particle_id));
    if (it == incoming_.end()) return;
    try {
      std::string state = Unpack(m.state);
      fogslam_rbpf::MissingTiles(state, store_);
      it->second.state = std::move(state);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: dropped a malformed state from %s: %s\n", config_.worker_id.c_str(),
                   m.sender.c_str(), e.what());
      return;
    }
    RequestMissing(it->second);
    Progress();
    return;
  }
  std::vector<std::shared_ptr<fogslam_rbpf::Tile>> batch;
  if (m.batch_bytes > 0) {
    try {
      batch = DecompressTiles(m.batch, m.tiles.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: dropped a bad tile batch from %s: %s\n", config_.worker_id.c_str(),
                   m.sender.c_str(), e.what());
      return;
    }
  }
  for (size_t i = 0; i < m.tiles.size(); ++i) {
    const auto& t = m.tiles[i];
    std::shared_ptr<fogslam_rbpf::Tile> tile;
    try {
      tile = t.num_bytes > 0 || batch.empty() ? DecompressTile(t.data) : batch[i];
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: dropped a bad tile from %s: %s\n", config_.worker_id.c_str(),
                   m.sender.c_str(), e.what());
      continue;
    }
    if (tile->Hash() != static_cast<uint64_t>(t.hash)) {
      std::fprintf(stderr, "%s: tile from %s does not match its hash\n", config_.worker_id.c_str(),
                   m.sender.c_str());
      continue;
    }
    received_tiles_.emplace(tile->Hash(), tile);
    store_.emplace(tile->Hash(), tile);
  }
  Progress();
}

void Worker::OnControl(const fogslam::control_t& m) {
  if (m.command == "shutdown") {
    shutdown_ = true;
    // The migration bytes by part, in the tier's log (summary.json has the total).
    const MigrationBytes b = migration_bytes();
    if (b.Total() > 0)
      std::fprintf(stderr,
                   "%s: migration bytes sent: %lld migrations, %lld requests, %lld tiles and "
                   "states, %lld resends, %lld acks; %lld rebuilt here, %lld fell back\n",
                   config_.worker_id.c_str(), static_cast<long long>(b.migrations),
                   static_cast<long long>(b.requests), static_cast<long long>(b.replies),
                   static_cast<long long>(b.resends), static_cast<long long>(b.acks),
                   static_cast<long long>(rebuilt_), static_cast<long long>(fallbacks_));
  } else if (m.command == "abandon") {
    for (int32_t id : m.particle_ids) {
      expected_.erase(static_cast<uint64_t>(id));
      incoming_.erase(static_cast<uint64_t>(id));
    }
    Progress();
  } else if (m.command == "rejoin") {
    // The edge declared this tier lost and hears it again (a cut link that came back):
    // to the edge it holds nothing, and the plans it missed will never come. It starts
    // afresh from the edge's plan `m.step`, unless it carried out a later plan already
    // (that plan overtook this message).
    if (m.step < plan_step_) return;
    std::fprintf(stderr,
                 "%s: the edge had declared this tier lost; dropping %zu particles (plan %lld), "
                 "resuming after plan %lld\n",
                 config_.worker_id.c_str(), held_.size(), static_cast<long long>(plan_step_),
                 static_cast<long long>(m.step));
    held_.clear();
    expected_.clear();
    history_given_up_ = false;  // the edge is back: it can resend what this tier missed
    // Migrations and scans of plans after m.step (they can overtake this message) stay.
    for (auto it = incoming_.begin(); it != incoming_.end();)
      it = it->second.step <= m.step ? incoming_.erase(it) : std::next(it);
    for (auto it = queued_.begin(); it != queued_.end();)
      it = it->second.plan_step <= m.step ? queued_.erase(it) : std::next(it);
    prev_heads_.clear();
    sent_.clear();
    sent_prev_.clear();
    outbox_.clear();
    outbox_prev_.clear();
    rebuilt_maps_.clear();
    plan_step_ = m.step;
    next_step_ = -1;  // nothing to step until a plan gives this tier particles
    RebuildStore();
    Progress();  // drops pending plans up to m.step, carries out a later one
  }
}

void Worker::Progress() {
  if (stepping_) return;  // Poll() carries on once the step in flight is done
  for (auto it = expected_.begin(); it != expected_.end();) {
    auto in = incoming_.find(*it);
    if (in == incoming_.end()) {
      ++it;
      continue;
    }
    fogslam_rbpf::Particle p;
    if (fogslam_rbpf::IsReplayRecord(in->second.state)) {
      if (in->second.state_requested) {
        ++it;
        continue;
      }
      std::vector<int64_t> missing;
      RebuildResult r = Rebuild(in->second.state, &p, &missing);
      if (r == RebuildResult::kWait) {  // its anchor, a sibling, is not installed yet
        ++it;
        continue;
      }
      if (r == RebuildResult::kNeedScans) {
        if (AwaitScans(missing)) {  // asked the edge for them: they are on their way
          ++it;
          continue;
        }
        std::fprintf(stderr,
                     "%s: %zu scans particle %llu needs did not come from the edge within "
                     "%.1f s; asking for its whole state instead\n",
                     config_.worker_id.c_str(), missing.size(),
                     static_cast<unsigned long long>(*it), kHistoryWaitS);
        r = RebuildResult::kFailed;
      }
      if (r == RebuildResult::kFailed) {
        // Something the rebuild needs is not here (a scan this tier never saw, say):
        // ask the holder for the whole state and then the tiles.
        in->second.state_requested = true;
        ++fallbacks_;
        fogslam::tile_request_t req{};
        req.holder = in->second.holder;
        req.state_ids.push_back(static_cast<int32_t>(*it));
        req.num_states = 1;
        request_bytes_ += lcm_->PublishReliable(
            For(kTileRequestPrefix, req.holder), &req, req.holder,
            LogGiveUp(config_.worker_id, For(kTileRequestPrefix, req.holder)));
        ++it;
        continue;
      }
      ++rebuilt_;
    } else {
      if (!fogslam_rbpf::MissingTiles(in->second.state, store_).empty()) {
        ++it;
        continue;
      }
      p = fogslam_rbpf::DeserializeParticle(in->second.state, store_);
    }
    incoming_.erase(in);
    provided_.erase(*it);
    held_[*it] = std::move(p);
    it = expected_.erase(it);
  }
  while (!pending_plans_.empty() && pending_plans_.begin()->first <= plan_step_)
    pending_plans_.erase(pending_plans_.begin());
  if (expected_.empty() && !pending_plans_.empty() &&
      (pending_plans_.begin()->second.previous_step <= plan_step_ || held_.empty())) {
    const fogslam::resampling_plan_t plan = pending_plans_.begin()->second;
    pending_plans_.erase(pending_plans_.begin());
    OnPlan(plan);  // runs Progress again
    return;
  }
  if (!expected_.empty() || next_step_ < 0) return;
  if (incoming_.empty()) {
    received_tiles_.clear();  // all installed: the held particles keep what they use
    requested_.clear();
    rebuilt_maps_.clear();
  }
  for (auto it = queued_.begin(); it != queued_.end();) {
    if (it->first < next_step_) {
      it = queued_.erase(it);
      continue;
    }
    // A scan after a plan this worker has not seen yet waits for that plan.
    if (it->first != next_step_ || it->second.plan_step > plan_step_) break;
    StepScan(it->second);
    next_step_ = it->first + 1;
    it = queued_.erase(it);
    if (stepping_) break;  // finished by Poll()
  }
}

void Worker::StepScan(const fogslam::scan_t& m) {
  const double t0 = Now();
  auto job = std::make_unique<StepJob>();
  job->scan = m;
  const fogslam_io::LaserScan scan = LaserScanOf(m);
  const fogslam_rbpf::PreparedScan* prepared = Prepared(m.step);
  const fogslam_io::Pose2D u{m.u_x, m.u_y, m.u_theta};
  for (auto& [id, p] : held_) job->ps.push_back(&p);
  job->results.resize(job->ps.size());
  job->cpu_s.assign(job->ps.size(), 0.0);
  // Reads only the particles (and the prepared scan, which the maps never drop).
  auto work = [this, t0, scan, prepared, u, step = m.step, ps = job->ps,
               results = job->results.data(), cpu = job->cpu_s.data()] {
    pool_.ParallelFor(static_cast<int>(ps.size()), [&](int i) {
      const double c0 = ThreadCpuS();
      if (step == 0) {
        fogslam_rbpf::InitParticle(*prepared, scan.odom, scan.ipc_timestamp, ps[i]);
        results[i].matched = true;
      } else {
        results[i] =
            fogslam_rbpf::StepParticle(options_, *prepared, u, static_cast<uint64_t>(config_.seed),
                                       static_cast<uint64_t>(step), ps[i]);
      }
      cpu[i] = ThreadCpuS() - c0;
    });
    // Each node records the id it was stepped with, so a receiver can recompute it.
    for (fogslam_rbpf::Particle* p : ps) {
      if (!p->head || p->head->particle_id == p->id) continue;
      auto node = std::make_shared<fogslam_rbpf::TrajectoryNode>(p->head->parent, p->head->step,
                                                                 p->head->timestamp, p->head->pose);
      node->particle_id = p->id;
      p->head = std::move(node);
    }
    const double s = Now() - t0;
    return s;
  };
  if (async_step_) {
    StepJob* j = job.get();
    job->done = std::async(std::launch::async, [work = std::move(work), j, fd = wake_fd_] {
      const double s = work();
      j->finished.store(true);
      if (fd >= 0) {
        const uint64_t one = 1;
        if (::write(fd, &one, sizeof(one)) < 0) {
        }  // the loop's poll times out instead
      }
      return s;
    });
    step_job_ = std::move(job);
    stepping_ = true;
    return;
  }
  last_step_s_ = work();
  last_cpu_s_ = std::accumulate(job->cpu_s.begin(), job->cpu_s.end(), 0.0);
  FinishStep(m, job->ps, job->results);
}

void Worker::FinishStep(const fogslam::scan_t& m, const std::vector<fogslam_rbpf::Particle*>& ps,
                        const std::vector<fogslam_rbpf::StepResult>& results) {
  fogslam::step_result_t out{};
  out.step = m.step;
  for (size_t i = 0; i < ps.size(); ++i) {
    fogslam::particle_result_t r{};
    r.particle_id = static_cast<int32_t>(ps[i]->id);
    r.log_weight = ps[i]->log_weight;
    r.x = ps[i]->pose.x;
    r.y = ps[i]->pose.y;
    r.theta = ps[i]->pose.theta;
    r.match_ok = results[i].matched;
    out.results.push_back(r);
  }
  out.num_results = static_cast<int32_t>(out.results.size());
  out.compute_s = last_step_s_;
  out.cpu_s = last_cpu_s_;
  last_step_ = m.step;
  int64_t sent = 0;
  for (const auto& [ch, b] : lcm_->bytes_sent()) sent += b;
  out.bytes_sent = sent;
  out.migrations_sent = migrations_sent_;
  out.migrated_bytes = migrated_bytes();
  out.full_map_bytes = full_map_bytes_;
  out.migrations_rebuilt = rebuilt_;
  out.migrations_fallback = fallbacks_;
  lcm_->PublishReliable(kResultChannel, &out, config_.edge_id,
                        LogGiveUp(config_.worker_id, kResultChannel));
}

}  // namespace fogslam_tiers
