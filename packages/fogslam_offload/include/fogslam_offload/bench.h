#ifndef FOGSLAM_OFFLOAD_BENCH_H_
#define FOGSLAM_OFFLOAD_BENCH_H_

#include <cstdint>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"

namespace fogslam_offload {

struct BenchOptions {
  std::vector<int> tiers = {3, 8};                          // K values
  std::vector<int64_t> particles = {10, 120, 1000, 10000};  // X values
  int instances = 200;                                      // random instances per (K, X) cell
  int repeats = 5;                                          // timed solves per instance
  uint64_t seed = 1;

  std::string Validate() const;  // "" when valid
};

struct BenchRow {
  int tiers = 0;
  int64_t particles = 0;
  double median_us = 0.0;  // over all timed solves of the cell
  double p99_us = 0.0;
  int64_t nodes = 0;  // median nodes per solve
  int64_t max_nodes = 0;
  int optimal = 0;  // solves that returned kOptimal (all, for feasible instances)
  int solves = 0;
};

// A random instance in the range of the paper's setting (robot slower than edge slower
// than cloud per particle, costs and energies of the same order, a deadline that every
// instance can meet): K = 3 is robot, edge, cloud; larger K adds edge and cloud workers.
Model BenchInstance(int tiers, int64_t particles, uint64_t seed);

// The q-quantile of v (0 <= q <= 1; v not empty): the element at index min(n - 1, q n) of
// v sorted. The benches' medians and p99s.
double Percentile(std::vector<double> v, double q);

// Times Solve on options.instances instances per cell.
std::vector<BenchRow> RunBench(const BenchOptions& options);

// "x86_64, <CPU model>, N cores" from uname and /proc/cpuinfo.
std::string MachineDescription();

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_BENCH_H_
