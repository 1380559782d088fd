#ifndef FOGSLAM_TIERS_WORKER_H_
#define FOGSLAM_TIERS_WORKER_H_

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <functional>
#include <future>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "fogslam/control_t.hpp"
#include "fogslam/particle_assignment_t.hpp"
#include "fogslam/particle_migration_t.hpp"
#include "fogslam/resampling_plan_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/tile_request_t.hpp"
#include "fogslam_rbpf/filter.h"
#include "fogslam_rbpf/particle.h"
#include "fogslam_rbpf/serialization.h"
#include "fogslam_tiers/secure_lcm.h"
#include "fogslam_tiers/tier_config.h"

namespace fogslam_tiers {

// Channels. Messages for one worker go to "<PREFIX>_<worker id>" and are sent reliably.
constexpr const char* kScanChannel = "FOGSLAM_SCAN";           // robot -> edge, scan_t
constexpr const char* kResultChannel = "FOGSLAM_RESULT";       // worker -> edge, step_result_t
constexpr const char* kPoseChannel = "FOGSLAM_POSE";           // edge -> robot, location_update_t
constexpr const char* kEndChannel = "FOGSLAM_END";             // robot -> edge, control_t
constexpr const char* kWorkPrefix = "FOGSLAM_WORK";            // edge -> worker, scan_t
constexpr const char* kAssignPrefix = "FOGSLAM_ASSIGN";        // edge -> worker, assignment
constexpr const char* kPlanPrefix = "FOGSLAM_PLAN";            // edge -> worker, resampling plan
constexpr const char* kControlPrefix = "FOGSLAM_CONTROL";      // edge -> worker, control_t
constexpr const char* kMigrationPrefix = "FOGSLAM_MIGRATION";  // holder -> destination
constexpr const char* kTileRequestPrefix = "FOGSLAM_TILE_REQUEST";  // destination -> holder
constexpr const char* kTilesPrefix = "FOGSLAM_TILES";               // holder -> destination
constexpr const char* kHeartbeatChannel = "FOGSLAM_HEARTBEAT";
constexpr const char* kTierStatsChannel = "FOGSLAM_TIER_STATS";
constexpr const char* kLinkStatsChannel = "FOGSLAM_LINK_STATS";
constexpr const char* kDecisionChannel = "FOGSLAM_DECISION";
// worker -> edge, control_t "scans": the scans a migrated particle's rebuild needs and this
// worker never saw (it was cut off or restarted); the edge resends them on the worker's
// work channel with plan_step = kHistoryPlanStep.
constexpr const char* kScanRequestChannel = "FOGSLAM_SCAN_REQUEST";
// scan_t.plan_step of a resent scan: stored for rebuilds, never stepped.
constexpr int64_t kHistoryPlanStep = -2;

// on_give_up for PublishReliable: a message that was never acknowledged is reported
// (the run will then stall or fail; the log says why).
inline std::function<void()> LogGiveUp(const std::string& me, const std::string& channel) {
  return [me, channel] {
    std::fprintf(stderr, "%s: gave up sending on %s (never acknowledged)\n", me.c_str(),
                 channel.c_str());
  };
}

inline std::string For(const char* prefix, const std::string& worker) {
  return std::string(prefix) + "_" + worker;
}

// The particle-holding part of every tier: steps the particles it holds on every scan
// the edge forwards, reports (id, log weight, pose), and carries out resampling plans
// (copies children locally, sends migrating ones with only the tiles the receiver asks
// for, receives its own). Single-threaded: everything runs from LCM handlers.
class Worker {
 public:
  Worker(const TierConfig& config, const fogslam_rbpf::FilterOptions& options, SecureLcm* lcm);
  ~Worker();
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  // Call often from the tier's loop: installs particles whose rebuilt maps are ready and
  // finishes a step run off the loop thread.
  void Poll();
  // (edge) Steps on a thread of its own while the loop goes on handling messages (the
  // coordinator's, on the same thread): set before the first step. While a step is in
  // flight (stepping()) the worker's message handlers wait (their messages are queued and
  // handled, in order, once it is done), and the particles must not be read.
  void SetAsyncStep(bool on) { async_step_ = on; }
  bool stepping() const { return stepping_; }
  // An eventfd that becomes readable when a step run off the loop thread is done (for the
  // loop's poll: SecureLcm::Handle(timeout, wake_fd)); -1 if none could be made.
  int wake_fd() const { return wake_fd_; }
  int num_particles() const { return static_cast<int>(held_.size()); }
  int64_t last_step() const { return last_step_; }
  double last_step_s() const { return last_step_s_; }
  // Distinct tile contents in the tile store (what migrations look tiles up in; rebuilt
  // on assignments, resamplings and arrivals, not at every step).
  int64_t tiles_held() const;
  // Distinct tile objects in memory now: every held particle's map (tiles shared between
  // particles count once, a copy made by a step's write counts), the store's and the
  // received ones. O(tile slots of every held particle): not for every step.
  int64_t tiles_in_memory() const;
  // The particle with this id, or null (the edge's coordinator reads the final best).
  const fogslam_rbpf::Particle* Find(uint64_t id) const;
  // Every particle held, by id (the tier's API looks for a copy of the best one).
  const std::map<uint64_t, fogslam_rbpf::Particle>& held() const { return held_; }
  bool ready() const { return expected_.empty(); }
  bool shutdown() const { return shutdown_; }
  // Every byte this tier sent for migrations, by part: the migration messages, the tile
  // and whole-state requests, the tiles and whole states sent on request (first sends),
  // every resend of these, and the acks this tier sent for them.
  struct MigrationBytes {
    int64_t migrations = 0, requests = 0, replies = 0, resends = 0, acks = 0;
    int64_t Total() const { return migrations + requests + replies + resends + acks; }
  };
  MigrationBytes migration_bytes() const;
  int64_t migrated_bytes() const { return migration_bytes().Total(); }
  int64_t full_map_bytes() const { return full_map_bytes_; }
  int64_t migrations_sent() const { return migrations_sent_; }
  // Migrated particles rebuilt from their trajectory and this tier's scans, and those
  // that needed their whole state and tiles instead.
  int64_t rebuilt() const { return rebuilt_; }
  int64_t fallbacks() const { return fallbacks_; }
  // Scans this worker missed, asked for from the edge and received (for rebuilds).
  int64_t history_requested() const { return history_requested_; }
  int64_t history_received() const { return history_received_; }
  // (edge) The coordinator hands its local worker every scan (so it can rebuild any
  // particle) and, before a plan goes out, the lineage of each child migrating here.
  void CacheScan(const fogslam::scan_t& m) { scans_.emplace(m.step, m); }
  // (edge) The cached scan of `step`, or null.
  const fogslam::scan_t* CachedScan(int64_t step) const {
    auto it = scans_.find(step);
    return it == scans_.end() ? nullptr : &it->second;
  }
  // (edge) The prepared scans along `head`'s lineage, step 0 first (prepared now where
  // needed), for a map rebuilt off this thread (they are never changed once made); empty
  // when one is not here. Not while stepping().
  std::vector<std::shared_ptr<const fogslam_rbpf::PreparedScan>> LineageScans(
      const fogslam_rbpf::TrajectoryNode* head);
  // (edge) Rebuilds the particle at the end of a lineage (pose, trajectory, map) from
  // the cached scans; false when a scan is missing. And replaces whatever this worker
  // holds with copies of it under `ids`, stepping again from `next_step`: the edge's
  // copy of the best particle when every particle was on tiers that are gone.
  bool RebuildLineage(const std::shared_ptr<const fogslam_rbpf::TrajectoryNode>& head,
                      fogslam_rbpf::Particle* out);
  void Restore(const std::vector<uint64_t>& ids, const fogslam_rbpf::Particle& p, int64_t next_step,
               int64_t plan_step);
  // (edge) What inserting a scan into a map costs against a whole particle step, both
  // timed here on scratch particles (the first scan's map; `step`'s scan) on this tier's
  // compute quota: the median of 5 each. The held particles are not touched. False when
  // a scan is not cached or a step is in flight.
  bool MeasureInsertCost(int64_t step, double* insert_s, double* step_s);
  void ProvideLineage(uint64_t child_id, std::shared_ptr<const fogslam_rbpf::TrajectoryNode> head) {
    provided_[child_id] = std::move(head);
  }

 private:
  void OnAssignment(const fogslam::particle_assignment_t& m);
  void OnScan(const fogslam::scan_t& m);
  void OnPlan(const fogslam::resampling_plan_t& m);
  void OnMigration(const fogslam::particle_migration_t& m);
  void OnTileRequest(const fogslam::tile_request_t& m);
  void OnTiles(const fogslam::particle_migration_t& m);
  void OnControl(const fogslam::control_t& m);
  // Installs pending migrated particles whose tiles are all here; steps queued scans.
  void Progress();
  void StepScan(const fogslam::scan_t& m);
  // StepScan's second half: the result message, from the particles just stepped.
  void FinishStep(const fogslam::scan_t& m, const std::vector<fogslam_rbpf::Particle*>& ps,
                  const std::vector<fogslam_rbpf::StepResult>& results);
  // Runs `handler` now, or after the step in flight (async steps).
  void Run(std::function<void()> handler);
  void RebuildStore();
  struct Incoming;
  // Asks the holder for the tiles of `in` this worker lacks and has not asked for yet.
  void RequestMissing(const Incoming& in);
  int64_t FullMapBytes(const fogslam_rbpf::Particle& p);

  TierConfig config_;
  fogslam_rbpf::FilterOptions options_;
  SecureLcm* lcm_;
  fogslam_rbpf::ThreadPool pool_;
  std::map<uint64_t, fogslam_rbpf::Particle> held_;  // by id
  std::set<uint64_t> expected_;                      // ids announced by a plan, not yet installed
  struct Incoming {
    std::string holder;
    int64_t step = 0;              // plan step it belongs to
    std::string state;             // SerializeParticle bytes, or a ReplayRecord's (IsReplayRecord)
    bool state_requested = false;  // the rebuild failed: the whole state was asked for
  };
  // Rebuilds a replay-record particle from its anchor and the cached scans; false when
  // something it needs is missing here or the map's digest differs.
  // kNeedScans: only scans this worker never saw are missing (their steps in `missing`).
  enum class RebuildResult { kDone, kWait, kFailed, kNeedScans };
  RebuildResult Rebuild(const std::string& record, fogslam_rbpf::Particle* out,
                        std::vector<int64_t>* missing);
  // Asks the edge for the scans of these steps not asked for yet (control_t "scans",
  // ranges as pairs of steps); true while the ones asked for are still coming (some
  // arrived or were asked for within kHistoryWaitS), false when the wait is over and the
  // rebuild should fall back to the whole state.
  bool AwaitScans(const std::vector<int64_t>& steps);
  static constexpr double kHistoryWaitS = 2.0;
  // What a rebuild reads, per step 0 .. head step: prepared scan, odometry increment,
  // odometry, time; and the anchor node (null: the whole lineage travels).
  struct RebuildJob {
    std::shared_ptr<const fogslam_rbpf::TrajectoryNode> anchor;
    std::vector<std::shared_ptr<fogslam_rbpf::PreparedScan>> scans;
    std::vector<fogslam_io::Pose2D> u, odom;
    std::vector<double> timestamps;
  };
  // The particle at the record's head, from the anchor's map: each step recomputed
  // (StepParticle with the id it had) or placed at its sent pose. Runs off the LCM
  // thread; the caller checks the result against the record's digests.
  static fogslam_rbpf::Particle RunRebuild(const fogslam_rbpf::ReplayRecord& rec,
                                           const RebuildJob& in,
                                           const fogslam_rbpf::FilterOptions& options,
                                           uint64_t seed);
  fogslam_rbpf::OdometryLookup Odometry() const;
  const fogslam_rbpf::PreparedScan* Prepared(int64_t step);
  std::map<int64_t, fogslam::scan_t> scans_;  // every scan seen, by step
  std::map<int64_t, std::shared_ptr<fogslam_rbpf::PreparedScan>> prepared_;
  // Heads of the particles held before the last plan (replay anchors).
  std::map<uint64_t, std::shared_ptr<const fogslam_rbpf::TrajectoryNode>> prev_heads_;
  std::map<uint64_t, std::shared_ptr<const fogslam_rbpf::TrajectoryNode>> provided_;
  // Children sent away (this plan and the one before), for whole-state requests.
  std::map<uint64_t, fogslam_rbpf::Particle> sent_, sent_prev_;
  std::map<uint64_t, fogslam_rbpf::TiledGrid> rebuilt_maps_;      // by digest, this plan
  std::map<uint64_t, std::future<fogslam_rbpf::Particle>> jobs_;  // particles being rebuilt
  int64_t rebuilt_ = 0, fallbacks_ = 0;
  std::set<int64_t> history_wanted_;  // steps asked for from the edge, not yet here
  double history_activity_s_ = 0.0;   // last request sent or resent scan received
  int64_t history_requested_ = 0, history_received_ = 0;
  bool history_given_up_ = false;           // the edge did not answer: whole states until a rejoin
  std::map<uint64_t, Incoming> incoming_;   // migrated particles not yet installed
  fogslam_rbpf::TileStore received_tiles_;  // tiles that arrived for incoming particles
  fogslam_rbpf::TileStore store_;           // every tile held: particles' + received
  std::set<uint64_t> requested_;            // tile hashes asked for since the last plan
  int64_t plan_step_ = -1;                  // step of the last plan carried out
  std::map<int64_t, fogslam::resampling_plan_t> pending_plans_;  // by step, waiting their turn
  fogslam_rbpf::TileStore outbox_;             // tiles of particles sent away (until next plan)
  fogslam_rbpf::TileStore outbox_prev_;        // the same for the plan before
  std::map<int64_t, fogslam::scan_t> queued_;  // scans by step
  int64_t next_step_ = -1;                     // step to process next (-1: no assignment yet)
  int64_t last_step_ = -1;
  double last_step_s_ = 0.0;
  double last_cpu_s_ = 0.0;  // the last step's CPU seconds, summed over its threads
  // Async steps: the step in flight (its scan, particles and results) and the handlers
  // that came in meanwhile.
  bool async_step_ = false, stepping_ = false;
  struct StepJob {
    fogslam::scan_t scan;
    std::vector<fogslam_rbpf::Particle*> ps;
    std::vector<fogslam_rbpf::StepResult> results;
    std::future<double> done;  // the step's compute seconds
    // CPU seconds each particle's step took on its thread (CLOCK_THREAD_CPUTIME_ID).
    std::vector<double> cpu_s;
    // Set by the step's thread just before it returns (and wake_fd_ written).
    std::atomic<bool> finished{false};
  };
  int wake_fd_ = -1;
  std::unique_ptr<StepJob> step_job_;
  std::deque<std::function<void()>> deferred_;
  bool shutdown_ = false;
  int64_t migrated_bytes_ = 0, full_map_bytes_ = 0, migrations_sent_ = 0;
  int64_t request_bytes_ = 0, reply_bytes_ = 0;                     // first sends
  std::map<std::pair<int64_t, uint64_t>, int64_t> full_map_cache_;  // (step, parent) -> bytes
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_WORKER_H_
