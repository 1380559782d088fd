#include "fogslam_offload/broker.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace fogslam_offload {
namespace {

// A planned replay below this is not measured against (its stall is lost in the jitter).
constexpr double kMinPlannedReplayS = 0.002;
// A result seen within this of the hub's own was taken in only when the hub's was: its
// link time is the hub's compute, not its link's.
constexpr double kHubGapS = 0.002;
// Bounds and weight of the measured/expected replay stall ratio.
constexpr double kReplayScaleMin = 0.25, kReplayScaleMax = 20.0, kReplayScaleWeight = 0.5;
// Weight of a new per-particle compute sample (paper model).
constexpr double kComputeWeight = 0.2;
// Highest measured insert fraction taken.
constexpr double kMaxInsertFraction = 5.0;
// The deadline of a relaxed model (no limit).
constexpr double kNoDeadlineS = 1e6;
// Solves per robot count to find a split within the energy budget.
constexpr int kEnergyTries = 4;
// A budget that never binds (a static policy's).
constexpr double kNoBudgetJ = 1e18;

}  // namespace

const char* TriggerName(Trigger t) {
  switch (t) {
    case Trigger::kStart:
      return "start";
    case Trigger::kResampling:
      return "resampling";
    case Trigger::kTierLost:
      return "tier_lost";
    case Trigger::kTierReturned:
      return "tier_returned";
    case Trigger::kDrift:
      return "drift";
    case Trigger::kBudget:
      return "budget";
    case Trigger::kSharedLoad:
      return "shared_load";
  }
  return "?";
}

const char* DecisionStatusName(DecisionStatus s) {
  switch (s) {
    case DecisionStatus::kOptimal:
      return "optimal";
    case DecisionStatus::kLimit:
      return "limit";
    case DecisionStatus::kInfeasible:
      return "infeasible";
  }
  return "?";
}

const char* RuleName(Rule r) {
  switch (r) {
    case Rule::kDeadlineRelaxed:
      return "deadline_relaxed";
    case Rule::kFallback:
      return "fallback";
    case Rule::kEnergyBudget:
      return "energy_budget";
    case Rule::kEnergyOver:
      return "energy_over";
    case Rule::kDegraded:
      return "degraded";
  }
  return "?";
}

const char* DriftOutcomeName(DriftOutcome o) {
  switch (o) {
    case DriftOutcome::kNone:
      return "none";
    case DriftOutcome::kUnchanged:
      return "unchanged";
    case DriftOutcome::kKeptSmallGain:
      return "kept_small_gain";
    case DriftOutcome::kMoved:
      return "moved";
  }
  return "?";
}

bool Decision::Has(Rule rule) const {
  return std::find(rules.begin(), rules.end(), rule) != rules.end();
}

std::map<std::string, int64_t> Decision::Split() const {
  std::map<std::string, int64_t> out;
  for (const TierShare& t : split) out[t.id] = t.particles;
  return out;
}

Broker::Broker(const BrokerOptions& options, const BrokerSetup& setup,
               std::unique_ptr<PolicyInterface> policy)
    : options_(options), setup_(setup), fallback_(CreatePolicy("ilp")) {
  const auto errors = options_.Validate();
  if (!errors.empty()) throw std::invalid_argument("broker options: " + errors.front());
  if (options_.min_particles > setup_.particles) {
    throw std::invalid_argument("broker options: min_particles: must be <= particles (" +
                                std::to_string(setup_.particles) + "), got " +
                                std::to_string(options_.min_particles));
  }
  count_ = setup_.particles;
  if (!(setup_.robot_edge_bytes_per_s > 0.0 && setup_.edge_cloud_bytes_per_s > 0.0))
    throw std::invalid_argument("broker: link bandwidths must be > 0");
  SetPolicy(std::move(policy));
}

void Broker::SetPolicy(std::unique_ptr<PolicyInterface> policy) {
  if (!policy) throw std::invalid_argument("broker: null policy");
  policy_ = std::move(policy);
}

MeasuredTier& Broker::Measured(const std::string& id, TierKind kind, bool hub) {
  auto& slot = measured_[id];
  if (!slot) {
    const double re = setup_.robot_edge_bytes_per_s, ec = setup_.edge_cloud_bytes_per_s;
    ProfilerOptions o;
    o.drift_fraction = options_.drift_fraction;
    o.min_transfer_change_s = 0.001;  // per-step link samples wobble by ~0.1-1 ms
    o.mean_first_samples = true;      // one odd early step is not the tier's speed
    TierPrior p;
    if (kind == TierKind::kRobot) {
      p.process_s = options_.prior_robot_particle_s;
      p.bandwidth_bytes_per_s = re;
      p.step_overhead_s = options_.prior_robot_step_s;
    } else if (kind == TierKind::kCloud) {
      p.process_s = options_.prior_cloud_particle_s;
      p.bandwidth_bytes_per_s = ec;
      p.step_overhead_s = options_.prior_cloud_step_s;
    } else {
      p.process_s = options_.prior_edge_particle_s;
      // The hub's own worker is on its bus inside the host; another edge over re.
      p.bandwidth_bytes_per_s = hub ? 1e9 / 8.0 : re;
      p.step_overhead_s = options_.prior_edge_step_s;
    }
    slot = std::make_unique<MeasuredTier>(o, p);
  }
  return *slot;
}

double Broker::ProcessS(const std::string& id, TierKind kind, bool hub) {
  return Measured(id, kind, hub).ProcessS();
}

int64_t Broker::Samples(const std::string& id) const {
  auto it = measured_.find(id);
  return it == measured_.end() ? 0 : it->second->samples();
}

void Broker::NoteCompute(const std::string& id, double compute_s, int64_t particles) {
  if (particles <= 0) return;
  const double s = compute_s / static_cast<double>(particles);
  double& v = per_particle_s_[id];
  v = v > 0.0 ? (1.0 - kComputeWeight) * v + kComputeWeight * s : s;
}

double Broker::NoteInsertCost(double insert_s, double step_s) {
  insert_fraction_ = std::clamp(insert_s / step_s, 0.0, kMaxInsertFraction);
  return insert_fraction_;
}

void Broker::PlanReplay(const std::map<std::string, double>& units) {
  planned_replay_s_.clear();
  if (!per_step() || !setup_.migrate_by_replay) return;
  for (const auto& [id, u] : units) {
    auto it = measured_.find(id);
    if (it != measured_.end()) planned_replay_s_[id] = u * it->second->ProcessS();
  }
}

double Broker::StepBudgetJ(int64_t step, int64_t run_steps) const {
  double budget = options_.robot_energy_budget_j;
  if (options_.robot_battery_j > 0.0) {
    // Pace the battery: what is left over the steps left (the next one included).
    const double left_j = std::max(0.0, options_.robot_battery_j - counters_.robot_energy_j);
    const double steps = run_steps > 0 ? std::max<double>(1.0, run_steps - 1 - step) : 1.0;
    if (run_steps > 0)
      budget = std::min(budget, left_j / steps);
    else
      budget = std::min(budget, left_j);
  }
  return budget;
}

void Broker::ObserveEnergy(const StepObservation& step) {
  RobotEnergy e;
  const TierStep* robot = nullptr;
  for (const TierStep& t : step.tiers)
    if (t.kind == TierKind::kRobot && t.reported) robot = &t;
  const double result_bytes = robot == nullptr ? 0.0 : robot->result_bytes;
  if (robot != nullptr) e.cpu_j = options_.robot_active_power_w * robot->cpu_s;
  e.radio_j = options_.radio_tx_j_per_byte * step.robot_tx_bytes +
              options_.radio_rx_j_per_byte * step.robot_rx_bytes;
  e.idle_j = options_.robot_idle_power_w * step.wall_s;
  last_energy_ = e;
  counters_.robot_energy_j += e.total_j();
  over_budget_ = false;
  if (budget_in_force_j_ > 0.0 && e.total_j() > budget_in_force_j_) {
    ++counters_.over_budget_steps;
    over_budget_ = robot != nullptr && robot->held > 0;
  }
  // The model's part: per particle the CPU and the result bytes, per step the rest.
  auto mean = [](double* v, double sample) {
    *v = *v > 0.0 ? (1.0 - kComputeWeight) * *v + kComputeWeight * sample : sample;
  };
  if (robot != nullptr && robot->particles > 0) {
    const double n = static_cast<double>(robot->particles);
    mean(&robot_cpu_per_particle_s_, robot->cpu_s / n);
    mean(&robot_result_bytes_per_particle_, result_bytes / n);
  }
  // The step's price: every worker's CPU seconds at its tier's price, the robot's energy
  // at the price of energy; and each worker's CPU seconds per particle, which prices its
  // particles in the model.
  last_price_usd_ = options_.robot_usd_per_j * e.total_j();
  for (const TierStep& t : step.tiers) {
    if (t.kind == TierKind::kRobot || !t.reported) continue;
    last_price_usd_ += TierPrice(t.kind) * t.cpu_s;
    if (t.particles > 0 && t.cpu_s > 0.0)
      mean(&cpu_per_particle_s_[t.id], t.cpu_s / static_cast<double>(t.particles));
  }
  counters_.price_usd += last_price_usd_;
  mean(&robot_radio_j_, options_.radio_tx_j_per_byte * (step.robot_tx_bytes - result_bytes) +
                            options_.radio_rx_j_per_byte * step.robot_rx_bytes);
  // How much longer the steps run than the model says of the split in force: the idle
  // term of the energy constraint charges the modelled makespan times this.
  if (in_force_makespan_s_ > 0.0 && step.wall_s > 0.0)
    mean(&wall_ratio_, step.wall_s / in_force_makespan_s_);
}

std::vector<DriftedTier> Broker::ObserveStep(const StepObservation& step) {
  std::vector<DriftedTier> drifted;
  ObserveEnergy(step);
  if (!per_step()) return drifted;
  for (const TierStep& t : step.tiers) {
    if (!t.reported || t.particles <= 0) continue;
    if (step.after_plan) {
      // The first step after a plan waits for its migrations: not the link's time, but
      // what the replays cost against what the broker expected.
      auto planned = planned_replay_s_.find(t.id);
      if (planned != planned_replay_s_.end() && planned->second > kMinPlannedReplayS) {
        const MeasuredTier& m = Measured(t.id, t.kind, t.hub);
        const double usual =
            m.PredictStepS(t.particles) - static_cast<double>(t.particles) * m.ProcessS();
        const double ratio = std::clamp(std::max(0.0, t.link_s - usual) / planned->second,
                                        kReplayScaleMin, kReplayScaleMax);
        auto [sc, fresh] = replay_scale_.emplace(t.id, ratio);
        if (!fresh)
          sc->second = (1.0 - kReplayScaleWeight) * sc->second + kReplayScaleWeight * ratio;
      }
      continue;
    }
    // Step 0 only inserts the first scan (and starts every tier's threads).
    if (step.step == 0) continue;
    if (!t.hub && t.gap_to_hub_s < kHubGapS) continue;
    Measured(t.id, t.kind, t.hub)
        .AddStep(t.particles, t.compute_s, t.link_s, step.scan_bytes, t.result_bytes);
  }
  for (const TierStep& t : step.tiers) {
    if (t.held <= 0) continue;
    auto it = measured_.find(t.id);
    if (it != measured_.end() && it->second->Drifted())
      drifted.push_back({t.id, it->second->PredictStepS(t.held), t.held});
  }
  return drifted;
}

// The tiers holding particles now, and those the decision gives some.
static std::map<std::string, int64_t> Occupied(const DecisionRequest& request) {
  std::map<std::string, int64_t> out;
  for (const BrokerTier& t : request.tiers)
    if (t.held > 0) out[t.id] = t.held;
  return out;
}
static std::map<std::string, int64_t> Occupied(const Decision& d) {
  std::map<std::string, int64_t> out;
  for (const TierShare& s : d.split)
    if (s.particles > 0) out[s.id] = s.particles;
  return out;
}

// Model tier k -> index into request.tiers (-1: the robot is absent).
static std::vector<int> ModelOrder(const DecisionRequest& request) {
  std::vector<int> order{-1};
  for (size_t i = 0; i < request.tiers.size(); ++i) {
    if (request.tiers[i].kind != TierKind::kRobot) continue;
    order[0] = static_cast<int>(i);
    break;
  }
  for (size_t i = 0; i < request.tiers.size(); ++i)
    if (request.tiers[i].kind != TierKind::kRobot) order.push_back(static_cast<int>(i));
  return order;
}

OffloadInputs Broker::Inputs(const DecisionRequest& request) {
  OffloadInputs in;
  in.particles = count_;
  in.rho = options_.rho;
  in.deadline_s = options_.deadline_s;
  // per_step: the scan and the results' fixed part are charged once per tier used, each
  // particle its process time and its result's bytes, from measurements (docs/offload.md
  // "Per-step terms"); paper: DESIGN.md 5 as written.
  const double re = setup_.robot_edge_bytes_per_s, ec = setup_.edge_cloud_bytes_per_s;
  const std::vector<int> order = ModelOrder(request);
  auto measured_s = [&](const std::string& id, double prior) {
    auto it = per_particle_s_.find(id);
    return it != per_particle_s_.end() && it->second > 0.0 ? it->second : prior;
  };
  if (order[0] < 0) {
    in.robot.available = false;
  } else {
    const BrokerTier& t = request.tiers[order[0]];
    const double pr = per_step() ? Measured(t.id, t.kind, t.hub).ProcessS()
                                 : measured_s(t.id, options_.prior_robot_particle_s);
    in.robot.process_s = pr;
    if (per_step()) FillFromMeasured(Measured(t.id, t.kind, t.hub), &in.robot);
    // Er: the measured CPU seconds of a particle (its wall time until measured) at the
    // active power, plus its result's bytes sent. The step's fixed part (idle power over
    // the wall time, the scan and the update) comes off the budget: x1 Er <= Ethr - fixed.
    const double cpu_s = robot_cpu_per_particle_s_ > 0.0 ? robot_cpu_per_particle_s_ : pr;
    in.robot.energy_per_particle_j =
        options_.robot_active_power_w * cpu_s +
        options_.radio_tx_j_per_byte * robot_result_bytes_per_particle_;
    in.robot.energy_price = options_.robot_usd_per_j;
    robot_er_j_ = in.robot.energy_per_particle_j;
    in.robot.comm_energy_j = 0.0;  // an offloaded particle costs the robot no bytes of its own
    in.robot.energy_factor = 0.0;
    // A static split is the policy's alone: only an adaptive one is held to the budget.
    budget_in_force_j_ = StepBudgetJ(request.step, request.run_steps);
    in.robot.energy_budget_j = AdaptsToEstimates()
                                   ? std::max(0.0, budget_in_force_j_ - robot_radio_j_)
                                   : std::max(budget_in_force_j_, kNoBudgetJ);
  }
  for (size_t k = 1; k < order.size(); ++k) {
    const BrokerTier& t = request.tiers[order[k]];
    const bool cloud = t.kind == TierKind::kCloud;
    WorkerInputs wi;
    wi.name = t.id;
    wi.kind = cloud ? TierKind::kCloud : TierKind::kEdge;
    wi.process_s =
        measured_s(t.id, cloud ? options_.prior_cloud_particle_s : options_.prior_edge_particle_s);
    wi.send_s = options_.scan_bytes / re + (cloud ? options_.scan_bytes / ec : 0.0);
    wi.return_s = options_.update_bytes / re + (cloud ? options_.update_bytes / ec : 0.0);
    if (per_step()) FillFromMeasured(Measured(t.id, t.kind, t.hub), &wi);
    // Its price per particle: the CPU seconds a particle costs it (measured; its process
    // time until then) at its price per CPU-second.
    auto cpu = cpu_per_particle_s_.find(t.id);
    wi.cost = TierPrice(t.kind) * (cpu != cpu_per_particle_s_.end() ? cpu->second : wi.process_s);
    wi.cost_weight = 1.0;
    in.workers.push_back(wi);
  }
  return in;
}

double Broker::Horizon(const DecisionRequest& request) const {
  // A split holds until particles are placed again, at a resampling or a drift
  // re-decision that moved some: the mean interval between those so far.
  return std::max(1.0, static_cast<double>(request.step + 1) /
                           std::max(1, counters_.resamplings + counters_.drift_moves));
}

Migration Broker::Moves(const DecisionRequest& request, double horizon) {
  Migration mig;
  const double per =
      request.migration_bytes > 0.0 ? request.migration_bytes : options_.migration_bytes_prior;
  for (int idx : ModelOrder(request)) {
    // "Current" is where the particles are if none moves.
    mig.current.push_back(idx < 0 ? 0 : request.tiers[idx].natural);
    const TierKind kind = idx < 0 ? TierKind::kRobot : request.tiers[idx].kind;
    double bw =
        kind == TierKind::kCloud ? setup_.edge_cloud_bytes_per_s : setup_.robot_edge_bytes_per_s;
    if (per_step() && idx >= 0) {
      const BrokerTier& t = request.tiers[idx];
      bw = Measured(t.id, t.kind, t.hub).bandwidth_bytes_per_s();
    }
    // Over the tier's link both ways (the hub has no link).
    const bool hub = per_step() ? idx >= 0 && request.tiers[idx].hub : kind == TierKind::kEdge;
    const double link_s = hub ? 0.0 : per / bw;
    double move_s = link_s;
    if (per_step() && setup_.migrate_by_replay && idx >= 0) {
      // By replay the receiver rebuilds the particle from its scans, at its measured time
      // per particle step, scaled by what such stalls measured on it.
      const BrokerTier& t = request.tiers[idx];
      const double units =
          t.replay_units >= 0.0 ? t.replay_units : static_cast<double>(request.step + 1);
      auto sc = replay_scale_.find(t.id);
      move_s += units * Measured(t.id, t.kind, t.hub).ProcessS() *
                (sc == replay_scale_.end() ? 1.0 : sc->second);
    }
    // The moves are paid once for the steps the split holds, the makespan every step.
    if (per_step()) {
      move_s /= horizon;
      mig.migrate_out_s.push_back(link_s / horizon);
    } else {
      mig.migrate_out_s.push_back(move_s);
    }
    mig.migrate_s.push_back(move_s);
  }
  return mig;
}

void Broker::Finish(const DecisionRequest& request, const Model& model, const Migration* mig,
                    SolveResult r, Decision* d) {
  for (auto& [id, m] : measured_) m->MarkDecided();
  d->from_makespan_s = mig == nullptr ? 0.0 : SplitMakespan(model, mig->current);
  d->makespan_s = r.x.empty() ? 0.0 : r.makespan_s;
  d->migration_s = r.x.empty() ? 0.0 : r.migration_s;
  // The gain of moving, in seconds of makespan's worth: the time saved plus the price
  // saved over rho (at rho 0, the time saved alone).
  d->drift_gain_s = d->from_makespan_s - (d->makespan_s + d->migration_s);
  if (mig != nullptr && !r.x.empty() && model.rho > 0.0)
    d->drift_gain_s += (SplitCost(model, mig->current) - r.cost) / model.rho;
  if (r.x.empty() || r.particles != count_) {  // e.g. static_cloud, cloud lost
    d->rules.push_back(Rule::kFallback);
    r = fallback_->Decide(model, mig);
  }
  const bool placed = !r.x.empty() && r.particles == count_;
  const std::vector<int> order = ModelOrder(request);
  for (size_t k = 0; k < order.size(); ++k) {
    if (order[k] < 0) continue;
    TierShare s{request.tiers[order[k]].id, 0, 0.0};
    if (placed) {
      s.particles = r.x[k];
      if (r.x[k] > 0)
        s.step_s = model.tiers[k].fixed_s + static_cast<double>(r.x[k]) * model.tiers[k].time_s;
    } else if (request.tiers[order[k]].hub) {
      s.particles = count_;  // nothing placed: all on the hub, which always exists
    } else {
      continue;
    }
    d->split.push_back(s);
  }
  d->status = d->Has(Rule::kDeadlineRelaxed) || d->Has(Rule::kEnergyOver)
                  ? DecisionStatus::kInfeasible
              : r.status == SolveStatus::kOptimal ? DecisionStatus::kOptimal
              : r.status == SolveStatus::kLimit   ? DecisionStatus::kLimit
                                                  : DecisionStatus::kInfeasible;
  d->objective = r.objective;
  d->cost = r.cost;
  d->nodes = r.nodes;
  d->solve_us = r.solve_us;
  d->makespan_s = r.makespan_s;
  d->migration_s = r.migration_s;
}

void Broker::GateDrift(const DecisionRequest& request, Decision* d) {
  // The solver's split is migration-aware: it leaves the present split only when the
  // moves, amortised over the steps the split holds, pay for themselves in the objective.
  if (Occupied(request) == Occupied(*d)) {
    d->drift = DriftOutcome::kUnchanged;
    return;
  }
  ++counters_.drift_moves;
  d->drift = DriftOutcome::kMoved;
}

double Broker::TierPrice(TierKind kind) const {
  return kind == TierKind::kCloud  ? options_.cloud_usd_per_cpu_s
         : kind == TierKind::kEdge ? options_.edge_usd_per_cpu_s
                                   : 0.0;
}

bool Broker::EnergyApplies(const Model& model) const {
  return AdaptsToEstimates() && model.tiers[0].available && options_.robot_idle_power_w > 0.0 &&
         budget_in_force_j_ < 1e8;
}

bool Broker::WithinEnergy(const Model& model, const SolveResult& r) const {
  return !EnergyApplies(model) || SplitEnergyJ(model, r) <= budget_in_force_j_;
}

double Broker::HeldEnergyJ(const DecisionRequest& request, const Model& model,
                           const Decision& d) const {
  const int robot = ModelOrder(request)[0];
  const double x1 = robot < 0 ? 0.0 : static_cast<double>(request.tiers[robot].held);
  return x1 * robot_er_j_ + options_.robot_idle_power_w * WallRatio() * d.from_makespan_s +
         robot_radio_j_;
}

double Broker::MovedEnergyJ(const DecisionRequest& request, const Model& model,
                            const Decision& d) const {
  const int robot = ModelOrder(request)[0];
  double x1 = 0.0;
  for (const TierShare& t : d.split)
    if (robot >= 0 && t.id == request.tiers[robot].id) x1 = static_cast<double>(t.particles);
  return x1 * robot_er_j_ +
         options_.robot_idle_power_w * WallRatio() * (d.makespan_s + d.migration_s) +
         robot_radio_j_;
}

double Broker::SplitEnergyJ(const Model& model, const SolveResult& r) const {
  if (r.x.empty()) return 0.0;
  return static_cast<double>(r.x[0]) * robot_er_j_ +
         options_.robot_idle_power_w * WallRatio() * r.makespan_s + robot_radio_j_;
}

SolveResult Broker::LeastEnergy(const Model& model, const Migration* mig, const SolveResult& r,
                                Decision* d) {
  // No split keeps the budget: of the policy's splits with the robot held to each count n,
  // the one of least modelled energy, reported infeasible (kEnergyOver).
  SolveResult least;
  double least_j = 0.0;
  for (int64_t n = 0; n <= TierCapacity(model, 0); ++n) {
    Model within = model;
    within.tiers[0].budgets.push_back({"robot energy", 1.0, static_cast<double>(n)});
    const SolveResult rn = policy_->Decide(within, mig);
    if (rn.x.empty() || rn.particles != count_) continue;
    const double e = SplitEnergyJ(model, rn);
    if (least.x.empty() || e < least_j) {
      least = rn;
      least_j = e;
    }
  }
  if (least.x.empty()) {  // not even the deadline: relaxed as for the deadline
    SolveResult none = r;
    none.status = SolveStatus::kInfeasible;
    return none;
  }
  d->rules.push_back(Rule::kEnergyOver);
  d->energy_budget_j = budget_in_force_j_;
  d->energy_j = least_j;
  return least;
}

SolveResult Broker::SolveWithinEnergy(const Model& model, const Migration* mig, Decision* d) {
  SolveResult r = policy_->Decide(model, mig);
  // The robot's step energy, x1 Er + idle power x the step (the modelled makespan times the
  // measured wall/model ratio) + the radio's fixed part, must stay within the budget. The
  // idle term couples the robot's count to the makespan: for each count n the robot may
  // hold, the budget left after n Er is a deadline on the makespan; the best of those
  // solves is the optimum under the constraint.
  if (!EnergyApplies(model) || (r.status != SolveStatus::kInfeasible && WithinEnergy(model, r)))
    return r;
  const double er = robot_er_j_;
  const double per_s = options_.robot_idle_power_w * WallRatio();
  const int64_t cap = TierCapacity(model, 0);
  SolveResult best;
  int64_t best_n = -1;
  for (int64_t n = 0; n <= cap; ++n) {
    const double left_j = budget_in_force_j_ - robot_radio_j_ - static_cast<double>(n) * er;
    if (left_j <= 0.0) break;
    Model within = model;
    within.tiers[0].budgets.push_back({"robot energy", 1.0, static_cast<double>(n)});
    // The per-tier deadline leaves out a split's serial terms: lowered by what a split
    // found still exceeds, until one keeps the budget (each try strictly lower).
    double deadline_s = std::min(model.deadline_s, left_j / per_s);
    for (int tries = 0; tries < kEnergyTries && deadline_s > 0.0; ++tries) {
      within.deadline_s = deadline_s;
      const SolveResult rn = policy_->Decide(within, mig);
      if (rn.x.empty() || rn.particles != count_) break;
      const double excess_j = SplitEnergyJ(model, rn) - budget_in_force_j_;
      if (excess_j > 0.0) {
        deadline_s -= excess_j / per_s;
        continue;
      }
      if (best_n < 0 || rn.objective < best.objective) {
        best = rn;
        best_n = n;
      }
      break;
    }
  }
  if (best_n < 0) return LeastEnergy(model, mig, r, d);
  d->rules.push_back(Rule::kEnergyBudget);
  d->energy_budget_j = budget_in_force_j_;
  d->energy_j = SplitEnergyJ(model, best);
  return best;
}

int64_t Broker::Count(const DecisionRequest& request) {
  if (options_.min_particles <= 0) return setup_.particles;
  count_ = setup_.particles;
  Model model = BuildModel(Inputs(request));
  // The solver's own degradation: X when X fits, else the largest feasible N >= X_min.
  model.min_particles = options_.min_particles;
  const SolveResult r = policy_->Decide(model, nullptr);
  return r.x.empty() ? options_.min_particles : r.particles;
}

int64_t Broker::NextCount(const DecisionRequest& request, int64_t present, bool may_grow) {
  if (options_.min_particles <= 0) return present;
  const int64_t c = Count(request);
  return c < present || (c > present && may_grow) ? c : present;
}

Decision Broker::Decide(const DecisionRequest& request, std::vector<DriftedTier> drifted) {
  Decision d;
  d.step = request.step;
  d.trigger = request.trigger;
  d.drifted = std::move(drifted);
  d.policy = policy_->Name();
  if (request.particles < 0 || request.particles > setup_.particles) {
    throw std::invalid_argument("broker: request.particles must be in [0, " +
                                std::to_string(setup_.particles) + "], got " +
                                std::to_string(request.particles));
  }
  count_ = request.particles > 0 ? request.particles : setup_.particles;
  d.particles = count_;
  d.run_particles = setup_.particles;
  if (count_ < setup_.particles) {
    d.rules.push_back(Rule::kDegraded);
    ++counters_.degraded_decisions;
  }
  if (request.resampled) ++counters_.resamplings;
  if (request.trigger == Trigger::kDrift) ++counters_.drift_decisions;
  Model model = BuildModel(Inputs(request));
  std::optional<Migration> mig;
  if (request.migration_aware) {
    mig = Moves(request, Horizon(request));
  }
  const Migration* m = mig ? &*mig : nullptr;
  SolveResult r = SolveWithinEnergy(model, m, &d);
  if (r.status == SolveStatus::kInfeasible) {
    // No split meets the deadline: the best one without it, reported as infeasible.
    Model relaxed = model;
    relaxed.deadline_s = kNoDeadlineS;
    SolveResult rr = policy_->Decide(relaxed, m);
    if (!rr.x.empty() && rr.particles == count_) {
      r = rr;
      d.rules.push_back(Rule::kDeadlineRelaxed);
      ++counters_.infeasible;
    }
  }
  Finish(request, model, m, r, &d);
  ++counters_.decisions;
  if (request.trigger == Trigger::kDrift || request.trigger == Trigger::kSharedLoad)
    GateDrift(request, &d);
  if (request.trigger == Trigger::kBudget) {
    // The present split breaks a constraint: no gain threshold keeps it.
    ++counters_.budget_decisions;
    // It moves only for less modelled energy than the split in force, the move's
    // (amortised) time included.
    const bool same = Occupied(request) == Occupied(d);
    const bool less = !same && (!request.migration_aware ||
                                MovedEnergyJ(request, model, d) < HeldEnergyJ(request, model, d));
    d.drift = same   ? DriftOutcome::kUnchanged
              : less ? DriftOutcome::kMoved
                     : DriftOutcome::kKeptSmallGain;
    if (less) ++counters_.drift_moves;
    if (!same && !less) ++counters_.drift_kept;
  }
  const bool kept = d.drift == DriftOutcome::kUnchanged || d.drift == DriftOutcome::kKeptSmallGain;
  in_force_makespan_s_ = kept ? d.from_makespan_s : d.makespan_s;
  return d;
}

}  // namespace fogslam_offload
