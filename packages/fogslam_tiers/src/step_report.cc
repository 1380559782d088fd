#include "step_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "worker.h"

namespace fogslam_tiers {
namespace {

using fogslam_offload::Decision;
using fogslam_offload::Rule;

}  // namespace

std::string DecisionReason(const Decision& d) {
  std::string r = fogslam_offload::TriggerName(d.trigger);
  if (d.trigger != fogslam_offload::Trigger::kDrift) return r;
  std::string what;
  for (const auto& t : d.drifted) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "%s%s step %.1f ms at %lld", what.empty() ? "" : ", ",
                  t.id.c_str(), 1000.0 * t.step_s, static_cast<long long>(t.particles));
    what += buf;
  }
  return r + ": " + what;
}

std::string SplitText(const std::map<std::string, int64_t>& split) {
  std::string text;
  for (const auto& [id, n] : split)
    text += (text.empty() ? "" : " ") + id + "=" + std::to_string(n);
  return text;
}

std::string DecisionEvent(const Decision& d, const fogslam_offload::BrokerOptions& o) {
  // Each used tier's modelled step (F_k + x_k T_k), to set against steps.jsonl.
  std::string per_tier;
  for (const auto& s : d.split) {
    if (s.particles <= 0 || s.step_s <= 0.0) continue;  // all on the hub: not modelled
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%s%s %.1f", per_tier.empty() ? ": " : ", ", s.id.c_str(),
                  1000.0 * s.step_s);
    per_tier += buf;
  }
  char buf[320];
  std::snprintf(buf, sizeof(buf), " [model %.1f ms%s%s]", 1000.0 * d.makespan_s, per_tier.c_str(),
                d.Has(Rule::kDeadlineRelaxed) ? ", infeasible under the deadline" : "");
  std::string notes = buf;
  if (d.Has(Rule::kDegraded)) {
    std::snprintf(buf, sizeof(buf), "; %lld of %lld particles (no split of more meets %.1f ms)",
                  static_cast<long long>(d.particles), static_cast<long long>(d.run_particles),
                  1000.0 * o.deadline_s);
    notes += buf;
  }
  if (d.Has(Rule::kEnergyBudget) || d.Has(Rule::kEnergyOver)) {
    std::snprintf(buf, sizeof(buf), "; %s the robot's energy budget (%.3f of %.3f J)",
                  d.Has(Rule::kEnergyBudget) ? "within" : "least energy over", d.energy_j,
                  d.energy_budget_j);
    notes += buf;
  }
  const std::string used = d.policy + (d.Has(Rule::kFallback) ? "->ilp" : "");
  return "step " + std::to_string(d.step) + ": decision (" + DecisionReason(d) + ", " + used +
         "): " + SplitText(d.Split()) + notes;
}

std::string DriftEvent(const Decision& d, const fogslam_offload::BrokerOptions& o) {
  using fogslam_offload::DriftOutcome;
  char buf[240];
  const long long step = static_cast<long long>(d.step);
  switch (d.drift) {
    case DriftOutcome::kKeptSmallGain:
      std::snprintf(buf, sizeof(buf),
                    "step %lld: split kept (the move would not lower the robot's modelled "
                    "energy)",
                    step);
      return buf;
    case DriftOutcome::kMoved:
      std::snprintf(buf, sizeof(buf),
                    "step %lld: particles moved (modelled gain %.2f ms of %.1f ms)", step,
                    1000.0 * d.drift_gain_s, 1000.0 * d.from_makespan_s);
      return buf;
    default:
      return "";
  }
}

int64_t LinkMeter::SentTo(const std::map<std::string, int64_t>& sent, const std::string& id,
                          bool robot) {
  int64_t b = 0;
  const std::string suffix = "_" + id;
  for (const auto& [ch, n] : sent) {
    if ((ch.size() > suffix.size() &&
         ch.compare(ch.size() - suffix.size(), suffix.size(), suffix) == 0) ||
        (robot && ch == kPoseChannel))
      b += n;
  }
  return b;
}

fogslam_io::JsonObject LinkMeter::Step(const std::vector<Worker>& workers,
                                       const std::map<std::string, int64_t>& sent) {
  fogslam_io::JsonObject bytes;
  std::map<std::string, int64_t> now;
  for (const Worker& w : workers) {
    const std::string link = w.robot ? "robot-edge" : "edge-" + w.id;
    const int64_t b = w.reported_sent + SentTo(sent, w.id, w.robot);
    now[link] = b;
    bytes.Add(link, b - last_[link]);
  }
  last_ = now;
  return bytes;
}

std::string DecisionJson(const Decision& d) {
  using fogslam_io::JsonObject;
  JsonObject split, step_s, rules;
  for (const auto& t : d.split) {
    split.Add(t.id, t.particles);
    if (t.particles > 0) step_s.Add(t.id, t.step_s);
  }
  for (const Rule r : d.rules) {
    JsonObject numbers;
    switch (r) {
      case Rule::kEnergyBudget:
      case Rule::kEnergyOver:
        numbers.Add("energy_j", d.energy_j).Add("budget_j", d.energy_budget_j);
        break;
      case Rule::kDegraded:
        numbers.Add("particles", d.particles).Add("run_particles", d.run_particles);
        break;
      default:
        break;
    }
    rules.Add(fogslam_offload::RuleName(r), numbers);
  }
  JsonObject line;
  line.Add("step", d.step)
      .Add("trigger", fogslam_offload::TriggerName(d.trigger))
      .Add("status", fogslam_offload::DecisionStatusName(d.status))
      .Add("policy", d.policy)
      .Add("particles", d.particles)
      .Add("split", split)
      .Add("tier_step_s", step_s)
      .Add("objective", d.objective)
      .Add("cost", d.cost)
      .Add("makespan_s", d.makespan_s)
      .Add("migration_s", d.migration_s)
      .Add("from_makespan_s", d.from_makespan_s)
      .Add("rules", rules)
      .Add("drift", fogslam_offload::DriftOutcomeName(d.drift));
  if (d.drift != fogslam_offload::DriftOutcome::kNone) line.Add("drift_gain_s", d.drift_gain_s);
  return line.str();
}

fogslam::broker_decision_t DecisionMessage(const Decision& d) {
  fogslam::broker_decision_t m{};
  m.step = d.step;
  m.policy = d.policy + (d.Has(Rule::kFallback) ? "->ilp" : "");
  m.status = fogslam_offload::DecisionStatusName(d.status);
  m.reason = DecisionReason(d);
  for (const auto& [id, n] : d.Split()) {
    m.workers.push_back(id);
    m.particles.push_back(static_cast<int32_t>(n));
  }
  m.num_workers = static_cast<int32_t>(m.workers.size());
  m.objective = d.objective;
  m.makespan_s = d.makespan_s;
  m.nodes = d.nodes;
  m.solve_us = d.solve_us;
  return m;
}

void AddBrokerSummary(const fogslam_offload::Broker& broker, fogslam_io::JsonObject* summary) {
  const fogslam_offload::BrokerCounters& c = broker.counters();
  const fogslam_offload::BrokerOptions& o = broker.options();
  // The per-tier factor learnt from measured replay stalls (1 until a stall is measured).
  fogslam_io::JsonObject replay_scales;
  for (const auto& [w, v] : broker.replay_scales()) replay_scales.Add(w, v);
  summary->Add("resamplings", c.resamplings)
      .Add("decisions", c.decisions)
      .Add("broker_model", o.model)
      .Add("broker_deadline_s", o.deadline_s)
      .Add("drift_decisions", c.drift_decisions)
      .Add("drift_splits_kept", c.drift_kept)
      .Add("replay_insert_fraction", broker.insert_fraction())
      .Add("replay_scales", replay_scales)
      .Add("infeasible_decisions", c.infeasible)
      .Add("min_particles", static_cast<int64_t>(o.min_particles))
      .Add("degraded_decisions", c.degraded_decisions)
      .Add("robot_energy_j", c.robot_energy_j)
      .Add("price_usd", c.price_usd)
      .Add("robot_energy_budget_j", o.robot_energy_budget_j)
      .Add("robot_over_budget_steps", c.over_budget_steps)
      .Add("budget_decisions", c.budget_decisions);
}

void AddTransportSummary(const SecureLcm& lcm, fogslam_io::JsonObject* summary) {
  summary->Add("retransmissions", lcm.retransmissions())
      .Add("in_process_messages", lcm.local_deliveries())
      .Add("relayed_copies_dropped", lcm.relayed_copies_dropped())
      .Add("edge_cloud_publish_failures", lcm.far_publish_failures())
      .Add("rejected_messages", lcm.rejected().Total())
      .Add("rejected_bad_hmac", lcm.rejected().bad_hmac)
      .Add("rejected_undecodable", lcm.rejected().undecodable)
      .Add("duplicates_dropped", lcm.rejected().replayed);
}

fogslam::location_update_t LocationUpdate(
    const fogslam::scan_t& scan, const fogslam::particle_result_t& bp,
    const std::vector<double>& lw, const std::vector<const fogslam::particle_result_t*>& results,
    double neff) {
  fogslam::location_update_t up{};
  up.step = scan.step;
  up.ipc_timestamp = scan.ipc_timestamp;
  up.x = bp.x;
  up.y = bp.y;
  up.theta = bp.theta;
  up.neff = neff;
  const size_t n = lw.size();
  const double lw_max = *std::max_element(lw.begin(), lw.end());
  std::vector<double> w(n, 0.0);
  double total = 0.0;
  for (size_t i = 0; i < n; ++i)
    if (std::isfinite(lw[i])) total += (w[i] = std::exp(lw[i] - lw_max));
  double mx = 0.0, my = 0.0, ms = 0.0, mc = 0.0;
  for (size_t i = 0; i < n; ++i) {
    if (w[i] == 0.0) continue;
    const auto* p = results[i];
    w[i] /= total;
    mx += w[i] * p->x;
    my += w[i] * p->y;
    ms += w[i] * std::sin(p->theta);
    mc += w[i] * std::cos(p->theta);
  }
  const double mt = std::atan2(ms, mc);
  for (size_t i = 0; i < n; ++i) {
    if (w[i] == 0.0) continue;
    const auto* p = results[i];
    const double dv[3] = {p->x - mx, p->y - my, std::remainder(p->theta - mt, 2.0 * M_PI)};
    for (int r = 0; r < 3; ++r)
      for (int k = 0; k < 3; ++k) up.covariance[r * 3 + k] += w[i] * dv[r] * dv[k];
  }
  // map -> odom = best pose composed with the inverse odometry pose.
  const double c = std::cos(bp.theta - scan.odom_theta);
  const double s = std::sin(bp.theta - scan.odom_theta);
  up.map_to_odom[0] = bp.x - (c * scan.odom_x - s * scan.odom_y);
  up.map_to_odom[1] = bp.y - (s * scan.odom_x + c * scan.odom_y);
  up.map_to_odom[2] = std::remainder(bp.theta - scan.odom_theta, 2.0 * M_PI);
  return up;
}

}  // namespace fogslam_tiers
