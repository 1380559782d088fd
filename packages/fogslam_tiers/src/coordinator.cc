#include "coordinator.h"

#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "fogslam/broker_decision_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/particle_assignment_t.hpp"
#include "fogslam/resampling_plan_t.hpp"
#include "fogslam_io/file_util.h"
#include "fogslam_io/stats_writer.h"
#include "fogslam_offload/model.h"
#include "fogslam_offload/solver.h"
#include "fogslam_rbpf/coordination.h"

namespace fogslam_tiers {
namespace {

int RoleRank(const std::string& role) { return role == "robot" ? 0 : role == "edge" ? 1 : 2; }

}  // namespace

Coordinator::Coordinator(const TierConfig& config, const fogslam_rbpf::FilterOptions& options,
                         SecureLcm* lcm, Worker* local)
    : config_(config),
      options_(options),
      lcm_(lcm),
      local_(local),
      policy_(fogslam_offload::CreatePolicy(config.policy)),
      fallback_(fogslam_offload::CreatePolicy("ilp")),
      liveness_(config.loss_timeout_s),
      start_s_(Now()) {
  lcm_->Subscribe<fogslam::scan_t>(
      kScanChannel, [this](const auto& m) { OnScan(m); }, true);
  lcm_->Subscribe<fogslam::step_result_t>(
      kResultChannel, [this](const auto& m) { OnResult(m); }, true);
  lcm_->Subscribe<fogslam::control_t>(
      kEndChannel, [this](const auto& m) { OnEnd(m); }, true);
  lcm_->Subscribe<fogslam::control_t>(
      kScanRequestChannel, [this](const auto& m) { OnScanRequest(m); }, true);
  steps_.open(config_.out_dir + "/steps.jsonl");
  if (!steps_) throw std::runtime_error(config_.out_dir + "/steps.jsonl: cannot write");
}

double Coordinator::Now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<std::string> Coordinator::OrderedAlive() const {
  std::vector<std::string> out;
  for (const auto& [id, w] : workers_)
    if (w.alive) out.push_back(id);
  std::stable_sort(out.begin(), out.end(), [&](const std::string& a, const std::string& b) {
    return RoleRank(workers_.at(a).role) < RoleRank(workers_.at(b).role);
  });
  return out;
}

void Coordinator::WatchLiveness(const SecureLcmOptions& options,
                                std::function<void(const LivenessWatcher::Event&)> on_lost) {
  watcher_ = std::make_unique<LivenessWatcher>(options, config_.loss_timeout_s, std::move(on_lost));
}

void Coordinator::OnHeartbeat(const fogslam::heartbeat_t& m) {
  if (m.role != "robot" && m.role != "edge" && m.role != "cloud") return;
  if (watcher_) {  // it says who is alive; Poll() takes its word
    if (workers_.count(m.sender)) workers_[m.sender].role = m.role;
    return;
  }
  workers_[m.sender].role = m.role;
  if (liveness_.Heard(m.sender, Now())) Returned(m.sender);
}

void Coordinator::Returned(const std::string& sender) {
  WorkerState& w = workers_[sender];
  {
    const bool returned = !w.alive && started_;
    w.alive = true;
    if (returned) {
      events_.push_back("step " + std::to_string(step_) + ": " + sender + " joined");
      redecide_ = true;
      redecide_reason_ = "tier_returned";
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
  }
}

void Coordinator::OnScan(const fogslam::scan_t& m) {
  if (m.step > step_) scans_[m.step] = m;
  if (m.run_steps > 0) run_steps_ = m.run_steps;
  local_->CacheScan(m);
}

void Coordinator::OnResult(const fogslam::step_result_t& m) {
  auto it = workers_.find(m.sender);
  if (it == workers_.end()) return;
  WorkerState& w = it->second;
  w.bytes_sent = m.bytes_sent;
  w.migrations_sent = m.migrations_sent;
  w.migrated_bytes = m.migrated_bytes;
  w.full_map_bytes = m.full_map_bytes;
  w.rebuilt = m.migrations_rebuilt;
  w.fallbacks = m.migrations_fallback;
  if (m.num_results > 0) {
    const double s = m.compute_s / m.num_results;
    w.per_particle_s = w.per_particle_s > 0.0 ? 0.8 * w.per_particle_s + 0.2 * s : s;
  }
  // Only from a tier that holds particles now: a lost one's particles are gone, even
  // when its results for this step come in after it was heard again.
  auto s = split_.find(m.sender);
  if (gathering_ && m.step == step_ && w.alive && s != split_.end() && s->second > 0) {
    if (!results_.count(m.sender)) arrival_s_[m.sender] = Now();
    results_[m.sender] = m;
  }
}

void Coordinator::OnEnd(const fogslam::control_t& m) { end_step_ = m.step; }

void Coordinator::OnScanRequest(const fogslam::control_t& m) {
  if (m.command != "scans" || !workers_.count(m.sender) || m.sender == config_.edge_id) return;
  if (m.num_ids % 2 != 0) {
    std::fprintf(stderr, "edge: scan request from %s with %d step bounds (not pairs); ignored\n",
                 m.sender.c_str(), m.num_ids);
    return;
  }
  std::set<int64_t>& queue = history_queue_[m.sender];
  int64_t unavailable = 0;
  for (int32_t i = 0; i + 1 < m.num_ids; i += 2) {
    const int64_t first = m.particle_ids[i], last = m.particle_ids[i + 1];
    if (first < 0 || last < first || last - first > 1000000) {
      std::fprintf(stderr, "edge: scan request from %s for steps %lld-%lld; ignored\n",
                   m.sender.c_str(), static_cast<long long>(first), static_cast<long long>(last));
      continue;
    }
    for (int64_t s = first; s <= last; ++s) {
      if (local_->CachedScan(s) != nullptr)
        queue.insert(s);
      else
        ++unavailable;  // the worker falls back to the whole state
    }
  }
  history_unavailable_ += unavailable;
  std::fprintf(stderr, "edge: %s asked for %zu scans it never saw; resending%s\n", m.sender.c_str(),
               queue.size(),
               unavailable > 0 ? (" (" + std::to_string(unavailable) + " not here)").c_str() : "");
}

void Coordinator::SendHistory(double now) {
  const double dt = history_last_s_ > 0.0 ? now - history_last_s_ : 0.0;
  history_last_s_ = now;
  for (auto it = history_queue_.begin(); it != history_queue_.end();) {
    const std::string& w = it->first;
    auto ws = workers_.find(w);
    if (it->second.empty() || ws == workers_.end() || !ws->second.alive) {
      history_tokens_.erase(w);
      it = history_queue_.erase(it);
      continue;
    }
    // Half the link's rate, in bursts below tbf's (the testbed's) 10 ms of the link: the
    // resend must not crowd out the step traffic on the same link.
    const double mbps =
        ws->second.role == "cloud" ? config_.edge_cloud_mbps : config_.robot_edge_mbps;
    const double rate = 0.5 * mbps * 1e6 / 8.0, cap = std::max(3000.0, 0.005 * rate);
    double& tokens = history_tokens_.emplace(w, cap).first->second;
    tokens = std::min(cap, tokens + dt * rate);
    while (!it->second.empty() && tokens > 0.0) {
      const int64_t step = *it->second.begin();
      it->second.erase(it->second.begin());
      const fogslam::scan_t* cached = local_->CachedScan(step);
      if (cached == nullptr) continue;
      fogslam::scan_t copy = *cached;
      copy.plan_step = kHistoryPlanStep;
      const int64_t bytes = lcm_->PublishReliable(
          For(kWorkPrefix, w), &copy, w, LogGiveUp(config_.worker_id, For(kWorkPrefix, w)));
      tokens -= static_cast<double>(bytes);
      ++history_sent_;
      history_bytes_ += bytes;
    }
    ++it;
  }
}

double Coordinator::ReplayUnits(const fogslam_rbpf::TrajectoryNode* head, const std::string& dest,
                                HeldNodes* cache) const {
  if (head == nullptr) return 0.0;
  const double insert =
      insert_fraction_ > 0.0 ? insert_fraction_ : config_.broker_replay_insert_fraction;
  const double t = static_cast<double>(head->step);
  // The edge has every lineage: it inserts the scans along it, no step is recomputed.
  // With the poses sent (replay_recompute = 0) every receiver only inserts.
  if (dest == config_.edge_id || !config_.replay_recompute) return insert * (t + 1.0);
  auto it = cache->find(dest);
  if (it == cache->end()) {
    auto& set = (*cache)[dest];
    for (const auto& [id, h] : holder_) {
      if (h != dest) continue;
      auto hd = heads_.find(id);
      for (const fogslam_rbpf::TrajectoryNode* n = hd == heads_.end() ? nullptr : hd->second.get();
           n != nullptr && set.insert(n).second; n = n->parent.get()) {
      }
    }
    it = cache->find(dest);
  }
  // The receiver inserts its anchor's lineage (steps 0..a), then recomputes a+1..t.
  double a = -1.0;
  for (const fogslam_rbpf::TrajectoryNode* n = head; n != nullptr; n = n->parent.get())
    if (it->second.count(n)) {
      a = static_cast<double>(n->step);
      break;
    }
  return insert * (a + 1.0) + (t - a);
}

std::map<std::string, int64_t> Coordinator::Decide(const std::string& reason,
                                                   const std::map<std::string, int64_t>* natural,
                                                   const std::vector<Mover>* movers) {
  const bool after_resampling = natural != nullptr;
  const std::vector<std::string> order = OrderedAlive();
  fogslam_offload::OffloadInputs in;
  in.particles = config_.particles;
  in.rho = config_.broker_rho;
  in.deadline_s = config_.broker_deadline_s;
  // per_step: the scan and the results' fixed part are charged once per tier used, each
  // particle its process time and its result's bytes, from measurements (docs/offload.md
  // "Per-step terms"); paper: DESIGN.md 5 as written.
  const bool per_step = config_.broker_model == "per_step";
  const double re = config_.robot_edge_mbps * 1e6 / 8.0, ec = config_.edge_cloud_mbps * 1e6 / 8.0;
  std::vector<std::string> names;  // model tier k -> worker id
  bool have_robot = false;
  for (const auto& id : order) {
    const WorkerState& w = workers_.at(id);
    if (w.role != "robot" || have_robot) continue;
    have_robot = true;
    names.push_back(id);
    const double pr = per_step                 ? Measured(id).ProcessS()
                      : w.per_particle_s > 0.0 ? w.per_particle_s
                                               : config_.prior_robot_particle_s;
    in.robot.process_s = pr;
    if (per_step) fogslam_offload::FillFromMeasured(Measured(id), &in.robot);
    in.robot.energy_per_particle_j = config_.robot_particle_power_w * pr;
    in.robot.comm_energy_j = config_.robot_comm_energy_j;
    in.robot.energy_factor = config_.robot_energy_factor;
    in.robot.energy_budget_j = config_.robot_energy_budget_j;
  }
  if (!have_robot) {
    names.push_back("");
    in.robot.available = false;
  }
  for (const auto& id : order) {
    const WorkerState& w = workers_.at(id);
    if (w.role == "robot") continue;
    fogslam_offload::WorkerInputs wi;
    wi.name = id;
    const bool cloud = w.role == "cloud";
    wi.kind = cloud ? fogslam_offload::TierKind::kCloud : fogslam_offload::TierKind::kEdge;
    wi.process_s = w.per_particle_s > 0.0
                       ? w.per_particle_s
                       : (cloud ? config_.prior_cloud_particle_s : config_.prior_edge_particle_s);
    wi.send_s = config_.scan_bytes / re + (cloud ? config_.scan_bytes / ec : 0.0);
    wi.return_s = config_.update_bytes / re + (cloud ? config_.update_bytes / ec : 0.0);
    if (per_step) fogslam_offload::FillFromMeasured(Measured(id), &wi);
    wi.cost = cloud ? config_.cloud_cost : config_.edge_cost;
    wi.cost_weight = cloud ? config_.cloud_cost_weight : config_.edge_cost_weight;
    in.workers.push_back(wi);
    names.push_back(id);
  }
  fogslam_offload::Model model = fogslam_offload::BuildModel(in);
  fogslam_offload::Migration mig;
  std::vector<int64_t> from_x;
  std::string horizon_note, hold_note;
  // Before every tier that holds particles has been measured on broker_drift_min_samples
  // steps (the drift rule's reason: early samples differ from later ones by more than any
  // gain threshold), a resampling gives no tier more particles than it held before or
  // than its particles' children, whichever is more: the broker may undo what the
  // weights did to the split it decided, but does not act on early estimates.
  std::string unmeasured;
  if (after_resampling && reason == "resampling" && config_.policy == "ilp")
    unmeasured = UnmeasuredHolders();
  if (after_resampling) {
    // Bytes one migration has cost so far in this run (the broker's estimate).
    int64_t moved = 0, bytes = 0;
    for (const auto& [id, w] : workers_) {
      const bool self = id == config_.edge_id;
      moved += self ? local_->migrations_sent() : w.migrations_sent;
      bytes += self ? local_->migrated_bytes() : w.migrated_bytes;
    }
    const double per =
        moved > 0 ? static_cast<double>(bytes) / moved : config_.migration_bytes_prior;
    // A split holds until particles are placed again, at a resampling or a drift
    // re-decision that moved some: the mean interval between those so far. A drift move
    // changes the counts, and what it gains lasts as long as the new counts are the right
    // ones, past the next resampling (whose children stay where their parents are): it is
    // paid over at least broker_drift_horizon_steps. Early in a run the mean interval is
    // the few steps run so far, and a move of k particles then costs about k insertions a
    // step at any step, so a start split that is off stayed off (docs/offload.md).
    double horizon =
        std::max(1.0, static_cast<double>(step_ + 1) / std::max(1, resamplings_ + drift_moves_));
    if (reason.rfind("drift", 0) == 0)
      horizon = std::max(horizon, static_cast<double>(config_.broker_drift_horizon_steps));
    // A log replay ends where the robot said: the split decided now holds for the steps
    // after this one and no longer (broker_end_horizon).
    if (per_step && config_.broker_end_horizon && run_steps_ > 0) {
      const double left = std::max(1.0, static_cast<double>(run_steps_ - 1 - step_));
      if (left < horizon) {
        horizon = left;
        ++end_capped_;
        char buf[96];
        std::snprintf(buf, sizeof(buf), "; moves paid over the %lld steps left",
                      static_cast<long long>(run_steps_ - 1 - step_));
        horizon_note = buf;
      }
    }
    HeldNodes held;
    for (size_t k = 0; k < names.size(); ++k) {
      // "Current" is where the children are if none moves: on their parents' tiers.
      auto it = natural->find(names[k]);
      mig.current.push_back(it == natural->end() ? 0 : it->second);
      const std::string role = names[k].empty() ? "robot" : workers_.at(names[k]).role;
      double bw = role == "cloud" ? ec : re;
      if (per_step && !names[k].empty()) bw = Measured(names[k]).bandwidth_bytes_per_s();
      // Over the tier's link both ways (the edge's own worker is the hub: no link).
      const bool hub = per_step ? names[k] == config_.edge_id : role == "edge";
      const double link_s = hub ? 0.0 : per / bw;
      double move_s = link_s;
      if (per_step && config_.migrate_by_replay && !names[k].empty()) {
        // By replay the receiver rebuilds the particle from its scans: it inserts its
        // anchor's lineage and recomputes the steps after it (ReplayUnits), at its
        // measured time per particle step, scaled by what such stalls measured on it.
        // Per particle: the mean over what could move there (a family replays once).
        double units = 0.0;
        int64_t count = 0;
        if (movers != nullptr) {
          for (const Mover& m : *movers) {
            if (m.holder == names[k]) continue;
            units += ReplayUnits(m.head, names[k], &held);
            count += m.count;
          }
        }
        if (count == 0) {  // no lineage known: the whole trajectory
          units = static_cast<double>(step_ + 1);
          count = 1;
        }
        auto sc = replay_scale_.find(names[k]);
        move_s += units / static_cast<double>(count) * Measured(names[k]).ProcessS() *
                  (sc == replay_scale_.end() ? 1.0 : sc->second);
      }
      // The moves are paid once for the steps the split holds (horizon), the makespan
      // every step.
      if (per_step) {
        move_s /= horizon;
        mig.migrate_out_s.push_back(link_s / horizon);
      } else {
        mig.migrate_out_s.push_back(move_s);
      }
      mig.migrate_s.push_back(move_s);
    }
    from_x = mig.current;
    if (!unmeasured.empty()) {
      for (size_t k = 0; k < names.size() && k < model.tiers.size(); ++k) {
        auto held = names[k].empty() ? split_.end() : split_.find(names[k]);
        const int64_t before = held == split_.end() ? 0 : held->second;
        model.tiers[k].budgets.push_back(
            {"held until measured", 1.0, static_cast<double>(std::max(before, mig.current[k]))});
      }
      ++resampling_held_;
      char buf[200];
      std::snprintf(buf, sizeof(buf),
                    "; no tier above its count or its children's (steps measured: %s, below %d)",
                    unmeasured.c_str(), config_.broker_drift_min_samples);
      hold_note = buf;
    }
  }
  std::string used = config_.policy;
  fogslam_offload::SolveResult r = policy_->Decide(model, after_resampling ? &mig : nullptr);
  // No split meets the deadline: the best one without it, reported as infeasible.
  bool infeasible = false;
  if (r.status == fogslam_offload::SolveStatus::kInfeasible) {
    fogslam_offload::Model relaxed = model;
    relaxed.deadline_s = 1e6;
    fogslam_offload::SolveResult rr = policy_->Decide(relaxed, after_resampling ? &mig : nullptr);
    if (!rr.x.empty() && rr.particles == config_.particles) {
      r = rr;
      infeasible = true;
      ++infeasible_decisions_;
    }
  }
  // A split over several tiers only for a clear modelled gain over the best one-tier
  // split (broker_split_min_gain): it waits each step for the slowest of its tiers.
  std::string one_tier_note;
  if (config_.policy == "ilp" && config_.broker_split_min_gain > 0.0 && !r.x.empty() &&
      r.particles == config_.particles) {
    int used_tiers = 0;
    for (const int64_t v : r.x) used_tiers += v > 0 ? 1 : 0;
    fogslam_offload::Model within = model;
    if (infeasible) within.deadline_s = 1e6;
    const double rho = model.rho;
    fogslam_offload::SolveResult best_one;
    for (size_t k = 0; used_tiers >= 2 && k < names.size(); ++k) {
      if (names[k].empty() ||
          fogslam_offload::TierCapacity(within, static_cast<int>(k)) < config_.particles) {
        continue;
      }
      std::vector<int64_t> x(names.size(), 0);
      x[k] = config_.particles;
      fogslam_offload::SolveResult one = r;
      one.x = x;
      one.makespan_s = fogslam_offload::SplitMakespan(model, x);
      one.cost = fogslam_offload::SplitCost(model, x);
      one.migration_s = 0.0;
      if (after_resampling) {
        for (size_t j = 0; j < names.size(); ++j) {
          const int64_t d = x[j] - mig.current[j];
          const double per = d > 0 ? mig.migrate_s[j] : mig.migrate_out_s[j];
          one.migration_s = std::max(one.migration_s, std::abs(static_cast<double>(d)) * per);
        }
      }
      one.objective = one.cost + rho * (one.makespan_s + one.migration_s);
      if (best_one.x.empty() || one.objective < best_one.objective) best_one = one;
    }
    const double one_s = best_one.makespan_s + best_one.migration_s;
    const double gain = one_s - (r.makespan_s + r.migration_s);
    if (!best_one.x.empty() && gain < config_.broker_split_min_gain * one_s) {
      ++one_tier_kept_;
      char buf[200];
      std::snprintf(buf, sizeof(buf),
                    "; one tier taken (a split's modelled gain %.2f ms of %.1f ms, below %.0f %%)",
                    1000.0 * gain, 1000.0 * one_s, 100.0 * config_.broker_split_min_gain);
      one_tier_note = buf;
      r = best_one;
    }
  }
  for (const auto& [id, w] : workers_)
    if (w.measured) w.measured->MarkDecided();
  decided_from_s_ = from_x.empty() ? 0.0 : fogslam_offload::SplitMakespan(model, from_x);
  decided_makespan_s_ = r.x.empty() ? 0.0 : r.makespan_s;
  decided_migration_s_ = r.x.empty() ? 0.0 : r.migration_s;
  if (r.x.empty() || r.particles != config_.particles) {
    used = config_.policy + "->ilp";  // e.g. static_cloud with the cloud lost
    r = fallback_->Decide(model, after_resampling ? &mig : nullptr);
  }
  std::map<std::string, int64_t> split;
  if (r.x.empty() || r.particles != config_.particles) {
    split[config_.edge_id] = config_.particles;  // the edge always exists
  } else {
    for (size_t k = 0; k < names.size(); ++k)
      if (!names[k].empty()) split[names[k]] = r.x[k];
  }
  ++decisions_;
  fogslam::broker_decision_t d{};
  d.step = step_;
  d.policy = used;
  d.status = infeasible                                              ? "infeasible"
             : r.status == fogslam_offload::SolveStatus::kOptimal    ? "optimal"
             : r.status == fogslam_offload::SolveStatus::kInfeasible ? "infeasible"
                                                                     : "limit";
  d.reason = reason;
  for (const auto& [id, n] : split) {
    d.workers.push_back(id);
    d.particles.push_back(static_cast<int32_t>(n));
  }
  d.num_workers = static_cast<int32_t>(d.workers.size());
  d.objective = r.objective;
  d.makespan_s = r.makespan_s;
  d.nodes = r.nodes;
  d.solve_us = r.solve_us;
  lcm_->Publish(kDecisionChannel, &d);
  std::string text;
  for (const auto& [id, n] : split)
    text += (text.empty() ? "" : " ") + id + "=" + std::to_string(n);
  // Each used tier's modelled step (F_k + x_k T_k), to set against steps.jsonl.
  std::string per_tier;
  for (size_t k = 0; k < names.size() && k < r.x.size() && k < model.tiers.size(); ++k) {
    if (r.x[k] <= 0) continue;
    char buf[64];
    std::snprintf(
        buf, sizeof(buf), "%s%s %.1f", per_tier.empty() ? ": " : ", ",
        names[k].empty() ? "robot" : names[k].c_str(),
        1000.0 * (model.tiers[k].fixed_s + static_cast<double>(r.x[k]) * model.tiers[k].time_s));
    per_tier += buf;
  }
  char model_ms[320];
  std::snprintf(model_ms, sizeof(model_ms), " [model %.1f ms%s%s]", 1000.0 * r.makespan_s,
                per_tier.c_str(), infeasible ? ", infeasible under the deadline" : "");
  // Tiers that held no particles were priced at their priors times the busy tiers' work.
  std::string scale_note;
  if (config_.broker_model == "per_step" && std::fabs(work_scale_ - 1.0) >= 0.005) {
    std::string idle;
    for (const auto& [id, w] : workers_) {
      if (!w.alive || w.role.empty()) continue;
      auto s = split_.find(id);
      if (s == split_.end() || s->second <= 0) idle += (idle.empty() ? "" : ", ") + id;
    }
    if (!idle.empty()) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), "; idle at %.2f× their priors: ", work_scale_);
      scale_note = buf + idle;
    }
  }
  events_.push_back("step " + std::to_string(step_) + ": decision (" + reason + ", " + used +
                    "): " + text + model_ms + hold_note + horizon_note + one_tier_note +
                    scale_note);
  return split;
}

std::string Coordinator::UnmeasuredHolders() {
  std::string out;
  for (const auto& [w, c] : split_) {
    if (c <= 0) continue;
    const int64_t k = Measured(w).samples();
    if (k < config_.broker_drift_min_samples)
      out += (out.empty() ? "" : ", ") + w + " " + std::to_string(k);
  }
  return out;
}

fogslam_offload::MeasuredTier& Coordinator::Measured(const std::string& id) {
  WorkerState& w = workers_[id];
  if (!w.measured) {
    const double re = config_.robot_edge_mbps * 1e6 / 8.0, ec = config_.edge_cloud_mbps * 1e6 / 8.0;
    fogslam_offload::ProfilerOptions o;
    o.drift_fraction = config_.broker_drift_fraction;
    o.min_transfer_change_s = 0.001;  // per-step link samples wobble by ~0.1-1 ms
    o.mean_first_samples = true;      // one odd early step is not the tier's speed
    o.decision_smoothing = config_.broker_decision_smoothing;
    fogslam_offload::TierPrior p;
    const bool self = id == config_.edge_id;
    if (w.role == "robot") {
      p.process_s = config_.prior_robot_particle_s;
      p.bandwidth_bytes_per_s = re;
      p.step_overhead_s = config_.prior_robot_step_s;
    } else if (w.role == "cloud") {
      p.process_s = config_.prior_cloud_particle_s;
      p.bandwidth_bytes_per_s = ec;
      p.step_overhead_s = config_.prior_cloud_step_s;
    } else {
      p.process_s = config_.prior_edge_particle_s;
      // The edge's own worker is on its bus inside the host; another edge over re.
      p.bandwidth_bytes_per_s = self ? 1e9 / 8.0 : re;
      p.step_overhead_s = config_.prior_edge_step_s;
    }
    // The edge's own worker computes on the coordinator's CPU quota: while it holds
    // particles the coordinator forwards and gathers the other tiers' messages later.
    p.serial_s = self ? config_.broker_edge_serial_s : config_.broker_serial_s;
    w.measured = std::make_shared<fogslam_offload::MeasuredTier>(o, p);
  }
  return *w.measured;
}

std::string Coordinator::MeasureStep() {
  link_s_.clear();
  if (config_.broker_model != "per_step") return "";
  // The first step after a plan waits for its migrations: not the link's time, but what
  // the replays cost (against what the broker expected). Step 0 only inserts the first
  // scan (and starts every tier's threads): not a step's time either.
  const bool after_plan = plan_step_ >= 0 && step_ == plan_step_ + 1;
  const bool first = step_ == 0;
  const double scan_bytes = static_cast<double>(current_scan_.getEncodedSize());
  // While the edge's own worker steps, this loop handles no messages: a result that came
  // in meanwhile is seen only when the edge's is (its link time is the edge's compute,
  // not its link's). Such a sample says only "no later than that": it is not fed.
  auto own = arrival_s_.find(config_.edge_id);
  for (const auto& [id, r] : results_) {
    auto a = arrival_s_.find(id);
    if (a == arrival_s_.end() || r.num_results <= 0) continue;
    const double link = std::max(0.0, a->second - forward_s_ - r.compute_s);
    link_s_[id] = link;
    if (after_plan) {
      auto planned = planned_replay_s_.find(id);
      if (planned != planned_replay_s_.end() && planned->second > 0.002) {
        // The stall: this step's link time beyond what the tier's link usually takes.
        const fogslam_offload::MeasuredTier& m = Measured(id);
        const double usual =
            m.PredictStepS(r.num_results) - static_cast<double>(r.num_results) * m.ProcessS();
        const double ratio = std::clamp(std::max(0.0, link - usual) / planned->second, 0.25, 20.0);
        auto [sc, fresh] = replay_scale_.emplace(id, ratio);
        if (!fresh) sc->second = 0.5 * sc->second + 0.5 * ratio;
      }
      continue;
    }
    if (first) continue;
    if (id != config_.edge_id && own != arrival_s_.end() &&
        std::fabs(a->second - own->second) < 0.002)
      continue;
    Measured(id).AddStep(r.num_results, r.compute_s, link, scan_bytes,
                         static_cast<double>(r.getEncodedSize()));
  }
  // The tiers holding particles say how heavy this stretch of the log is against their
  // priors; a tier holding none is priced at its prior times that (broker_work_scale_max).
  std::vector<std::pair<double, double>> busy;
  for (const auto& [id, w] : workers_) {
    if (!w.alive || w.role.empty() || !w.measured || w.measured->samples() == 0) continue;
    auto s = split_.find(id);
    if (s != split_.end() && s->second > 0)
      busy.emplace_back(w.measured->ProcessS(), w.measured->PriorProcessS());
  }
  work_scale_ = fogslam_offload::WorkScale(busy, config_.broker_work_scale_max);
  std::string drifted;
  for (const auto& [id, w] : workers_) {
    if (!w.alive || w.role.empty()) continue;
    auto s = split_.find(id);
    if (s == split_.end() || s->second <= 0) {
      Measured(id).Idle(config_.broker_idle_decay, work_scale_);
      continue;
    }
    if (w.measured && w.measured->Drifted()) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "%s%s step %.1f ms at %lld", drifted.empty() ? "" : ", ",
                    id.c_str(), 1000.0 * w.measured->PredictStepS(s->second),
                    static_cast<long long>(s->second));
      drifted += buf;
    }
  }
  return drifted;
}

void Coordinator::Start() {
  split_ = Decide("start", nullptr);
  const std::vector<std::string> order = OrderedAlive();
  uint64_t id = 0;
  slots_.clear();
  for (const auto& w : order) {
    fogslam::particle_assignment_t a{};
    a.worker = w;
    a.step = 0;
    const int64_t n = split_.count(w) ? split_[w] : 0;
    for (int64_t i = 0; i < n; ++i) {
      a.particle_ids.push_back(static_cast<int32_t>(id));
      holder_[id] = w;
      slots_.push_back(id++);
    }
    a.num_particles = static_cast<int32_t>(a.particle_ids.size());
    lcm_->PublishReliable(For(kAssignPrefix, w), &a, w,
                          LogGiveUp(config_.worker_id, For(kAssignPrefix, w)));
  }
  next_id_ = id;
  started_ = true;
}

void Coordinator::ForwardNext() {
  if (gathering_ || finishing_) return;
  auto it = scans_.find(step_ + 1);
  if (it == scans_.end()) return;
  step_ = it->first;
  fogslam::scan_t m = it->second;
  scans_.erase(scans_.begin(), std::next(it));
  m.plan_step = plan_step_;
  for (const auto& [w, n] : split_) {
    if (n <= 0 || !workers_[w].alive) continue;
    fogslam::scan_t copy = m;
    lcm_->PublishReliable(For(kWorkPrefix, w), &copy, w,
                          LogGiveUp(config_.worker_id, For(kWorkPrefix, w)));
  }
  gathering_ = true;
  results_.clear();
  arrival_s_.clear();
  forward_s_ = Now();
  current_scan_ = m;
}

std::vector<std::string> Coordinator::Place(const std::vector<int>& parents,
                                            const std::map<std::string, int64_t>& split) const {
  // Children of one parent are a family: on the parent's tier they cost nothing, and a
  // family moved whole sends its map's missing tiles once. So over-full tiers give away
  // whole families (the largest that fits first) and deficits are filled with whole
  // families where possible; only the remainder splits a family.
  const size_t n = parents.size();
  std::vector<std::string> dest(n);
  std::map<std::string, int64_t> count;
  std::map<std::string, std::map<int, std::vector<size_t>>> families;  // tier -> parent -> kids
  for (size_t k = 0; k < n; ++k) {
    const std::string& h = holder_.at(slots_[parents[k]]);
    auto sit = split.find(h);
    if (sit != split.end() && sit->second > 0) {
      dest[k] = h;
      ++count[h];
      families[h][parents[k]].push_back(k);
    }
  }
  std::map<int, std::vector<size_t>> pool;  // parent -> children without a tier
  for (size_t k = 0; k < n; ++k)
    if (dest[k].empty()) pool[parents[k]].push_back(k);
  // Takes up to `want` children out of `groups`, whole groups first: the largest fitting
  // one, or with `cost` (a group's replay work on the receiver per child) the cheapest
  // per child, the larger at equal cost.
  using Groups = std::map<int, std::vector<size_t>>;
  auto take = [](Groups* groups, int64_t want, const std::function<double(int, size_t)>& cost) {
    std::vector<size_t> out;
    while (want > 0 && !groups->empty()) {
      auto best = groups->end();
      double best_cost = 0.0;
      for (auto it = groups->begin(); it != groups->end(); ++it) {
        const int64_t size = static_cast<int64_t>(it->second.size());
        if (size > want) continue;
        const double c = cost ? cost(it->first, it->second.size()) : 0.0;
        if (best == groups->end() || c < best_cost ||
            (c == best_cost && size > static_cast<int64_t>(best->second.size()))) {
          best = it;
          best_cost = c;
        }
      }
      if (best == groups->end()) {  // every group is larger: split the cheapest / smallest
        best = groups->begin();
        for (auto it = groups->begin(); it != groups->end(); ++it) {
          const double c = cost ? cost(it->first, 1) : 0.0;
          const double b = cost ? cost(best->first, 1) : 0.0;
          if (c < b || (c == b && it->second.size() < best->second.size())) best = it;
        }
        while (want > 0) {
          out.push_back(best->second.back());
          best->second.pop_back();
          --want;
        }
        break;
      }
      want -= static_cast<int64_t>(best->second.size());
      out.insert(out.end(), best->second.begin(), best->second.end());
      groups->erase(best);
    }
    return out;
  };
  for (auto& [h, fams] : families) {
    const int64_t excess = count[h] - split.at(h);
    if (excess <= 0) continue;
    for (size_t k : take(&fams, excess, nullptr)) {
      dest[k].clear();
      --count[h];
      pool[parents[k]].push_back(k);
    }
  }
  HeldNodes held;
  // The slowest receivers choose first (a replay costs the robot most, the cloud least).
  std::vector<std::pair<std::string, int64_t>> fill(split.begin(), split.end());
  auto rank = [this](const std::string& id) {
    auto it = workers_.find(id);
    const std::string role = it == workers_.end() ? "" : it->second.role;
    return role == "robot" ? 0 : role == "edge" ? 1 : 2;
  };
  std::stable_sort(fill.begin(), fill.end(),
                   [&](const auto& a, const auto& b) { return rank(a.first) < rank(b.first); });
  for (const auto& [w, want] : fill) {
    if (count[w] >= want) continue;
    const std::string receiver = w;
    auto cost = [&](int parent, size_t size) {
      auto head = heads_.find(slots_[parent]);
      return ReplayUnits(head == heads_.end() ? nullptr : head->second.get(), receiver, &held) /
             static_cast<double>(size);
    };
    for (size_t k : take(&pool, want - count[w], cost)) {
      dest[k] = w;
      ++count[w];
    }
  }
  return dest;
}

void Coordinator::NotePlannedReplay(const std::vector<int>& parents,
                                    const std::vector<std::string>& dests) {
  planned_replay_s_.clear();
  if (config_.broker_model != "per_step" || !config_.migrate_by_replay) return;
  HeldNodes held;
  std::map<std::string, std::unordered_set<int>> families;  // a family replays once
  for (size_t k = 0; k < parents.size(); ++k) {
    const std::string& from = holder_.at(slots_[parents[k]]);
    if (dests[k] == from || !families[dests[k]].insert(parents[k]).second) continue;
    auto head = heads_.find(slots_[parents[k]]);
    planned_replay_s_[dests[k]] +=
        ReplayUnits(head == heads_.end() ? nullptr : head->second.get(), dests[k], &held) *
        Measured(dests[k]).ProcessS();
  }
}

void Coordinator::SendPlan(int64_t step, const std::vector<uint64_t>& child_ids,
                           const std::vector<uint64_t>& parent_ids,
                           const std::vector<std::string>& dests) {
  fogslam::resampling_plan_t plan{};
  plan.step = step;
  plan.previous_step = plan_step_;
  plan.num_children = static_cast<int32_t>(child_ids.size());
  for (size_t k = 0; k < child_ids.size(); ++k) {
    plan.child_ids.push_back(static_cast<int32_t>(child_ids[k]));
    plan.parent_ids.push_back(static_cast<int32_t>(parent_ids[k]));
    plan.destinations.push_back(dests[k]);
  }
  // Replay anchors: for a child migrating to worker D, the newest node of its parent's
  // lineage that a particle on D also descends from (D holds that node already).
  using fogslam_rbpf::TrajectoryNode;
  std::map<std::string, std::unordered_map<const TrajectoryNode*, uint64_t>> has;
  auto nodes_on = [&](const std::string& d) -> const auto& {
    auto it = has.find(d);
    if (it != has.end()) return it->second;
    auto& set = has[d];
    for (const auto& [id, h] : holder_) {
      if (h != d) continue;
      auto head = heads_.find(id);
      for (const TrajectoryNode* n = head == heads_.end() ? nullptr : head->second.get();
           n != nullptr && set.emplace(n, id).second; n = n->parent.get()) {
      }
    }
    return set;
  };
  for (size_t k = 0; k < child_ids.size(); ++k) {
    int32_t anchor_id = -1;
    int64_t anchor_step = -1;
    const std::string& from = holder_.at(parent_ids[k]);
    auto head = heads_.find(parent_ids[k]);
    if (from != dests[k] && head != heads_.end() && head->second) {
      if (dests[k] == config_.edge_id) {
        anchor_id = -2;  // the edge has every lineage
        anchor_step = static_cast<int64_t>(head->second->step);
        local_->ProvideLineage(child_ids[k], head->second);
      } else {
        nodes_on(dests[k]);
        auto& set = has[dests[k]];
        for (const TrajectoryNode* n = head->second.get(); n != nullptr; n = n->parent.get()) {
          auto f = set.find(n);
          if (f == set.end()) continue;
          anchor_id = static_cast<int32_t>(f->second);
          anchor_step = static_cast<int64_t>(n->step);
          break;
        }
        // Later children for the same worker can anchor on this one's lineage (a
        // sibling sends no nodes at all; a cousin those after the common ancestor).
        for (const TrajectoryNode* n = head->second.get();
             n != nullptr && set.emplace(n, child_ids[k]).second; n = n->parent.get()) {
        }
      }
    }
    plan.anchor_ids.push_back(anchor_id);
    plan.anchor_steps.push_back(anchor_step);
  }
  plan_children_ = child_ids;
  plan_dests_ = dests;
  plan_parent_holders_.clear();
  for (uint64_t p : parent_ids) plan_parent_holders_.push_back(holder_.at(p));
  for (const auto& w : OrderedAlive()) {
    fogslam::resampling_plan_t copy = plan;
    lcm_->PublishReliable(For(kPlanPrefix, w), &copy, w,
                          LogGiveUp(config_.worker_id, For(kPlanPrefix, w)));
  }
  plan_step_ = step;
}

void Coordinator::CompleteStep() {
  const int n = static_cast<int>(slots_.size());
  // The replay charge's insert fraction, measured once for this log and config (one that
  // scores every fifth beam makes a step far cheaper than an insertion): an insertion
  // and a particle step timed the same way on the edge (scratch particles on its compute
  // quota; against its own steps' wall time per particle the ratio came out 0.11-0.25 on
  // fr079 where its replays took 0.44 of a step per insertion). Only ever raises
  // broker_replay_insert_fraction: a charge too low costs stalls, one too high only
  // moves forgone.
  if (insert_fraction_ <= 0.0 && step_ >= 5 && config_.broker_model == "per_step") {
    double insert_s = 0.0, step_s = 0.0;
    if (local_->MeasureInsertCost(step_, &insert_s, &step_s)) {
      insert_fraction_ = std::clamp(insert_s / step_s, config_.broker_replay_insert_fraction, 5.0);
      char buf[160];
      std::snprintf(buf, sizeof(buf),
                    "step %lld: replay insert fraction %.3f (measured %.3f: insert %.3f ms, "
                    "particle step %.3f ms)",
                    static_cast<long long>(step_), insert_fraction_, insert_s / step_s,
                    1000.0 * insert_s, 1000.0 * step_s);
      events_.push_back(buf);
    }
  }
  std::map<uint64_t, const fogslam::particle_result_t*> by_id;
  for (const auto& [w, r] : results_)
    for (const auto& pr : r.results) by_id[static_cast<uint64_t>(pr.particle_id)] = &pr;
  std::vector<double> lw(n);
  bool missing = false;
  std::shared_ptr<const fogslam_rbpf::TrajectoryNode> root;  // step 0: one node for all
  for (int i = 0; i < n; ++i) {
    auto it = by_id.find(slots_[i]);
    if (it == by_id.end()) continue;
    auto& head = heads_[slots_[i]];
    const fogslam_io::Pose2D q{it->second->x, it->second->y, it->second->theta};
    // Every particle starts at the same pose, so their first nodes are equal: sharing
    // one lets any worker anchor a lineage there.
    if (step_ == 0 && root && std::memcmp(&root->pose, &q, sizeof(q)) == 0) {
      head = root;
      continue;
    }
    auto node = std::make_shared<fogslam_rbpf::TrajectoryNode>(head, static_cast<uint64_t>(step_),
                                                               current_scan_.ipc_timestamp, q);
    node->particle_id = slots_[i];  // lets a receiver recompute the step (migration by replay)
    head = std::move(node);
    if (step_ == 0 && !root) root = head;
  }
  for (int i = 0; i < n; ++i) {
    auto it = by_id.find(slots_[i]);
    if (it == by_id.end()) {
      lw[i] = -std::numeric_limits<double>::infinity();
      missing = true;
    } else {
      lw[i] = it->second->log_weight;
    }
  }
  if (std::all_of(lw.begin(), lw.end(), [](double v) { return std::isinf(v); })) {
    // Every particle was on tiers that are gone. The edge has every lineage and every
    // scan: it rebuilds the best particle of the last completed step and refills every
    // slot with it, on itself, stepping this scan again.
    fogslam_rbpf::Particle best;
    auto head = heads_.find(best_id_);
    if (step_ == 0 || head == heads_.end() || !local_->RebuildLineage(head->second, &best)) {
      std::fprintf(stderr,
                   "edge: every particle was on lost tiers at step %lld and the edge cannot "
                   "rebuild one; nothing to resample from\n",
                   static_cast<long long>(step_));
      exit_code_ = 1;
      done_ = true;
      return;
    }
    std::vector<uint64_t> ids;
    std::map<uint64_t, std::shared_ptr<const fogslam_rbpf::TrajectoryNode>> heads;
    holder_.clear();
    for (int i = 0; i < n; ++i) {
      ids.push_back(next_id_ + i);
      heads[ids.back()] = head->second;
      holder_[ids.back()] = config_.edge_id;
    }
    next_id_ += n;
    slots_ = ids;
    heads_.swap(heads);
    split_.clear();
    split_[config_.edge_id] = n;
    redecide_ = true;
    redecide_reason_ = "tier_lost";
    events_.push_back("step " + std::to_string(step_) + ": every particle lost; " +
                      std::to_string(n) + " slots refilled on the edge from its copy of " +
                      "the best lineage");
    std::fprintf(stderr, "edge: every particle lost at step %lld; refilled from the edge's copy\n",
                 static_cast<long long>(step_));
    local_->Restore(ids, best, step_, plan_step_);
    results_.clear();
    fogslam::scan_t copy = current_scan_;
    lcm_->PublishReliable(For(kWorkPrefix, config_.edge_id), &copy, config_.edge_id,
                          LogGiveUp(config_.worker_id, For(kWorkPrefix, config_.edge_id)));
    forward_s_ = Now();
    return;  // still gathering step_, now from the edge
  }
  fogslam_rbpf::ResampleDecision d;
  if (step_ == 0 && !missing) {
    d.neff = n;
  } else {
    d = fogslam_rbpf::DecideResampling(lw, options_, static_cast<uint64_t>(config_.seed),
                                       static_cast<uint64_t>(step_), missing);
  }
  last_neff_ = d.neff;
  const int best = d.best;
  const auto* bp = by_id.at(slots_[best]);
  const double block_s = Now() - forward_s_;
  if (block_s > config_.deadline_s) ++deadline_misses_;

  fogslam::location_update_t up{};
  up.step = step_;
  up.ipc_timestamp = current_scan_.ipc_timestamp;
  up.x = bp->x;
  up.y = bp->y;
  up.theta = bp->theta;
  up.neff = d.neff;
  // Covariance of the particle set (normalised weights) about its weighted mean; the
  // heading's spread is taken on the circle.
  {
    const double lw_max = *std::max_element(lw.begin(), lw.end());
    std::vector<double> w(n, 0.0);
    double total = 0.0;
    for (int i = 0; i < n; ++i)
      if (std::isfinite(lw[i])) total += (w[i] = std::exp(lw[i] - lw_max));
    double mx = 0.0, my = 0.0, ms = 0.0, mc = 0.0;
    for (int i = 0; i < n; ++i) {
      if (w[i] == 0.0) continue;
      const auto* p = by_id.at(slots_[i]);
      w[i] /= total;
      mx += w[i] * p->x;
      my += w[i] * p->y;
      ms += w[i] * std::sin(p->theta);
      mc += w[i] * std::cos(p->theta);
    }
    const double mt = std::atan2(ms, mc);
    for (int i = 0; i < n; ++i) {
      if (w[i] == 0.0) continue;
      const auto* p = by_id.at(slots_[i]);
      const double dv[3] = {p->x - mx, p->y - my, std::remainder(p->theta - mt, 2.0 * M_PI)};
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) up.covariance[r * 3 + k] += w[i] * dv[r] * dv[k];
    }
  }
  // map -> odom = best pose composed with the inverse odometry pose.
  {
    const double c = std::cos(bp->theta - current_scan_.odom_theta);
    const double s = std::sin(bp->theta - current_scan_.odom_theta);
    up.map_to_odom[0] = bp->x - (c * current_scan_.odom_x - s * current_scan_.odom_y);
    up.map_to_odom[1] = bp->y - (s * current_scan_.odom_x + c * current_scan_.odom_y);
    up.map_to_odom[2] = std::remainder(bp->theta - current_scan_.odom_theta, 2.0 * M_PI);
  }
  for (const auto& [id, w] : workers_)
    if (w.role == "robot" && w.alive) {
      fogslam::location_update_t copy = up;
      lcm_->PublishReliable(kPoseChannel, &copy, id, LogGiveUp(config_.worker_id, kPoseChannel));
    }
  if (on_update) on_update(up);

  // steps.jsonl
  fogslam_io::JsonObject line, compute, particles, bytes;
  for (const auto& [w, r] : results_) {
    compute.Add(w, r.compute_s);
    particles.Add(w, static_cast<int64_t>(r.num_results));
  }
  std::map<std::string, int64_t> link_bytes;
  for (const auto& [id, w] : workers_) {
    if (id == config_.edge_id) continue;
    const std::string link = w.role == "robot" ? "robot-edge" : "edge-" + id;
    int64_t b = w.bytes_sent;
    for (const auto& [ch, sent] : lcm_->bytes_sent()) {
      const std::string suffix = "_" + id;
      if ((ch.size() > suffix.size() &&
           ch.compare(ch.size() - suffix.size(), suffix.size(), suffix) == 0) ||
          (w.role == "robot" && ch == kPoseChannel))
        b += sent;
    }
    link_bytes[link] = b;
    bytes.Add(link, b - last_link_bytes_[link]);
  }
  last_link_bytes_ = link_bytes;
  line.Add("step", step_)
      .Add("ipc_timestamp", current_scan_.ipc_timestamp)
      .Add("neff", d.neff)
      .Add("resampled", d.resample)
      .Add("parallel_block_s", block_s)
      .Add("compute_s", compute)
      .Add("particles", particles)
      .Add("bytes", bytes)
      .Add("lost_particles", static_cast<int64_t>(std::count(
                                 lw.begin(), lw.end(), -std::numeric_limits<double>::infinity())));
  // The broker's measurements of this step: each tier's link time (result arrival - scan
  // forwarded - compute); drift since the last decision re-decides below.
  const std::string drifted = MeasureStep();
  {
    fogslam_io::JsonObject link;
    for (const auto& [w, t] : link_s_) link.Add(w, t);
    line.Add("link_s", link);
  }

  if (d.resample) {
    ++resamplings_;
    std::string reason = missing ? "tier_lost" : "resampling";
    if (redecide_) reason = redecide_reason_;
    redecide_ = false;
    // Migration-aware after an ordinary resampling; after a tier was lost or came back
    // the split is solved afresh (the moves are needed either way).
    std::map<std::string, int64_t> natural;
    std::map<int, Mover> families;  // by parent slot
    for (int k = 0; k < n; ++k) {
      const std::string& h = holder_.at(slots_[d.parents[k]]);
      if (!workers_[h].alive) continue;
      ++natural[h];
      Mover& m = families[d.parents[k]];
      auto head = heads_.find(slots_[d.parents[k]]);
      m.head = head == heads_.end() ? nullptr : head->second.get();
      m.holder = h;
      ++m.count;
    }
    std::vector<Mover> movers;
    for (const auto& [slot, m] : families) movers.push_back(m);
    split_ = Decide(reason, reason == "resampling" ? &natural : nullptr, &movers);
    drift_near_ = 0;
    std::string text;
    for (const auto& [w, c] : split_)
      text += (text.empty() ? "" : " ") + w + "=" + std::to_string(c);
    line.Add("decision", text);
    const std::vector<std::string> dests = Place(d.parents, split_);
    NotePlannedReplay(d.parents, dests);
    int64_t moved = 0;  // children placed away from their parent's tier
    for (int k = 0; k < n; ++k) moved += dests[k] != holder_.at(slots_[d.parents[k]]) ? 1 : 0;
    line.Add("children_moved", moved);
    {
      fogslam_io::JsonObject at_parents;  // the children per tier if none moved
      for (const auto& [w, c] : natural) at_parents.Add(w, c);
      line.Add("children_at_parents", at_parents);
    }
    std::vector<uint64_t> children(n), parent_ids(n);
    for (int k = 0; k < n; ++k) {
      children[k] = next_id_ + k;
      parent_ids[k] = slots_[d.parents[k]];
    }
    SendPlan(step_, children, parent_ids, dests);
    next_id_ += n;
    std::map<uint64_t, std::shared_ptr<const fogslam_rbpf::TrajectoryNode>> heads;
    for (int k = 0; k < n; ++k) heads[children[k]] = heads_[parent_ids[k]];
    heads_.swap(heads);
    slots_ = children;
    holder_.clear();
    for (int k = 0; k < n; ++k) holder_[children[k]] = dests[k];
  } else if (!drifted.empty() && config_.policy == "ilp" && !finishing_ && step_ != end_step_) {
    // An estimate drifted (e.g. a slower link): re-decide, migration-aware from where the
    // particles are; they move as themselves (same ids, weights kept). Only the dynamic
    // policy: a static one's split does not depend on the estimates.
    ++drift_decisions_;
    std::map<std::string, int64_t> natural;
    std::vector<Mover> movers;
    for (const auto& [id, h] : holder_) {
      if (!workers_[h].alive) continue;
      ++natural[h];
      auto head = heads_.find(id);
      movers.push_back({head == heads_.end() ? nullptr : head->second.get(), h, 1});
    }
    std::map<std::string, int64_t> next = Decide("drift: " + drifted, &natural, &movers);
    std::map<std::string, int64_t> now;
    for (const auto& [w, c] : split_)
      if (c > 0) now[w] = c;
    std::map<std::string, int64_t> want;
    for (const auto& [w, c] : next)
      if (c > 0) want[w] = c;
    // Per-step estimates jitter: move only for a gain, after the moves' (amortised) cost,
    // of at least broker_drift_min_gain of the present split's modelled makespan.
    const double gain = decided_from_s_ - (decided_makespan_s_ + decided_migration_s_);
    // Nor on a tier measured on only a few steps: early per-step samples of one tier
    // differ from its later ones by more than the gain threshold.
    const std::string unmeasured = UnmeasuredHolders();
    bool repeated = false;
    if (want == now) {
      drift_near_ = 0;  // nothing to move: no run of near-gains
    } else if (!unmeasured.empty()) {
      ++drift_kept_;
      drift_near_ = 0;
      char buf[200];
      std::snprintf(buf, sizeof(buf), "step %lld: split kept (steps measured: %s, below %d)",
                    static_cast<long long>(step_), unmeasured.c_str(),
                    config_.broker_drift_min_samples);
      events_.push_back(buf);
      want = now;
      next = split_;
    } else if (decided_from_s_ > 0.0 &&
               (gain < config_.broker_drift_min_gain * decided_from_s_ ||
                gain < config_.broker_drift_min_gain_s)) {
      // A gain of at least half the threshold found again and again is not jitter: the
      // split is off (e.g. priors measured with one tier holding every particle). After
      // broker_drift_repeat such re-decisions in a row the particles move. Neither below
      // broker_drift_min_gain_s: the model is not that exact on a step of a few ms.
      if (gain >= config_.broker_drift_repeat_gain * decided_from_s_ &&
          gain >= config_.broker_drift_min_gain_s)
        ++drift_near_;
      else
        drift_near_ = 0;
      repeated = config_.broker_drift_repeat > 0 && drift_near_ >= config_.broker_drift_repeat;
      if (repeated) {
        ++drift_repeat_moves_;
      } else {
        ++drift_kept_;
        char buf[200];
        std::snprintf(buf, sizeof(buf),
                      "step %lld: split kept (modelled gain %.2f ms of %.1f ms, below %.0f %% "
                      "or %.1f ms; %d in a row at %.0f %% or more)",
                      static_cast<long long>(step_), 1000.0 * gain, 1000.0 * decided_from_s_,
                      100.0 * config_.broker_drift_min_gain,
                      1000.0 * config_.broker_drift_min_gain_s, drift_near_,
                      100.0 * config_.broker_drift_repeat_gain);
        events_.push_back(buf);
        want = now;
        next = split_;
      }
    }
    if (want != now) {
      ++drift_moves_;
      drift_near_ = 0;
      char buf[200];
      std::snprintf(buf, sizeof(buf),
                    "step %lld: particles moved (modelled gain %.2f ms of %.1f ms%s)",
                    static_cast<long long>(step_), 1000.0 * gain, 1000.0 * decided_from_s_,
                    repeated ? ", on that many re-decisions in a row" : "");
      events_.push_back(buf);
      std::vector<int> identity(n);
      for (int k = 0; k < n; ++k) identity[k] = k;
      const std::vector<std::string> dests = Place(identity, next);
      NotePlannedReplay(identity, dests);
      SendPlan(step_, slots_, slots_, dests);
      for (int k = 0; k < n; ++k) holder_[slots_[k]] = dests[k];
      split_ = next;
      std::string text;
      for (const auto& [w, c] : split_)
        text += (text.empty() ? "" : " ") + w + "=" + std::to_string(c);
      line.Add("decision", text);
    }
  }
  best_id_ = slots_[d.best_after];
  steps_ << line.str() << "\n";
  steps_.flush();
  gathering_ = false;
  if (step_ == end_step_) Finish();
}

std::shared_ptr<const fogslam_rbpf::TrajectoryNode> Coordinator::BestHead() const {
  auto it = heads_.find(best_id_);
  return it == heads_.end() ? nullptr : it->second;
}

void Coordinator::Finish() {
  if (finishing_) return;
  finishing_ = true;
  finish_s_ = Now();
  final_id_ = best_id_;
  SendPlan(end_step_ + 1, {final_id_}, {final_id_}, {config_.edge_id});
}

void Coordinator::WriteOutputs() {
  const fogslam_rbpf::Particle* best = local_->Find(final_id_);
  fogslam_rbpf::WriteParticleOutputs(*best, config_.out_dir);
  const double wall_s = Now() - start_s_;
  const int64_t processed = end_step_ + 1;
  int64_t migrations = 0, migrated = 0, full = 0, rebuilt = 0, fallbacks = 0;
  for (const auto& [id, w] : workers_) {
    const bool self = id == config_.edge_id;
    migrations += self ? local_->migrations_sent() : w.migrations_sent;
    migrated += self ? local_->migrated_bytes() : w.migrated_bytes;
    full += self ? local_->full_map_bytes() : w.full_map_bytes;
    rebuilt += self ? local_->rebuilt() : w.rebuilt;
    fallbacks += self ? local_->fallbacks() : w.fallbacks;
  }
  fogslam_io::JsonObject stats;
  stats.Add("wall_s", wall_s)
      .Add("processed_scans", processed)
      .Add("ms_per_scan", processed > 0 ? 1000.0 * wall_s / processed : 0.0)
      .Add("resamplings", resamplings_)
      .Add("final_neff", last_neff_)
      .Add("particles", config_.particles)
      .Add("seed", config_.seed)
      .Add("config",
           config_.filter_config.empty() ? std::string("(defaults)") : config_.filter_config);
  fogslam_io::WriteFileAtomically(config_.out_dir + "/stats.json", stats.str() + "\n");
  fogslam_io::JsonObject summary, split, replay_scales;
  for (const auto& [w, n] : split_) split.Add(w, n);
  // The per-tier factor learnt from measured replay stalls (1 until a stall is measured).
  for (const auto& [w, v] : replay_scale_) replay_scales.Add(w, v);
  std::string events;
  for (const auto& e : events_) events += (events.empty() ? "" : "; ") + e;
  summary.Add("policy", config_.policy)
      .Add("particles", config_.particles)
      .Add("seed", config_.seed)
      .Add("processed_scans", processed)
      .Add("resamplings", resamplings_)
      .Add("decisions", decisions_)
      .Add("final_split", split)
      .Add("migrations", migrations)
      .Add("migrated_bytes", migrated)
      .Add("full_map_bytes_equivalent", full)
      .Add("full_map_to_migrated_ratio", migrated > 0 ? static_cast<double>(full) / migrated : 0.0)
      .Add("migrations_rebuilt", rebuilt)
      .Add("migrations_fallback", fallbacks)
      .Add("history_scans_resent", history_sent_)
      .Add("history_bytes_resent", history_bytes_)
      .Add("history_scans_unavailable", history_unavailable_)
      .Add("deadline_s", config_.deadline_s)
      .Add("deadline_misses", deadline_misses_)
      .Add("broker_model", config_.broker_model)
      .Add("broker_deadline_s", config_.broker_deadline_s)
      .Add("drift_decisions", drift_decisions_)
      .Add("drift_splits_kept", drift_kept_)
      .Add("drift_repeat_moves", drift_repeat_moves_)
      .Add("run_steps_announced", run_steps_)
      .Add("end_capped_decisions", end_capped_)
      .Add("resamplings_held", resampling_held_)
      .Add("one_tier_kept", one_tier_kept_)
      .Add("replay_insert_fraction",
           insert_fraction_ > 0.0 ? insert_fraction_ : config_.broker_replay_insert_fraction)
      .Add("replay_scales", replay_scales)
      .Add("infeasible_decisions", infeasible_decisions_)
      .Add("tiers_lost", tiers_lost_)
      .Add("retransmissions", lcm_->retransmissions())
      .Add("in_process_messages", lcm_->local_deliveries())
      .Add("relayed_copies_dropped", lcm_->relayed_copies_dropped())
      .Add("edge_cloud_publish_failures", lcm_->far_publish_failures())
      .Add("rejected_messages", lcm_->rejected().Total())
      .Add("rejected_bad_hmac", lcm_->rejected().bad_hmac)
      .Add("rejected_undecodable", lcm_->rejected().undecodable)
      .Add("duplicates_dropped", lcm_->rejected().replayed)
      .Add("final_neff", last_neff_)
      .Add("wall_s", wall_s)
      .Add("events", events);
  fogslam_io::WriteFileAtomically(config_.out_dir + "/summary.json", summary.str() + "\n");
}

void Coordinator::Poll() {
  if (done_) return;
  const double now = Now();
  // Losses and returns, in the order they happened.
  std::vector<std::pair<std::string, bool>> liveness;  // (worker, lost)
  if (watcher_) {
    for (const auto& e : watcher_->TakeEvents()) {
      if (!e.lost) workers_[e.worker].role = e.role;
      liveness.emplace_back(e.worker, e.lost);
    }
  } else {
    for (const auto& w : liveness_.NewlyLost(now)) liveness.emplace_back(w, true);
  }
  for (const auto& [w, lost] : liveness) {
    if (!lost) {
      const std::string& role = workers_[w].role;
      if (role == "robot" || role == "edge" || role == "cloud") Returned(w);
      continue;
    }
    // The edge hears its own heartbeats late only while this thread is busy (writing
    // the outputs, stepping); it is never lost to itself.
    if (w == config_.edge_id) {
      if (watcher_)
        watcher_->Heard(w);
      else
        liveness_.Heard(w, now);
      continue;
    }
    // Once the outputs are written, workers leave on the shutdown message.
    if (wrote_) continue;
    WorkerState& ws = workers_[w];
    if (!ws.alive) continue;
    ws.alive = false;
    ++tiers_lost_;
    events_.push_back("step " + std::to_string(step_) + ": " + w + " lost");
    std::fprintf(stderr, "edge: %s lost (silent > %.2f s) at step %lld\n", w.c_str(),
                 config_.loss_timeout_s, static_cast<long long>(step_));
    if (ws.role == "robot") {
      std::fprintf(stderr, "edge: the robot is lost; giving up\n");
      exit_code_ = 1;
      done_ = true;
      return;
    }
    split_.erase(w);
    results_.erase(w);  // its particles count as lost in this step too
    redecide_ = true;
    redecide_reason_ = "tier_lost";
    // Receivers of particles the lost worker was still to send stop waiting for them.
    std::map<std::string, fogslam::control_t> abandon;
    for (size_t k = 0; k < plan_children_.size(); ++k) {
      if (plan_parent_holders_[k] == w && plan_dests_[k] != w)
        abandon[plan_dests_[k]].particle_ids.push_back(static_cast<int32_t>(plan_children_[k]));
    }
    for (auto& [dest, c] : abandon) {
      c.command = "abandon";
      c.step = plan_step_;
      c.num_ids = static_cast<int32_t>(c.particle_ids.size());
      lcm_->PublishReliable(For(kControlPrefix, dest), &c, dest,
                            LogGiveUp(config_.worker_id, For(kControlPrefix, dest)));
    }
    if (finishing_ && holder_.count(final_id_) && holder_[final_id_] == w) {
      std::fprintf(stderr, "edge: the best particle's holder was lost while finishing\n");
      exit_code_ = 1;
      done_ = true;
      return;
    }
  }
  SendHistory(now);
  if (!started_) {
    bool robot = false, edge = false, all = true;
    for (const auto& id : config_.workers) {
      auto it = workers_.find(id);
      const bool alive = it != workers_.end() && it->second.alive;
      all = all && alive;
    }
    for (const auto& [id, w] : workers_) {
      robot = robot || (w.alive && w.role == "robot");
      edge = edge || (w.alive && id == config_.edge_id);
    }
    if (robot && edge && (all || now - start_s_ > config_.join_wait_s)) {
      for (const auto& id : config_.workers)
        if (!workers_.count(id) || !workers_[id].alive)
          events_.push_back("start: " + id + " unreachable (model without it)");
      Start();
    } else {
      return;
    }
  }
  if (gathering_) {
    bool complete = true;
    for (const auto& [w, n] : split_) {
      if (n > 0 && workers_[w].alive && !results_.count(w)) complete = false;
    }
    if (complete) CompleteStep();
    if (done_) return;
  }
  if (!gathering_ && !finishing_ && end_step_ >= 0 && step_ == end_step_) Finish();
  ForwardNext();
  if (finishing_ && !wrote_) {
    if (local_->ready() && local_->Find(final_id_) != nullptr) {
      WriteOutputs();
      wrote_ = true;
      watcher_.reset();  // workers leave now; no more losses to declare
      for (const auto& w : OrderedAlive()) {
        fogslam::control_t c{};
        c.command = "shutdown";
        c.step = end_step_;
        lcm_->PublishReliable(For(kControlPrefix, w), &c, w,
                              LogGiveUp(config_.worker_id, For(kControlPrefix, w)));
      }
      finish_s_ = now;
    }
  }
  if (wrote_ && (lcm_->pending_reliable() == 0 || now - finish_s_ > 3.0)) done_ = true;
}

}  // namespace fogslam_tiers
