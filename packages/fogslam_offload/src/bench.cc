#include "fogslam_offload/bench.h"

#include <sys/utsname.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <random>
#include <stdexcept>
#include <thread>

#include "fogslam_offload/solver.h"

namespace fogslam_offload {

std::string BenchOptions::Validate() const {
  if (tiers.empty()) return "tiers must not be empty";
  for (int k : tiers) {
    if (k < 1 || k > 64) return "tiers must be in [1, 64], got " + std::to_string(k);
  }
  if (particles.empty()) return "particles must not be empty";
  for (int64_t x : particles) {
    if (x < 0 || x > 1000000000) return "particles must be in [0, 1e9], got " + std::to_string(x);
  }
  if (instances < 1) return "instances must be >= 1, got " + std::to_string(instances);
  if (repeats < 1) return "repeats must be >= 1, got " + std::to_string(repeats);
  return "";
}

Model BenchInstance(int tiers, int64_t particles, uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&rng](double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng);
  };
  OffloadInputs in;
  in.particles = particles;
  in.rho = uniform(1.0, 100.0);
  // Per particle and scan: robot 2-10 ms, edge 2-5x faster, cloud 4-10x faster.
  in.robot.process_s = uniform(0.002, 0.010);
  in.robot.energy_per_particle_j = uniform(0.01, 0.05);
  in.robot.comm_energy_j = uniform(0.001, 0.005);
  in.robot.energy_factor = uniform(0.5, 1.5);
  // The robot's budget holds 10-60 % of the particles.
  const double robot_share = uniform(0.1, 0.6) * static_cast<double>(particles);
  in.robot.energy_budget_j =
      robot_share * std::max(in.robot.energy_factor, in.robot.energy_per_particle_j);
  const double ore = uniform(0.0001, 0.0005);  // 100 Mb/s link, a scan and odometry
  const double ler = uniform(0.00005, 0.0002);
  double inverse_time_sum = 1.0 / in.robot.process_s;
  for (int w = 1; w < tiers; ++w) {
    const bool cloud = (w % 2) == 0;  // K = 3: edge, cloud; then alternating
    WorkerInputs wi;
    wi.name = std::string(cloud ? "cloud" : "edge") + std::to_string(w / 2 + (cloud ? 0 : 1));
    if (tiers == 3) wi.name = cloud ? "cloud" : "edge";
    wi.kind = cloud ? TierKind::kCloud : TierKind::kEdge;
    wi.process_s = in.robot.process_s / uniform(cloud ? 4.0 : 2.0, cloud ? 10.0 : 5.0);
    const double oec = cloud ? uniform(0.0005, 0.003) : 0.0;  // 15 Mb/s WAN
    const double lce = cloud ? uniform(0.0002, 0.001) : 0.0;
    wi.send_s = ore + oec;
    wi.return_s = lce + ler;
    wi.cost = uniform(0.001, 0.02);
    wi.cost_weight = uniform(0.5, 2.0);
    in.workers.push_back(wi);
    inverse_time_sum += 1.0 / (wi.process_s + wi.send_s + wi.return_s);
  }
  // Twice the perfectly balanced makespan: always feasible, often binding.
  in.deadline_s = 2.0 * static_cast<double>(particles) / inverse_time_sum;
  return BuildModel(in);
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
  return v[i];
}

std::vector<BenchRow> RunBench(const BenchOptions& options) {
  const std::string err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  std::vector<BenchRow> rows;
  for (int k : options.tiers) {
    for (int64_t x : options.particles) {
      BenchRow row;
      row.tiers = k;
      row.particles = x;
      std::vector<double> times;
      std::vector<int64_t> nodes;
      for (int i = 0; i < options.instances; ++i) {
        const Model m =
            BenchInstance(k, x,
                          options.seed * 1000003 + static_cast<uint64_t>(i) * 7919 +
                              static_cast<uint64_t>(k) * 131 + static_cast<uint64_t>(x));
        for (int r = 0; r < options.repeats; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          const SolveResult res = Solve(m);
          const auto t1 = std::chrono::steady_clock::now();
          times.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
          nodes.push_back(res.nodes);
          row.max_nodes = std::max(row.max_nodes, res.nodes);
          row.optimal += res.status == SolveStatus::kOptimal;
          ++row.solves;
        }
      }
      row.median_us = Percentile(times, 0.5);
      row.p99_us = Percentile(times, 0.99);
      std::sort(nodes.begin(), nodes.end());
      row.nodes = nodes[nodes.size() / 2];
      rows.push_back(row);
    }
  }
  return rows;
}

std::string MachineDescription() {
  std::string machine = "unknown";
  struct utsname u;
  if (uname(&u) == 0) machine = u.machine;
  std::string model = "unknown CPU";
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line)) {
    if (line.rfind("model name", 0) == 0 || line.rfind("Model", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) {
        model = line.substr(colon + 1);
        model.erase(0, model.find_first_not_of(" \t"));
        break;
      }
    }
  }
  return machine + ", " + model + ", " + std::to_string(std::thread::hardware_concurrency()) +
         " cores";
}

}  // namespace fogslam_offload
