#ifndef FOGSLAM_TIERS_COORDINATOR_H_
#define FOGSLAM_TIERS_COORDINATOR_H_

#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <unordered_set>
#include <vector>

#include "fogslam/control_t.hpp"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"
#include "fogslam_offload/policy.h"
#include "fogslam_offload/profiler.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_rbpf/particle.h"
#include "fogslam_tiers/liveness.h"
#include "fogslam_tiers/secure_lcm.h"
#include "fogslam_tiers/tier_config.h"
#include "worker.h"

namespace fogslam_tiers {

// The edge's coordinator (DESIGN.md 3): forwards every scan to the workers that hold
// particles, gathers their results, normalises, tests N_eff and resamples (the same
// rule as Filter::Process, fogslam_rbpf/coordination.h), asks the broker for the split,
// plans which copies go where and sends the best pose to the robot. At the end it brings
// the best particle to the edge's own worker and writes the run's outputs.
class Coordinator {
 public:
  Coordinator(const TierConfig& config, const fogslam_rbpf::FilterOptions& options, SecureLcm* lcm,
              Worker* local);

  // Called from the tier's loop after every Handle(): joins, liveness, progress.
  void Poll();
  bool done() const { return done_; }
  // Heartbeats reach the tier's one heartbeat subscription, which passes them on.
  void OnHeartbeat(const fogslam::heartbeat_t& m);
  // From now on liveness is judged on a thread of its own (LivenessWatcher, its own LCM
  // with `options`): a worker is declared lost on time even while this thread is busy,
  // and Poll() reacts to the losses and returns it reports. on_lost runs on that thread.
  void WatchLiveness(const SecureLcmOptions& options,
                     std::function<void(const LivenessWatcher::Event&)> on_lost);
  int exit_code() const { return exit_code_; }
  // Replaces the policy made from config.policy (e.g. a pluginlib plugin); call before
  // the first Poll().
  void SetPolicy(std::unique_ptr<fogslam_offload::PolicyInterface> policy) {
    policy_ = std::move(policy);
  }
  // Called with every location update once the step is complete (the tier's API).
  std::function<void(const fogslam::location_update_t&)> on_update;
  // The best particle's lineage after the last completed step (the one on_update gave),
  // wherever that particle is held; null before the first step.
  std::shared_ptr<const fogslam_rbpf::TrajectoryNode> BestHead() const;

 private:
  struct WorkerState {
    std::string role;
    bool alive = false;
    double per_particle_s = 0.0;  // EWMA of compute_s / particles (0: unknown)
    // The broker's measured inputs for this tier (per-step model, docs/offload.md).
    std::shared_ptr<fogslam_offload::MeasuredTier> measured;
    int64_t bytes_sent = 0;  // as last reported
    int64_t migrations_sent = 0, migrated_bytes = 0, full_map_bytes = 0;
    int64_t rebuilt = 0, fallbacks = 0;
  };

  void OnScan(const fogslam::scan_t& m);
  void OnResult(const fogslam::step_result_t& m);
  void OnEnd(const fogslam::control_t& m);
  // A worker's request for scans it never saw (kScanRequestChannel): queued, then resent
  // from the edge's cache by SendHistory at half the worker's link rate.
  void OnScanRequest(const fogslam::control_t& m);
  void SendHistory(double now);
  void Start();
  void ForwardNext();
  void CompleteStep();
  // A group of particles that moves as one: a family of children (after a resampling;
  // siblings after the first cost no replay) or one particle (a drift re-decision).
  struct Mover {
    const fogslam_rbpf::TrajectoryNode* head = nullptr;  // its lineage
    std::string holder;                                  // where it is now
    int64_t count = 0;
  };
  // The lineage nodes of the particles each worker holds now (replay anchors), by worker.
  using HeldNodes = std::map<std::string, std::unordered_set<const fogslam_rbpf::TrajectoryNode*>>;
  // The work of rebuilding the lineage ending at `head` on `dest` by replay, in particle
  // steps: broker_replay_insert_fraction per scan inserted up to the newest node `dest`
  // holds (the edge: the whole lineage, inserted), one per step recomputed after it.
  double ReplayUnits(const fogslam_rbpf::TrajectoryNode* head, const std::string& dest,
                     HeldNodes* cache) const;
  // The broker's split over the alive workers (ordered robot, edges, clouds). With
  // `natural` (after a resampling, or a drift re-decision) it is migration-aware from
  // there, `movers` being what could move.
  std::map<std::string, int64_t> Decide(const std::string& reason,
                                        const std::map<std::string, int64_t>* natural,
                                        const std::vector<Mover>* movers = nullptr);
  // Children (parent slots -> child ids) placed on workers to match `split`, keeping
  // each child with its parent's holder where the split allows, and filling a tier with
  // the families cheapest to replay there first.
  std::vector<std::string> Place(const std::vector<int>& parents,
                                 const std::map<std::string, int64_t>& split) const;
  // Expected replay seconds on each destination of a placement (for the stall measure).
  void NotePlannedReplay(const std::vector<int>& parents, const std::vector<std::string>& dests);
  void SendPlan(int64_t step, const std::vector<uint64_t>& child_ids,
                const std::vector<uint64_t>& parent_ids, const std::vector<std::string>& dests);
  void Finish();
  void WriteOutputs();
  std::vector<std::string> OrderedAlive() const;
  // The broker's measurements of a worker (made on first use, from the config's priors).
  fogslam_offload::MeasuredTier& Measured(const std::string& id);
  // The tiers holding particles measured on fewer than broker_drift_min_samples steps,
  // as "id samples, ..." ("" when none).
  std::string UnmeasuredHolders();
  // After a step: feeds each tier's compute and link times to its MeasuredTier and decays
  // the idle ones; returns the tiers whose estimates drifted since the last decision.
  std::string MeasureStep();
  double Now() const;

  TierConfig config_;
  fogslam_rbpf::FilterOptions options_;
  SecureLcm* lcm_;
  Worker* local_;
  // Scans to resend, by worker, and each one's send budget (bytes; a token bucket).
  std::map<std::string, std::set<int64_t>> history_queue_;
  std::map<std::string, double> history_tokens_;
  double history_last_s_ = 0.0;
  int64_t history_sent_ = 0, history_bytes_ = 0, history_unavailable_ = 0;
  std::unique_ptr<fogslam_offload::PolicyInterface> policy_, fallback_;
  LivenessTracker liveness_;                  // without a watcher
  std::unique_ptr<LivenessWatcher> watcher_;  // with one
  void Returned(const std::string& worker);   // heard first, or again after a loss
  std::map<std::string, WorkerState> workers_;
  double start_s_;
  bool started_ = false, finishing_ = false, done_ = false;
  int exit_code_ = 0;
  std::map<int64_t, fogslam::scan_t> scans_;  // from the robot, by step
  int64_t end_step_ = -2;                     // last step of the log, once known
  int64_t run_steps_ = 0;                     // steps of the run, as the robot counted them (0: not known)
  int64_t step_ = -1;                         // step being gathered (-1: none yet)
  bool gathering_ = false;
  double forward_s_ = 0.0;
  std::map<std::string, fogslam::step_result_t> results_;  // for step_
  std::vector<uint64_t> slots_;                            // particle id per slot
  std::map<uint64_t, std::string> holder_;                 // particle id -> worker
  std::map<std::string, int64_t> split_;                   // current particles per worker
  // Every particle's lineage, built from the step results (poses) and the scans: the
  // edge can rebuild any particle, and knows which ancestry nodes each worker holds.
  std::map<uint64_t, std::shared_ptr<const fogslam_rbpf::TrajectoryNode>> heads_;
  uint64_t next_id_ = 0;
  int64_t plan_step_ = -1;
  // The last plan, to release receivers waiting for a lost holder's particles.
  std::vector<uint64_t> plan_children_;
  std::vector<std::string> plan_parent_holders_, plan_dests_;
  bool redecide_ = false;  // a tier was lost or returned: re-decide at the next chance
  std::string redecide_reason_;
  uint64_t final_id_ = 0, best_id_ = 0;
  bool wrote_ = false;
  fogslam::scan_t current_scan_;
  double finish_s_ = 0.0;
  // Statistics.
  int resamplings_ = 0, decisions_ = 0, deadline_misses_ = 0, tiers_lost_ = 0;
  double last_neff_ = 0.0;
  std::vector<std::string> events_;
  std::ofstream steps_;
  std::map<std::string, int64_t> last_link_bytes_;
  std::map<std::string, double> arrival_s_;  // when each result of step_ came in
  std::map<std::string, double> link_s_;     // this step's link times (steps.jsonl)
  int drift_decisions_ = 0, infeasible_decisions_ = 0, drift_kept_ = 0;
  int one_tier_kept_ = 0;
  int drift_moves_ = 0;           // drift re-decisions that moved particles
  int end_capped_ = 0;            // placements paid over the steps left (broker_end_horizon)
  int resampling_held_ = 0;       // resamplings whose children stayed on their parents' tiers
  int drift_near_ = 0;            // drift re-decisions in a row with half the gain asked
  int drift_repeat_moves_ = 0;    // moves on such a run of them
  double insert_fraction_ = 0.0;  // measured (Worker::MeasureInsertCost); 0: not yet  // decisions
                                  // where broker_split_min_gain kept one tier
  // The last Decide's model makespan of the split it started from (`natural`), of its own
  // split, and its (amortised) migration time: a drift re-decision needs a real gain.
  double decided_from_s_ = 0.0, decided_makespan_s_ = 0.0, decided_migration_s_ = 0.0;
  double work_scale_ = 1.0;  // the idle tiers' prior scale (MeasureStep, WorkScale)
  // Migrations rebuilt by replay stall the receiver's next step: the replay seconds the
  // last plan was expected to cost each destination, and the measured/expected ratio
  // (moving, 1 at first) that scales the broker's replay charge for that tier.
  std::map<std::string, double> planned_replay_s_, replay_scale_;
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_COORDINATOR_H_
