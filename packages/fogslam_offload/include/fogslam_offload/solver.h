#ifndef FOGSLAM_OFFLOAD_SOLVER_H_
#define FOGSLAM_OFFLOAD_SOLVER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"

namespace fogslam_offload {

enum class SolveStatus {
  kOptimal,     // the split is optimal (within relative_tolerance) and feasible
  kInfeasible,  // no split of any allowed particle count meets the constraints
  kLimit,       // node_limit reached; the split is the best feasible one found
};
const char* SolveStatusName(SolveStatus status);  // "optimal", "infeasible", "limit"

struct SolveOptions {
  int64_t node_limit = 10000000;
  // A node is pruned when its bound is >= incumbent - relative_tolerance * |incumbent|.
  double relative_tolerance = 1e-12;

  std::string Validate() const;  // "" when valid
};

// Migration-aware re-decision (after resampling). Tiers form a star around a hub (the
// coordinator): a particle that joins tier k costs migrate_s[k] seconds (its transfer over
// tier k's link and, for a particle rebuilt by replay, the receiver's replay), one that
// leaves it migrate_out_s[k] (the same as migrate_s when empty); tiers work in parallel.
// The objective gains rho * max_k c_k(x_k - current[k]), c_k(d) = d * migrate_s[k] for
// d > 0 and -d * migrate_out_s[k] for d < 0. Particles on an unavailable tier are lost, not
// moved: their current count is taken as 0.
struct Migration {
  std::vector<int64_t> current;       // the split now, one per tier
  std::vector<double> migrate_s;      // per particle joining tier k; >= 0, finite
  std::vector<double> migrate_out_s;  // per particle leaving tier k; empty: migrate_s

  std::string Validate(const Model& model) const;  // "" when valid
};

struct SolveResult {
  SolveStatus status = SolveStatus::kInfeasible;
  int64_t particles = 0;     // particles placed: X, or the degraded N in [X_min, X]
  bool degraded = false;     // particles < X because X was infeasible
  std::vector<int64_t> x;    // one per tier; empty when infeasible
  double objective = 0.0;    // cost + rho * makespan (+ rho * migration)
  double cost = 0.0;         // sum_k W_k x_k
  double makespan_s = 0.0;   // max_k T_k x_k
  double migration_s = 0.0;  // max_k c_k(x_k - current_k) (see Migration), 0 without migration
  int64_t nodes = 0;         // branch-and-bound nodes examined
  double solve_us = 0.0;     // wall time of Solve
};

// Solves the model exactly (with fixed per-step terms: one search per subset of the tiers
// that can hold a particle, at most 2^K - 1 of them). When X particles cannot be placed and the
// model has min_particles, places the largest feasible N in [X_min, X] instead (degraded = true).
// Deterministic: the same model gives the same split. Among splits whose objectives tie
// (within the tolerance) the one with the smaller makespan is preferred, and at equal
// makespan tiers are filled cheapest first, the lower index first at equal cost.
// Throws std::invalid_argument when the model, the options or the migration are invalid.
SolveResult Solve(const Model& model, const SolveOptions& options = {},
                  const Migration* migration = nullptr);

// {"status":…, "x":[…], "particles":…, "objective":…, "makespan_s":…, "nodes":…,
//  "solve_us":…}; x, objective and makespan_s are null when infeasible.
std::string SolveResultToJson(const SolveResult& result);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_SOLVER_H_
