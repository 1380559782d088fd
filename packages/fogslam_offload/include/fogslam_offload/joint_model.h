#ifndef FOGSLAM_OFFLOAD_JOINT_MODEL_H_
#define FOGSLAM_OFFLOAD_JOINT_MODEL_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {

// The joint decision of several robots sharing the edge and the clouds (DESIGN.md
// section 5.2, docs/offload.md "Several robots").
//
// Robot r places its particles on its own robot tier or on any shared tier (the edge, the
// clouds); x[r][0] is its own tier, x[r][1 + j] shared tier j. A shared tier's compute is
// shared: its finish time in a step is fixed_s + time_s * L_j, L_j = sum_r x[r][1 + j]
// (its particles of every robot), charged when L_j > 0. A robot tier's finish is
// fixed_s + time_s * x[r][0] when x[r][0] > 0. Robot r's makespan is the latest finish
// among the tiers that hold its particles (0 when it has none).
//
// minimise  sum_r (own.cost * x[r][0] + sum_j shared_cost[j] * x[r][1 + j])
//           + rho * max_r makespan_r                  (kWorstRobot)
//           + rho * sum_r weight_r * makespan_r       (kWeightedSum, instead)
// s.t.      sum_k x[r][k] = N_r, N_r in [X_min,r, X_r], x integer >= 0,
//           each budget of robot r's own tier holds for x[r][0],
//           makespan_r <= deadline_r for every robot (so a shared tier holding a robot's
//           particles finishes within that robot's deadline),
//           x[r][k] = 0 on an unavailable tier.
// The counts: N = X when X fits; otherwise the largest feasible total sum_r N_r with every
// N_r in [X_min,r, X_r], the objective deciding among the count vectors of that total.
// Times are evaluated in double as fixed_s + double(n) * time_s, as in the single-robot
// model. The single-robot model's serial terms (Tier::serial_s) are not part of the joint
// model: they must be 0.
enum class JointObjective { kWorstRobot, kWeightedSum };
const char* JointObjectiveName(JointObjective objective);  // "worst_robot", "weighted_sum"

struct JointRobot {
  std::string name;
  int64_t particles = 0;                 // X_r
  std::optional<int64_t> min_particles;  // X_min,r, or none (no degradation of this robot)
  double deadline_s = 0.0;               // Tres_r
  double weight = 1.0;                   // w_r of kWeightedSum, > 0
  Tier own;                              // its robot: time, fixed, cost (Er), budgets
  std::vector<double> shared_cost;       // W of one of its particles on shared tier j
};

struct JointModel {
  double rho = 0.0;
  JointObjective objective = JointObjective::kWorstRobot;
  std::vector<Tier> shared;  // the edge, then the clouds; their `cost` is unused
  std::vector<JointRobot> robots;

  // "" when valid, else one message naming the robot or tier and the bad field: counts in
  // range, times, costs, budgets finite and >= 0, weights > 0, one shared_cost per shared
  // tier, serial terms 0.
  std::string Validate() const;
};

// A split: x[r][0] on robot r, x[r][1 + j] on shared tier j.
using JointSplit = std::vector<std::vector<int64_t>>;

// The terms of a split, straight from the definition above (no feasibility check).
double JointSplitCost(const JointModel& model, const JointSplit& x);
std::vector<double> JointMakespans(const JointModel& model, const JointSplit& x);
double JointTimeTerm(const JointModel& model, const std::vector<double>& makespans);
// Whether x meets every constraint for the counts it places (each robot's count within
// [X_min,r, X_r], budgets, deadlines, availability); `why` (if given) names the first
// violated one.
bool JointSplitFeasible(const JointModel& model, const JointSplit& x, std::string* why = nullptr);

struct JointSolveResult {
  SolveStatus status = SolveStatus::kInfeasible;
  JointSplit x;                    // empty when infeasible
  std::vector<int64_t> particles;  // N_r per robot (empty when infeasible)
  bool degraded = false;           // some N_r < X_r
  double objective = 0.0;          // cost + rho * time term
  double cost = 0.0;
  std::vector<double> makespans_s;  // per robot
  double worst_makespan_s = 0.0;
  int64_t nodes = 0;     // branch-and-bound nodes examined
  int64_t flows = 0;     // transportation problems solved
  double solve_us = 0.0;
};

// Solves the joint model exactly with the project's branch-and-bound over the makespan
// lattice (docs/offload.md "Several robots" states the bound and why it is valid).
// Deterministic. Throws std::invalid_argument when the model or the options are invalid.
JointSolveResult SolveJoint(const JointModel& model, const SolveOptions& options = {});

// Every robot deciding alone: robot r's single-robot model over its own tier and the
// shared tiers (each shared tier's time as if it held robot r's particles only).
Model RobotAloneModel(const JointModel& model, int r);

// {"status":…, "x":[[…],…], "particles":[…], "objective":…, "worst_makespan_s":…,
//  "nodes":…, "solve_us":…}; x, objective and worst_makespan_s are null when infeasible.
std::string JointSolveResultToJson(const JointSolveResult& result);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_JOINT_MODEL_H_
