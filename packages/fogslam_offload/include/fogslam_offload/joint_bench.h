#ifndef FOGSLAM_OFFLOAD_JOINT_BENCH_H_
#define FOGSLAM_OFFLOAD_JOINT_BENCH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "fogslam_offload/joint_model.h"

namespace fogslam_offload {

struct JointBenchOptions {
  std::vector<int> robots = {1, 2, 4, 8};  // R values
  int tiers = 3;                          // K: tiers a robot may use (its own, the edge, K - 2 clouds)
  int64_t min_particles = 30;             // each robot's X_r is drawn from [min, max]
  int64_t max_particles = 120;
  JointObjective objective = JointObjective::kWorstRobot;
  int instances = 200;  // random instances per R
  int repeats = 5;      // timed solves per instance
  uint64_t seed = 1;

  std::string Validate() const;  // "" when valid
};

struct JointBenchRow {
  int robots = 0;
  int tiers = 0;
  double median_us = 0.0;  // joint solve, over all timed solves of the row
  double p99_us = 0.0;
  double alone_median_us = 0.0;  // the R single-robot solves of every robot deciding alone
  int64_t nodes = 0;             // median branch-and-bound nodes
  int64_t max_nodes = 0;
  int64_t flows = 0;  // median transportation problems solved
  int optimal = 0;
  int degraded = 0;  // instances where some robot's count degraded
  int solves = 0;
};

// A random joint instance: R robots like the single-robot bench's (2-10 ms per particle,
// energies and budgets of the same order), 30-120 particles each (options), one edge
// 1-2.5 ms per particle and K - 2 clouds 0.4-1.5 ms plus the 15 Mb/s transfers, per-step
// fixed times (robot 0.2-1 ms, edge 0.5-2 ms, cloud 2-6 ms), each robot's deadline 1.5-3x
// the balanced makespan of all robots together, X_min,r = X_r / 2.
JointModel JointBenchInstance(int robots, int tiers, int64_t min_particles,
                              int64_t max_particles, JointObjective objective, uint64_t seed);

std::vector<JointBenchRow> RunJointBench(const JointBenchOptions& options);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_JOINT_BENCH_H_
