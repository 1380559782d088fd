#include "coordinator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "fogslam/broker_decision_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/particle_assignment_t.hpp"
#include "fogslam/resampling_plan_t.hpp"
#include "run_report.h"
#include "step_report.h"

namespace fogslam_tiers {
namespace {

using fogslam_offload::Trigger;

int RoleRank(const std::string& role) { return role == "robot" ? 0 : role == "edge" ? 1 : 2; }

fogslam_offload::BrokerSetup Setup(const TierConfig& c) {
  fogslam_offload::BrokerSetup s;
  s.particles = c.particles;
  s.robot_edge_bytes_per_s = c.robot_edge_mbps * 1e6 / 8.0;
  s.edge_cloud_bytes_per_s = c.edge_cloud_mbps * 1e6 / 8.0;
  s.migrate_by_replay = c.migrate_by_replay;
  return s;
}

}  // namespace

Coordinator::Coordinator(const TierConfig& config, const fogslam_rbpf::FilterOptions& options,
                         SecureLcm* lcm, Worker* local)
    : config_(config),
      options_(options),
      lcm_(lcm),
      local_(local),
      history_(config.worker_id, lcm, local),
      broker_(config.broker, Setup(config), fogslam_offload::CreatePolicy(config.policy)),
      roster_(config.edge_id, config.loss_timeout_s),
      start_s_(Now()) {
  lcm_->Subscribe<fogslam::scan_t>(
      kScanChannel, [this](const auto& m) { OnScan(m); }, true);
  lcm_->Subscribe<fogslam::step_result_t>(
      kResultChannel, [this](const auto& m) { OnResult(m); }, true);
  lcm_->Subscribe<fogslam::control_t>(
      kEndChannel, [this](const auto& m) { OnEnd(m); }, true);
  // A worker's request for scans it never saw: resent from the edge's cache.
  lcm_->Subscribe<fogslam::control_t>(
      kScanRequestChannel,
      [this](const fogslam::control_t& m) {
        if (m.command == "scans" && roster_.Known(m.sender) && m.sender != config_.edge_id)
          history_.OnRequest(m);
      },
      true);
  steps_.open(config_.out_dir + "/steps.jsonl");
  if (!steps_) throw std::runtime_error(config_.out_dir + "/steps.jsonl: cannot write");
  decisions_.open(config_.out_dir + "/decisions.jsonl");
  if (!decisions_) throw std::runtime_error(config_.out_dir + "/decisions.jsonl: cannot write");
}

double Coordinator::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Coordinator::WatchLiveness(const SecureLcmOptions& options,
                                std::function<void(const LivenessWatcher::Event&)> on_lost) {
  roster_.Watch(options, std::move(on_lost));
}

void Coordinator::OnHeartbeat(const fogslam::heartbeat_t& m) {
  if (roster_.OnHeartbeat(m, Now())) Returned(m.sender);
}

void Coordinator::Returned(const std::string& sender) {
  const bool returned = !roster_.Alive(sender) && started_;
  roster_.SetAlive(sender, true);
  if (!returned) return;
  events_.push_back("step " + std::to_string(step_) + ": " + sender + " joined");
  redecide_ = true;
  redecide_reason_ = Trigger::kTierReturned;
  // To the edge a tier that was lost holds nothing. One that was only cut off (not
  // restarted) still has its old particles and plan position, and would wait for the
  // plans it missed: it drops its state and takes the plans after this one.
  fogslam::control_t c{};
  c.command = "rejoin";
  c.step = plan_step_;
  c.num_ids = 0;
  lcm_->PublishReliable(For(kControlPrefix, sender), &c, sender,
                        LogGiveUp(config_.worker_id, For(kControlPrefix, sender)));
}

void Coordinator::OnScan(const fogslam::scan_t& m) {
  if (m.step > step_) scans_[m.step] = m;
  if (m.run_steps > 0) run_steps_ = m.run_steps;
  local_->CacheScan(m);
}

void Coordinator::OnResult(const fogslam::step_result_t& m) {
  if (!roster_.NoteResult(m)) return;
  broker_.NoteCompute(m.sender, m.compute_s, m.num_results);
  // Only from a tier that holds particles now: a lost one's particles are gone, even
  // when its results for this step come in after it was heard again.
  auto s = split_.find(m.sender);
  if (gather_.gathering() && m.step == step_ && roster_.Alive(m.sender) && s != split_.end() &&
      s->second > 0)
    gather_.Take(m, Now());
}

void Coordinator::OnEnd(const fogslam::control_t& m) { end_step_ = m.step; }

int64_t Coordinator::Held(const std::string& id) const {
  auto s = split_.find(id);
  return s == split_.end() ? 0 : s->second;
}

ReplayPricing Coordinator::Pricing() const {
  return {config_.edge_id, config_.replay_recompute, broker_.insert_fraction()};
}

fogslam_offload::DecisionRequest Coordinator::Request(Trigger trigger,
                                                      const std::map<std::string, int64_t>* natural,
                                                      const std::vector<Mover>* movers,
                                                      bool resampled, int64_t particles) {
  fogslam_offload::DecisionRequest req;
  req.trigger = trigger;
  req.step = step_;
  req.migration_aware = natural != nullptr;
  req.resampled = resampled;
  req.run_steps = run_steps_;
  req.particles = particles;
  if (natural != nullptr) {
    // Bytes one migration has cost so far in this run (the broker's estimate).
    const MigrationTotals moved = Moved();
    req.migration_bytes =
        moved.migrations > 0 ? static_cast<double>(moved.migrated_bytes) / moved.migrations : 0.0;
  }
  const ReplayPricing pricing = Pricing();
  HeldNodes held;
  for (const auto& id : roster_.OrderedAlive()) {
    fogslam_offload::BrokerTier t;
    t.id = id;
    t.kind = roster_.Kind(id);
    t.hub = id == config_.edge_id;
    t.held = Held(id);
    if (natural != nullptr) {
      auto it = natural->find(id);
      t.natural = it == natural->end() ? 0 : it->second;
    }
    // Per particle: the mean replay over what could move there (a family replays once).
    if (natural != nullptr && movers != nullptr && broker_.per_step() && config_.migrate_by_replay)
      t.replay_units = MeanReplayUnits(book_, pricing, *movers, id, &held);
    req.tiers.push_back(t);
  }
  return req;
}

fogslam_offload::Decision Coordinator::Decide(Trigger trigger,
                                              const std::map<std::string, int64_t>* natural,
                                              const std::vector<Mover>* movers, bool resampled,
                                              int64_t particles,
                                              std::vector<fogslam_offload::DriftedTier> drifted) {
  fogslam_offload::Decision d =
      broker_.Decide(Request(trigger, natural, movers, resampled, particles), std::move(drifted));
  fogslam::broker_decision_t m = DecisionMessage(d);
  lcm_->Publish(kDecisionChannel, &m);
  events_.push_back(DecisionEvent(d, config_.broker));
  decisions_ << DecisionJson(d) << "\n";
  decisions_.flush();
  return d;
}

void Coordinator::Start() {
  split_ = Decide(Trigger::kStart, nullptr, nullptr, false, config_.particles).Split();
  const std::vector<std::string> order = roster_.OrderedAlive();
  uint64_t id = 0;
  book_.slots.clear();
  for (const auto& w : order) {
    fogslam::particle_assignment_t a{};
    a.worker = w;
    a.step = 0;
    const int64_t n = split_.count(w) ? split_[w] : 0;
    for (int64_t i = 0; i < n; ++i) {
      a.particle_ids.push_back(static_cast<int32_t>(id));
      book_.holder[id] = w;
      book_.slots.push_back(id++);
    }
    a.num_particles = static_cast<int32_t>(a.particle_ids.size());
    lcm_->PublishReliable(For(kAssignPrefix, w), &a, w,
                          LogGiveUp(config_.worker_id, For(kAssignPrefix, w)));
  }
  next_id_ = id;
  started_ = true;
}

void Coordinator::ForwardNext() {
  if (gather_.gathering() || finishing_) return;
  auto it = scans_.find(step_ + 1);
  if (it == scans_.end()) return;
  step_ = it->first;
  fogslam::scan_t m = it->second;
  scans_.erase(scans_.begin(), std::next(it));
  m.plan_step = plan_step_;
  for (const auto& [w, n] : split_) {
    if (n <= 0 || !roster_.Alive(w)) continue;
    fogslam::scan_t copy = m;
    lcm_->PublishReliable(For(kWorkPrefix, w), &copy, w,
                          LogGiveUp(config_.worker_id, For(kWorkPrefix, w)));
  }
  gather_.Begin(m, Now());
}

void Coordinator::SendPlan(int64_t step, const std::vector<uint64_t>& child_ids,
                           const std::vector<uint64_t>& parent_ids,
                           const std::vector<std::string>& dests) {
  fogslam::resampling_plan_t plan =
      BuildPlan(book_, config_.edge_id, step, plan_step_, child_ids, parent_ids, dests,
                [this](uint64_t child, const auto& head) { local_->ProvideLineage(child, head); });
  last_plan_.children = child_ids;
  last_plan_.dests = dests;
  last_plan_.parent_holders.clear();
  for (uint64_t p : parent_ids) last_plan_.parent_holders.push_back(book_.holder.at(p));
  for (const auto& w : roster_.OrderedAlive()) {
    fogslam::resampling_plan_t copy = plan;
    lcm_->PublishReliable(For(kPlanPrefix, w), &copy, w,
                          LogGiveUp(config_.worker_id, For(kPlanPrefix, w)));
  }
  plan_step_ = step;
}

void Coordinator::MeasureInsertFraction() {
  // One that scores every fifth beam makes a step far cheaper than an insertion: an
  // insertion and a particle step timed the same way on the edge (scratch particles on its
  // compute quota). Until then replays are charged their particle steps only.
  if (insert_measured_ || step_ < 5 || !broker_.per_step()) return;
  double insert_s = 0.0, step_s = 0.0;
  if (!local_->MeasureInsertCost(step_, &insert_s, &step_s)) return;
  insert_measured_ = true;
  const double fraction = broker_.NoteInsertCost(insert_s, step_s);
  char buf[160];
  std::snprintf(buf, sizeof(buf),
                "step %lld: replay insert fraction %.3f (measured %.3f: insert %.3f ms, "
                "particle step %.3f ms)",
                static_cast<long long>(step_), fraction, insert_s / step_s, 1000.0 * insert_s,
                1000.0 * step_s);
  events_.push_back(buf);
}

bool Coordinator::RefillOnEdge() {
  // The edge has every lineage and every scan: it rebuilds the best particle of the last
  // completed step and refills every slot with it, on itself, stepping this scan again.
  const int n = static_cast<int>(book_.slots.size());
  fogslam_rbpf::Particle best;
  auto head = book_.heads.find(best_id_);
  if (step_ == 0 || head == book_.heads.end() || !local_->RebuildLineage(head->second, &best)) {
    std::fprintf(stderr,
                 "edge: every particle was on lost tiers at step %lld and the edge cannot "
                 "rebuild one; nothing to resample from\n",
                 static_cast<long long>(step_));
    return false;
  }
  const std::vector<uint64_t> ids = book_.Replace(
      std::vector<uint64_t>(n, best_id_), std::vector<std::string>(n, config_.edge_id), &next_id_);
  split_.clear();
  split_[config_.edge_id] = n;
  redecide_ = true;
  redecide_reason_ = Trigger::kTierLost;
  events_.push_back("step " + std::to_string(step_) + ": every particle lost; " +
                    std::to_string(n) + " slots refilled on the edge from its copy of " +
                    "the best lineage");
  std::fprintf(stderr, "edge: every particle lost at step %lld; refilled from the edge's copy\n",
               static_cast<long long>(step_));
  local_->Restore(ids, best, step_, plan_step_);
  gather_.Restart(Now());
  fogslam::scan_t copy = gather_.scan();
  lcm_->PublishReliable(For(kWorkPrefix, config_.edge_id), &copy, config_.edge_id,
                        LogGiveUp(config_.worker_id, For(kWorkPrefix, config_.edge_id)));
  return true;
}

void Coordinator::CompleteStep() {
  const int n = static_cast<int>(book_.slots.size());
  MeasureInsertFraction();
  const fogslam::scan_t& scan = gather_.scan();
  const std::map<uint64_t, const fogslam::particle_result_t*> by_id = gather_.ById();
  book_.Extend(step_, scan.ipc_timestamp, by_id);
  std::vector<double> lw(n);
  std::vector<const fogslam::particle_result_t*> slot_results(n, nullptr);
  bool missing = false;
  for (int i = 0; i < n; ++i) {
    auto it = by_id.find(book_.slots[i]);
    if (it == by_id.end()) {
      lw[i] = -std::numeric_limits<double>::infinity();
      missing = true;
    } else {
      lw[i] = it->second->log_weight;
      slot_results[i] = it->second;
    }
  }
  if (std::all_of(lw.begin(), lw.end(), [](double v) { return std::isinf(v); })) {
    if (!RefillOnEdge()) {
      exit_code_ = 1;
      done_ = true;
    }
    return;  // still gathering step_, now from the edge
  }
  fogslam_rbpf::ResampleDecision d;
  const bool first = step_ == 0 && !missing;
  const uint64_t seed = static_cast<uint64_t>(config_.seed);
  if (first)
    d.neff = n;
  else
    d = fogslam_rbpf::DecideResampling(lw, options_, seed, static_cast<uint64_t>(step_), missing);
  last_neff_ = d.neff;
  const double block_s = Now() - gather_.forward_s();
  if (block_s > config_.broker.deadline_s) ++deadline_misses_;  // Tres, the broker's
  const fogslam::location_update_t up =
      LocationUpdate(scan, *slot_results[d.best], lw, slot_results, d.neff);
  for (const auto& [id, w] : roster_.workers())
    if (w.role == "robot" && w.alive) {
      fogslam::location_update_t copy = up;
      lcm_->PublishReliable(kPoseChannel, &copy, id, LogGiveUp(config_.worker_id, kPoseChannel));
    }
  if (on_update) on_update(up);
  // The broker's measurements of this step: each tier's link time (result arrival - scan
  // forwarded - compute); drift since the last decision re-decides below.
  std::vector<fogslam_offload::DriftedTier> drifted = broker_.ObserveStep(
      gather_.Observe(Tiers(true), step_, plan_step_ >= 0 && step_ == plan_step_ + 1, block_s,
                      lcm_->bytes_sent(), broker_.per_step()));
  // The count from the estimates this step left (the best and N_eff do not depend on it):
  // grown at a resampling, or at once when a tier came back.
  if (!first) {
    const int count =
        NextCount(d.resample || (redecide_ && redecide_reason_ == Trigger::kTierReturned));
    if (count != n) {
      d = fogslam_rbpf::DecideResampling(lw, options_, seed, static_cast<uint64_t>(step_), missing,
                                         count);
    }
  }
  fogslam_io::JsonObject line = StepLine(d, block_s, lw);
  {
    fogslam_io::JsonObject link;
    for (const auto& [w, t] : gather_.link_s()) link.Add(w, t);
    line.Add("link_s", link);
  }
  line.Add("robot_energy_j", broker_.last_robot_energy().total_j());
  line.Add("price_usd", broker_.last_price_usd());
  const bool may_move = broker_.AdaptsToEstimates() && !finishing_ && step_ != end_step_;
  if (d.resample) {
    Resample(d, missing, &line);
  } else if (broker_.over_budget() && may_move) {
    Redecide(Trigger::kBudget, {}, &line);
  } else if (!drifted.empty() && may_move) {
    Redecide(Trigger::kDrift, std::move(drifted), &line);
  } else if (broker_.policy().SharedLoadChanged() && may_move) {
    Redecide(Trigger::kSharedLoad, {}, &line);  // another robot's decision moved its share
  }
  best_id_ = book_.slots[d.best_after];
  steps_ << line.str() << "\n";
  steps_.flush();
  gather_.End();
  if (step_ == end_step_) Finish();
}

std::vector<GatherTier> Coordinator::Tiers(bool alive) const {
  std::vector<GatherTier> out;
  for (const auto& [id, w] : roster_.workers()) {
    if (alive && (!w.alive || w.role.empty())) continue;
    out.push_back({id, roster_.Kind(id), id == config_.edge_id, Held(id), w.bytes_sent});
  }
  return out;
}

fogslam_io::JsonObject Coordinator::StepLine(const fogslam_rbpf::ResampleDecision& d,
                                             double block_s, const std::vector<double>& lw) {
  fogslam_io::JsonObject line;
  // run_steps: the steps the robot announced for the whole run (0: not known), so that a
  // reader of this file (fogslam run's progress bar) knows how far the run is.
  line.Add("step", step_)
      .Add("run_steps", run_steps_)
      .Add("ipc_timestamp", gather_.scan().ipc_timestamp)
      .Add("particle_count", static_cast<int64_t>(lw.size()))
      .Add("neff", d.neff)
      .Add("resampled", d.resample)
      .Add("parallel_block_s", block_s);
  gather_.AddToLine(Tiers(false), lcm_->bytes_sent(), &line);
  line.Add("lost_particles", static_cast<int64_t>(std::count(
                                 lw.begin(), lw.end(), -std::numeric_limits<double>::infinity())));
  return line;
}

std::vector<std::string> Coordinator::PlaceAndNote(const std::vector<int>& parents,
                                                   const std::map<std::string, int64_t>& split) {
  const ReplayPricing pricing = Pricing();
  // The slowest receivers choose first (a replay costs the robot most, the cloud least).
  auto rank = [this](const std::string& id) { return RoleRank(roster_.Role(id)); };
  std::vector<std::string> dests = PlaceChildren(book_, pricing, parents, split, rank);
  broker_.PlanReplay(PlannedReplayUnits(book_, pricing, parents, dests));
  return dests;
}

int Coordinator::NextCount(bool may_grow) {
  const int n = static_cast<int>(book_.slots.size());
  if (config_.broker.min_particles <= 0 || finishing_ || step_ == end_step_) return n;
  return static_cast<int>(
      broker_.NextCount(Request(Trigger::kResampling, nullptr, nullptr, false, n), n, may_grow));
}

void Coordinator::Resample(const fogslam_rbpf::ResampleDecision& d, bool missing,
                           fogslam_io::JsonObject* line) {
  const int n = static_cast<int>(d.parents.size());  // the children: the new count
  Trigger trigger = missing ? Trigger::kTierLost : Trigger::kResampling;
  if (redecide_) trigger = redecide_reason_;
  redecide_ = false;
  // Migration-aware after an ordinary resampling; after a tier was lost or came back
  // the split is solved afresh (the moves are needed either way).
  std::map<std::string, int64_t> natural;
  std::vector<Mover> movers;
  ChildrenAtParents(
      book_, d.parents, [this](const std::string& h) { return roster_.Alive(h); }, &natural,
      &movers);
  split_ = Decide(trigger, trigger == Trigger::kResampling ? &natural : nullptr, &movers, true, n)
               .Split();
  line->Add("decision", SplitText(split_));
  const std::vector<std::string> dests = PlaceAndNote(d.parents, split_);
  int64_t moved = 0;  // children placed away from their parent's tier
  for (int k = 0; k < n; ++k) moved += dests[k] != book_.HolderOfSlot(d.parents[k]) ? 1 : 0;
  line->Add("children_moved", moved);
  {
    fogslam_io::JsonObject at_parents;  // the children per tier if none moved
    for (const auto& [w, c] : natural) at_parents.Add(w, c);
    line->Add("children_at_parents", at_parents);
  }
  std::vector<uint64_t> parent_ids(n);
  for (int k = 0; k < n; ++k) parent_ids[k] = book_.slots[d.parents[k]];
  std::vector<uint64_t> children(n);
  for (int k = 0; k < n; ++k) children[k] = next_id_ + static_cast<uint64_t>(k);
  SendPlan(step_, children, parent_ids, dests);  // the plan names the parents' holders
  book_.Replace(parent_ids, dests, &next_id_);
}

void Coordinator::Redecide(Trigger trigger, std::vector<fogslam_offload::DriftedTier> drifted,
                           fogslam_io::JsonObject* line) {
  // An estimate drifted (e.g. a slower link), or the robot's energy broke its budget:
  // re-decide, migration-aware from where the particles are; they move as themselves
  // (same ids, weights kept).
  const int n = static_cast<int>(book_.slots.size());
  std::vector<int> identity(n);
  for (int k = 0; k < n; ++k) identity[k] = k;
  std::map<std::string, int64_t> natural;
  std::vector<Mover> movers;
  ChildrenAtParents(
      book_, identity, [this](const std::string& h) { return roster_.Alive(h); }, &natural,
      &movers);
  const fogslam_offload::Decision d =
      Decide(trigger, &natural, &movers, false, static_cast<int64_t>(book_.slots.size()),
             std::move(drifted));
  const std::string event = DriftEvent(d, config_.broker);
  if (!event.empty()) events_.push_back(event);
  if (d.drift != fogslam_offload::DriftOutcome::kMoved) return;
  const std::map<std::string, int64_t> next = d.Split();
  const std::vector<std::string> dests = PlaceAndNote(identity, next);
  SendPlan(step_, book_.slots, book_.slots, dests);
  for (int k = 0; k < n; ++k) book_.holder[book_.slots[k]] = dests[k];
  split_ = next;
  line->Add("decision", SplitText(split_));
}

std::shared_ptr<const fogslam_rbpf::TrajectoryNode> Coordinator::BestHead() const {
  auto it = book_.heads.find(best_id_);
  return it == book_.heads.end() ? nullptr : it->second;
}

void Coordinator::Finish() {
  if (finishing_) return;
  finishing_ = true;
  finish_s_ = Now();
  final_id_ = best_id_;
  SendPlan(end_step_ + 1, {final_id_}, {final_id_}, {config_.edge_id});
}

MigrationTotals Coordinator::Moved() const {
  return roster_.Moved({local_->migrations_sent(), local_->migrated_bytes(),
                        local_->full_map_bytes(), local_->rebuilt(), local_->fallbacks()});
}

void Coordinator::WriteOutputs() {
  fogslam_rbpf::WriteParticleOutputs(*local_->Find(final_id_), config_.out_dir);
  RunReport r;
  r.wall_s = Now() - start_s_;
  r.processed_scans = end_step_ + 1;
  r.final_neff = last_neff_;
  r.final_split = split_;
  r.events = events_;
  r.moved = Moved();
  r.history_scans_resent = history_.sent();
  r.history_bytes_resent = history_.bytes();
  r.history_scans_unavailable = history_.unavailable();
  r.deadline_misses = deadline_misses_;
  r.run_steps_announced = run_steps_;
  r.tiers_lost = tiers_lost_;
  WriteRunReport(config_, r, broker_, *lcm_);
}

bool Coordinator::Lost(const std::string& w) {
  if (!roster_.Alive(w)) return true;
  const std::string role = roster_.Role(w);
  roster_.SetAlive(w, false);
  ++tiers_lost_;
  events_.push_back("step " + std::to_string(step_) + ": " + w + " lost");
  std::fprintf(stderr, "edge: %s lost (silent > %.2f s) at step %lld\n", w.c_str(),
               config_.loss_timeout_s, static_cast<long long>(step_));
  if (role == "robot") {
    std::fprintf(stderr, "edge: the robot is lost; giving up\n");
    return false;
  }
  split_.erase(w);
  gather_.Drop(w);  // its particles count as lost in this step too
  redecide_ = true;
  redecide_reason_ = Trigger::kTierLost;
  // Receivers of particles the lost worker was still to send stop waiting for them.
  for (auto& [dest, ids] : last_plan_.Abandoned(w)) {
    fogslam::control_t c{};
    c.particle_ids = ids;
    c.command = "abandon";
    c.step = plan_step_;
    c.num_ids = static_cast<int32_t>(c.particle_ids.size());
    lcm_->PublishReliable(For(kControlPrefix, dest), &c, dest,
                          LogGiveUp(config_.worker_id, For(kControlPrefix, dest)));
  }
  if (finishing_ && book_.holder.count(final_id_) && book_.holder[final_id_] == w) {
    std::fprintf(stderr, "edge: the best particle's holder was lost while finishing\n");
    return false;
  }
  return true;
}

void Coordinator::MaybeStart(double now) {
  std::vector<std::string> missing;
  if (!roster_.Ready(config_.workers, now - start_s_ > config_.join_wait_s, &missing)) return;
  for (const auto& id : missing)
    events_.push_back("start: " + id + " unreachable (model without it)");
  Start();
}

void Coordinator::Shutdown(double now) {
  if (!local_->ready() || local_->Find(final_id_) == nullptr) return;
  WriteOutputs();
  wrote_ = true;
  roster_.StopWatching();  // workers leave now; no more losses to declare
  for (const auto& w : roster_.OrderedAlive()) {
    fogslam::control_t c{};
    c.command = "shutdown";
    c.step = end_step_;
    lcm_->PublishReliable(For(kControlPrefix, w), &c, w,
                          LogGiveUp(config_.worker_id, For(kControlPrefix, w)));
  }
  finish_s_ = now;
}

void Coordinator::Poll() {
  if (done_) return;
  const double now = Now();
  // Losses and returns, in the order they happened.
  for (const Roster::Change& c : roster_.Changes(now)) {
    if (!c.lost) {
      Returned(c.worker);
      continue;
    }
    // Once the outputs are written, workers leave on the shutdown message.
    if (wrote_) continue;
    if (!Lost(c.worker)) {
      exit_code_ = 1;
      done_ = true;
      return;
    }
  }
  history_.Send(now, [this](const std::string& w) {
    if (!roster_.Alive(w)) return -1.0;
    return roster_.Role(w) == "cloud" ? config_.edge_cloud_mbps : config_.robot_edge_mbps;
  });
  if (!started_) {
    MaybeStart(now);
    if (!started_) return;
  }
  if (gather_.gathering()) {
    bool complete = true;
    for (const auto& [w, n] : split_) {
      if (n > 0 && roster_.Alive(w) && !gather_.Has(w)) complete = false;
    }
    if (complete) CompleteStep();
    if (done_) return;
  }
  if (!gather_.gathering() && !finishing_ && end_step_ >= 0 && step_ == end_step_) Finish();
  ForwardNext();
  if (finishing_ && !wrote_) Shutdown(now);
  if (wrote_ && (lcm_->pending_reliable() == 0 || now - finish_s_ > 3.0)) done_ = true;
}

}  // namespace fogslam_tiers
