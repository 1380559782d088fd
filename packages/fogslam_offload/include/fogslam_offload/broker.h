#ifndef FOGSLAM_OFFLOAD_BROKER_H_
#define FOGSLAM_OFFLOAD_BROKER_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "fogslam_offload/broker_options.h"
#include "fogslam_offload/model.h"
#include "fogslam_offload/policy.h"
#include "fogslam_offload/profiler.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {

// Why the broker is asked.
// kSharedLoad: another robot's decision changed this robot's share of the tiers they
// share (PolicyInterface::SharedLoadChanged); it moves as a drift re-decision does.
enum class Trigger {
  kStart,
  kResampling,
  kTierLost,
  kTierReturned,
  kDrift,
  kBudget,
  kSharedLoad
};
const char* TriggerName(Trigger trigger);  // "start", "resampling", "tier_lost", ...

// What the split is, as far as the deadline goes.
enum class DecisionStatus {
  kOptimal,     // the policy's split (optimal for the model, or a rule's through it)
  kLimit,       // the solver's node limit was reached: the best split it found
  kInfeasible,  // no split meets the deadline: the best one without it, or all on the hub
};
const char* DecisionStatusName(DecisionStatus status);  // "optimal", "limit", "infeasible"

// A rule around the solver that shaped a decision (docs/offload.md). Each one acts
// through the model (a constraint relaxed or added, the particle count); none edits a
// split by hand.
enum class Rule {
  kDeadlineRelaxed,  // no split meets the deadline: solved without it
  kFallback,         // the policy placed no split of every particle: the exact solver's
  kEnergyBudget,     // the robot's step energy (x1 Er + idle power x the step + radio)
                     // was over its budget: solved within it (docs/offload.md "Energy")
  kEnergyOver,       // no split keeps the budget: the one of least modelled energy
  kDegraded,         // fewer particles than the run's: no split of them met the deadline,
                     // and this count, the largest down to min_particles, does (Count())
};

const char* RuleName(Rule rule);  // "deadline_relaxed", "fallback", "energy_budget", ...

// What became of a drift re-decision's split.
enum class DriftOutcome {
  kNone,           // not a drift re-decision
  kUnchanged,      // the split it found is the present one
  kKeptSmallGain,  // kept (a budget re-decision): the move would not lower the energy
  kMoved,          // moved: the solver's split, its moves paid for in the objective
};

const char* DriftOutcomeName(DriftOutcome outcome);  // "none", "unchanged", "moved", ...

// One tier as the coordinator sees it at a decision.
struct BrokerTier {
  std::string id;
  TierKind kind = TierKind::kEdge;
  bool hub = false;     // the coordinator's own worker (no link to cross)
  int64_t held = 0;     // particles it holds now
  int64_t natural = 0;  // it holds after the placement if nothing moves (migration-aware)
  // Mean replay work, in particle steps, of a particle rebuilt here by replay (over what
  // could move here); < 0: not known (the whole trajectory is charged).
  double replay_units = -1.0;
};

struct DecisionRequest {
  Trigger trigger = Trigger::kStart;
  int64_t step = -1;
  bool migration_aware = false;   // `natural` is where the particles start from
  bool resampled = false;         // the decision places a resampling's children
  std::vector<BrokerTier> tiers;  // the alive tiers, robot first, then edges, then clouds
  double migration_bytes = 0.0;   // one migration's bytes (measured mean; 0: the prior)
  int64_t run_steps = 0;          // the run's steps when known (a log replay); 0: not known
  // The particles to place: the run's count, or fewer while degraded (Count()); 0: the
  // run's count.
  int64_t particles = 0;
};

struct TierShare {
  std::string id;
  int64_t particles = 0;
  double step_s = 0.0;  // the model's step time of the tier, F + x T (0 when empty)
};

struct DriftedTier {
  std::string id;
  double step_s = 0.0;  // its predicted step at its count
  int64_t particles = 0;
};

struct Decision {
  int64_t step = -1;
  Trigger trigger = Trigger::kStart;
  std::vector<DriftedTier> drifted;  // what drifted (kDrift)
  std::string policy;                // the policy that decided
  int64_t particles = 0;             // placed: the run's, or fewer (kDegraded)
  int64_t run_particles = 0;         // the run's count (X)
  DecisionStatus status = DecisionStatus::kOptimal;
  // Every alive tier, in the request's order. A drift re-decision that keeps the present
  // split (DriftOutcome kUnchanged, kKept*) leaves the particles where they are; `split`
  // is then the one the solver proposed.
  std::vector<TierShare> split;
  // The objective's terms of the split, and the split it started from (migration-aware).
  double objective = 0.0, cost = 0.0, makespan_s = 0.0, migration_s = 0.0;
  double from_makespan_s = 0.0;
  int64_t nodes = 0;
  double solve_us = 0.0;
  std::vector<Rule> rules;
  // The rules' numbers.
  double energy_budget_j = 0.0, energy_j = 0.0;  // kEnergyBudget/Over: the budget, the split's
  DriftOutcome drift = DriftOutcome::kNone;
  // from_makespan_s - (makespan_s + migration_s) + (price of the present split - the
  // new one's) / rho: the move's gain in seconds of makespan's worth.
  double drift_gain_s = 0.0;

  bool Has(Rule rule) const;
  // Particles per tier id (tiers with none included).
  std::map<std::string, int64_t> Split() const;
};

// One tier's part of a completed step.
struct TierStep {
  std::string id;
  TierKind kind = TierKind::kEdge;
  bool hub = false;
  int64_t held = 0;       // particles it held during the step
  bool reported = false;  // its result for the step came in
  int64_t particles = 0;  // results in it
  double compute_s = 0.0;
  double link_s = 0.0;  // result arrival - scan forwarded - compute
  double result_bytes = 0.0;
  double cpu_s = 0.0;  // CPU seconds its threads spent stepping (per-thread clocks)
  // |its result's arrival - the hub's|; < 2 ms says only "no later than the hub's" (the
  // coordinator's loop was busy stepping its own worker), so the link time is not fed.
  double gap_to_hub_s = 1e9;
};

struct StepObservation {
  int64_t step = 0;
  bool after_plan = false;  // the first step after a placement (migrations stall it)
  double scan_bytes = 0.0;
  double wall_s = 0.0;          // the step's wall time (scan forwarded -> last result in)
  double robot_tx_bytes = 0.0;  // what the robot sent for the step (its scan, its results)
  double robot_rx_bytes = 0.0;  // what it received (location update, plans, scans resent)
  std::vector<TierStep> tiers;  // the alive tiers
};

// The robot's measured energy for one step (J).
struct RobotEnergy {
  double cpu_j = 0.0;    // CPU seconds x robot_active_power_w
  double radio_j = 0.0;  // bytes x radio_tx/rx_j_per_byte
  double idle_j = 0.0;   // wall seconds x robot_idle_power_w
  double total_j() const { return cpu_j + radio_j + idle_j; }
};

// What the broker has done so far (summary.json).
struct BrokerCounters {
  int decisions = 0, drift_decisions = 0, drift_kept = 0, drift_moves = 0;
  int infeasible = 0, resamplings = 0;
  int degraded_decisions = 0;   // decisions that placed fewer particles than the run's
  int budget_decisions = 0;     // re-decisions because a step broke the robot's energy budget
  int over_budget_steps = 0;    // steps whose robot energy exceeded the budget in force
  double robot_energy_j = 0.0;  // the run's total
  double price_usd = 0.0;       // the run's price: the tiers' CPU and the robot's energy
};

// Links and transport the broker prices (from the tier configuration).
struct BrokerSetup {
  int64_t particles = 0;
  double robot_edge_bytes_per_s = 0.0;
  double edge_cloud_bytes_per_s = 0.0;
  bool migrate_by_replay = true;
};

// The offload broker (DESIGN.md 5): observes the steps (per-tier compute and link times),
// and decides on a trigger, with the policy, the split of the particles over the alive
// tiers. Rules around the solver act through its model.
class Broker {
 public:
  // Throws std::invalid_argument on invalid options or a null policy.
  Broker(const BrokerOptions& options, const BrokerSetup& setup,
         std::unique_ptr<PolicyInterface> policy);

  const BrokerOptions& options() const { return options_; }
  const PolicyInterface& policy() const { return *policy_; }
  void SetPolicy(std::unique_ptr<PolicyInterface> policy);
  // Whether the policy re-decides on drift (its split depends on the estimates).
  bool AdaptsToEstimates() const { return policy_->AdaptsToEstimates(); }
  bool per_step() const { return options_.model == "per_step"; }

  // Any result of a tier (paper model: its per-particle time, a moving mean).
  void NoteCompute(const std::string& id, double compute_s, int64_t particles);
  // A completed step: feeds the measurements; returns the holders
  // whose estimates drifted since the last decision. Also measures the robot's energy.
  std::vector<DriftedTier> ObserveStep(const StepObservation& step);
  // The robot's energy in the last observed step, and whether it broke the budget while
  // the robot held particles (the coordinator then re-decides with kBudget).
  const RobotEnergy& last_robot_energy() const { return last_energy_; }
  // The last observed step's price (USD): each worker's CPU seconds at its tier's price
  // per CPU-second, plus the robot's energy at robot_usd_per_j.
  double last_price_usd() const { return last_price_usd_; }
  bool over_budget() const { return over_budget_; }
  // The robot's energy budget for the next step: robot_energy_budget_j, or the battery
  // left over the steps left when that is less (J).
  double StepBudgetJ(int64_t step, int64_t run_steps) const;
  // The replay charge's insert fraction (one scan insertion over one particle step) from a
  // measured insertion and particle step, at most 5; 0 until measured. Returns it.
  double NoteInsertCost(double insert_s, double step_s);
  double insert_fraction() const { return insert_fraction_; }
  // The replay seconds a placement is expected to cost each destination, from replay units.
  void PlanReplay(const std::map<std::string, double>& units);
  const std::map<std::string, double>& replay_scales() const { return replay_scale_; }
  double ProcessS(const std::string& id, TierKind kind, bool hub);
  // Steps measured on tier `id` (0 when never seen).
  int64_t Samples(const std::string& id) const;

  // The particle count the next placement should have (DESIGN.md 5): the run's count
  // when its best split meets the deadline or min_particles is 0; otherwise the largest
  // count down to min_particles whose best split (the policy's, over the alive tiers of
  // `request`, without the migration) does; min_particles when none does. The coordinator
  // sheds particles to it at once and grows back to it at a resampling.
  int64_t Count(const DecisionRequest& request);
  // The count after a step that ran `present` particles: Count() when below `present` (the
  // steps miss Tres now), or above it when `may_grow` (the step resamples anyway, or a
  // tier came back; a forced resampling costs the filter diversity); else `present`.
  int64_t NextCount(const DecisionRequest& request, int64_t present, bool may_grow);
  // Decides the split. With kDrift the decision's `drift` says whether it moves.
  Decision Decide(const DecisionRequest& request, std::vector<DriftedTier> drifted = {});
  const BrokerCounters& counters() const { return counters_; }

 private:
  struct Priced {
    OffloadInputs inputs;
    Migration migration;
  };
  MeasuredTier& Measured(const std::string& id, TierKind kind, bool hub);
  OffloadInputs Inputs(const DecisionRequest& request);
  double Horizon(const DecisionRequest& request) const;
  Migration Moves(const DecisionRequest& request, double horizon);
  void Finish(const DecisionRequest& request, const Model& model, const Migration* mig,
              SolveResult r, Decision* d);
  void GateDrift(const DecisionRequest& request, Decision* d);
  // The policy's split, held to the robot's energy budget (kEnergyBudget).
  SolveResult SolveWithinEnergy(const Model& model, const Migration* mig, Decision* d);
  // The robot's modelled energy for a split (J), whether the budget applies to the model
  // (an adaptive policy, a robot, idle power, a budget), and whether a split keeps it.
  double SplitEnergyJ(const Model& model, const SolveResult& r) const;
  bool EnergyApplies(const Model& model) const;
  bool WithinEnergy(const Model& model, const SolveResult& r) const;
  SolveResult LeastEnergy(const Model& model, const Migration* mig, const SolveResult& r,
                          Decision* d);
  // A budget re-decision's modelled robot energy: of the split in force, of the new one
  // (its move's amortised time included).
  double HeldEnergyJ(const DecisionRequest& request, const Model& model, const Decision& d) const;
  double MovedEnergyJ(const DecisionRequest& request, const Model& model, const Decision& d) const;

  BrokerOptions options_;
  BrokerSetup setup_;
  std::unique_ptr<PolicyInterface> policy_, fallback_;
  std::map<std::string, std::unique_ptr<MeasuredTier>> measured_;
  std::map<std::string, double> per_particle_s_;  // paper model: moving mean per tier
  std::map<std::string, double> planned_replay_s_, replay_scale_;
  void ObserveEnergy(const StepObservation& step);
  double insert_fraction_ = 0.0;  // measured; 0: not yet
  // The robot's energy model, measured: CPU seconds per particle, result bytes per
  // particle, and the per-step part (idle power x wall + the scan and update radio).
  double robot_cpu_per_particle_s_ = 0.0, robot_result_bytes_per_particle_ = 0.0;
  double robot_radio_j_ = 0.0;  // the radio's per-step part (scan, update)
  double robot_er_j_ = 0.0;     // Er of the model being solved (J per particle)
  std::map<std::string, double> cpu_per_particle_s_;  // each worker's, measured
  double last_price_usd_ = 0.0;
  double TierPrice(TierKind kind) const;  // USD per CPU-second
  double wall_ratio_ = 0.0;               // measured step wall time / modelled makespan (0: none)
  double WallRatio() const { return wall_ratio_ > 0.0 ? wall_ratio_ : 1.0; }
  double in_force_makespan_s_ = 0.0;  // the modelled makespan of the split in force
  double budget_in_force_j_ = 0.0;    // the last decision's step budget
  RobotEnergy last_energy_;
  bool over_budget_ = false;
  int64_t count_ = 0;  // the particles of the decision being made (request.particles)
  BrokerCounters counters_;
};

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_BROKER_H_
