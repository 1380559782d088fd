#include "fogslam_offload/joint_bench.h"

#include <algorithm>
#include <chrono>
#include <random>
#include <stdexcept>

#include "fogslam_offload/bench.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {

std::string JointBenchOptions::Validate() const {
  if (robots.empty()) return "robots must not be empty";
  for (int r : robots) {
    if (r < 1 || r > 64) return "robots must be in [1, 64], got " + std::to_string(r);
  }
  if (tiers < 2 || tiers > 16) return "tiers must be in [2, 16], got " + std::to_string(tiers);
  if (min_particles < 1 || max_particles < min_particles || max_particles > 100000) {
    return "particles range must satisfy 1 <= min <= max <= 100000, got [" +
           std::to_string(min_particles) + ", " + std::to_string(max_particles) + "]";
  }
  if (instances < 1) return "instances must be >= 1, got " + std::to_string(instances);
  if (repeats < 1) return "repeats must be >= 1, got " + std::to_string(repeats);
  return "";
}

JointModel JointBenchInstance(int robots, int tiers, int64_t min_particles,
                              int64_t max_particles, JointObjective objective, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  JointModel m;
  m.rho = uniform(1.0, 100.0);
  m.objective = objective;
  double rate = 0.0;  // particles per second of all tiers together
  double fixed_max = 0.0;
  std::vector<double> tier_cost;
  for (int j = 0; j + 1 < tiers; ++j) {
    const bool cloud = j > 0;
    Tier t;
    t.name = cloud ? "cloud" + std::to_string(j) : "edge";
    t.kind = cloud ? TierKind::kCloud : TierKind::kEdge;
    const double process = cloud ? uniform(0.0004, 0.0015) : uniform(0.001, 0.0025);
    const double transfer = cloud ? uniform(0.00001, 0.00005) : uniform(0.000002, 0.00001);
    t.time_s = process + transfer;
    t.fixed_s = cloud ? uniform(0.002, 0.006) : uniform(0.0005, 0.002);
    m.shared.push_back(t);
    tier_cost.push_back(uniform(0.001, 0.02) * uniform(0.5, 2.0));
    rate += 1.0 / t.time_s;
    fixed_max = std::max(fixed_max, t.fixed_s);
  }
  int64_t total = 0;
  for (int r = 0; r < robots; ++r) {
    JointRobot rb;
    rb.name = "robot" + std::to_string(r + 1);
    rb.particles = std::uniform_int_distribution<int64_t>(min_particles, max_particles)(rng);
    rb.min_particles = rb.particles / 2;
    rb.weight = uniform(0.5, 2.0);
    rb.own.name = rb.name;
    rb.own.kind = TierKind::kRobot;
    rb.own.time_s = uniform(0.002, 0.010);
    rb.own.fixed_s = uniform(0.0002, 0.001);
    rb.own.cost = uniform(0.01, 0.05);
    const double comm = uniform(0.001, 0.005);
    // The robot's budget holds 10-60 % of its particles.
    rb.own.budgets.push_back(
        {"x*Er <= Ethr", rb.own.cost, uniform(0.1, 0.6) * static_cast<double>(rb.particles) * rb.own.cost});
    for (double c : tier_cost) rb.shared_cost.push_back(comm + c);
    rate += 1.0 / rb.own.time_s;
    total += rb.particles;
    m.robots.push_back(rb);
  }
  const double balanced = static_cast<double>(total) / rate + fixed_max;
  for (JointRobot& rb : m.robots) rb.deadline_s = uniform(1.5, 3.0) * balanced;
  return m;
}

std::vector<JointBenchRow> RunJointBench(const JointBenchOptions& options) {
  const std::string err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  std::vector<JointBenchRow> rows;
  for (int r_count : options.robots) {
    JointBenchRow row;
    row.robots = r_count;
    row.tiers = options.tiers;
    std::vector<double> times, alone;
    std::vector<int64_t> nodes, flows;
    for (int i = 0; i < options.instances; ++i) {
      const JointModel m = JointBenchInstance(
          r_count, options.tiers, options.min_particles, options.max_particles, options.objective,
          options.seed * 1000003 + static_cast<uint64_t>(i) * 7919 +
              static_cast<uint64_t>(r_count) * 131);
      std::vector<Model> singles;
      for (int r = 0; r < r_count; ++r) singles.push_back(RobotAloneModel(m, r));
      for (int k = 0; k < options.repeats; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const JointSolveResult res = SolveJoint(m);
        const auto t1 = std::chrono::steady_clock::now();
        for (const Model& s : singles) Solve(s);
        const auto t2 = std::chrono::steady_clock::now();
        times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
        alone.push_back(std::chrono::duration<double, std::micro>(t2 - t1).count());
        nodes.push_back(res.nodes);
        flows.push_back(res.flows);
        row.max_nodes = std::max(row.max_nodes, res.nodes);
        row.optimal += res.status == SolveStatus::kOptimal;
        row.degraded += (k == 0 && res.degraded);
        ++row.solves;
      }
    }
    row.median_us = Percentile(times, 0.5);
    row.p99_us = Percentile(times, 0.99);
    row.alone_median_us = Percentile(alone, 0.5);
    std::sort(nodes.begin(), nodes.end());
    std::sort(flows.begin(), flows.end());
    row.nodes = nodes[nodes.size() / 2];
    row.flows = flows[flows.size() / 2];
    rows.push_back(row);
  }
  return rows;
}

}  // namespace fogslam_offload
