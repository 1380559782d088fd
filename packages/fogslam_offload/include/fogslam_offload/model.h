#ifndef FOGSLAM_OFFLOAD_MODEL_H_
#define FOGSLAM_OFFLOAD_MODEL_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace fogslam_offload {

// The paper's inputs (DESIGN.md section 5) for the three-tier case, one field per JSON
// instance key; the key is named in each comment. All times in seconds, energies in J.
struct PaperInputs {
  int64_t particles = 0;                 // X: particles to place
  std::optional<int64_t> min_particles;  // X_min: smallest acceptable count, or none
  double rho = 0.0;                      // rho: weight of time against cost
  double robot_process_s = 0.0;          // Pr
  double edge_process_s = 0.0;           // Pe
  double cloud_process_s = 0.0;          // Pc
  double robot_to_edge_s = 0.0;          // Ore: odometry+scan robot -> edge
  double edge_to_cloud_s = 0.0;          // Oec: odometry+scan edge -> cloud
  double edge_to_robot_s = 0.0;          // Ler: location update edge -> robot
  double cloud_to_edge_s = 0.0;          // Lce: location update cloud -> edge
  double robot_energy_j = 0.0;           // Er: robot energy per particle processed
  double comm_energy_j = 0.0;            // Eo: energy to send observations / receive
  double energy_factor = 0.0;            // omega: energy factor per robot particle
  double energy_budget_j = 0.0;          // Ethr: robot energy budget per period
  double edge_cost = 0.0;                // Ce
  double cloud_cost = 0.0;               // Cc
  double edge_cost_weight = 0.0;         // alpha
  double cloud_cost_weight = 0.0;        // beta
  double deadline_s = 0.0;               // Tres
  bool cloud_available = true;           // cloud_available
  // The extension of docs/offload.md ("Per-step terms"), not in the paper: each tier's
  // fixed time per step, charged once when it holds at least one particle (its scan
  // transfer, its result return and its step overhead together). Optional keys, 0 when
  // absent: all three 0 is the paper's model.
  double robot_step_s = 0.0;  // Fr
  double edge_step_s = 0.0;   // Fe
  double cloud_step_s = 0.0;  // Fc
  // Each tier's serial time per step when it holds particles in a split over two or more
  // tiers (the wait for the slowest of several tiers whose step times jitter): added to
  // the makespan, summed over the tiers used, instead of overlapping with the others. A
  // split on one tier is not charged it: its block is its own finish (docs/offload.md).
  double robot_serial_s = 0.0;  // Hr
  double edge_serial_s = 0.0;   // He
  double cloud_serial_s = 0.0;  // Hc
};

// The JSON instance keys every instance has, in the order the docs list them.
extern const char* const kPaperInputKeys[20];
// The optional keys (the per-step extension); an absent one is 0.
extern const char* const kPaperOptionalKeys[6];

// Parses one JSON instance object with exactly the keys in kPaperInputKeys plus any of
// kPaperOptionalKeys. Throws std::invalid_argument naming the key (missing, unknown, wrong
// type, negative, non-finite, not an integer, X_min > X) or the line/column of a syntax
// error.
PaperInputs ParsePaperInputs(const std::string& json_text);

// Writes the instance back as JSON with the same keys (ParsePaperInputs reads it back);
// the optional keys only where they are not 0.
std::string PaperInputsToJson(const PaperInputs& in);

enum class TierKind { kRobot, kEdge, kCloud };
const char* TierKindName(TierKind kind);

// The robot itself. Its time per particle is robot_process_s; its cost per particle is
// energy_price * energy_per_particle_j (energy_price 1 in the paper, whose objective adds
// joules to its cost units; the broker's is USD per J); its count x is limited by
// x*energy_factor, x*energy_per_particle_j and x*comm_energy_j <= energy_budget_j (the
// paper's three energy constraints).
struct RobotInputs {
  double process_s = 0.0;  // Pr
  // Per-step fixed terms, charged once per step when the robot holds particles (the
  // extension; 0 in the paper): the scan's transfer to it, its results' fixed part on the
  // way back, and its step overhead (waking up, preparing the scan, framing the reply).
  double step_send_s = 0.0;
  double step_return_s = 0.0;
  double step_overhead_s = 0.0;
  double step_serial_s = 0.0;          // serial per step, summed over the tiers used
  double energy_per_particle_j = 0.0;  // Er
  double comm_energy_j = 0.0;          // Eo
  double energy_factor = 0.0;          // omega
  double energy_budget_j = 0.0;        // Ethr
  // What one J of the robot's energy costs in the objective's units (the paper: 1). It
  // weighs Er and Eo in W; the energy constraints keep J.
  double energy_price = 1.0;
  bool available = true;
};

// One edge or cloud worker. Its time per particle is process_s + send_s + return_s (the
// paper's Te or Tc: send_s = Ore for the edge, Ore + Oec for the cloud; return_s = Ler or
// Lce + Ler), its cost per particle energy_price * comm_energy_j + cost_weight * cost (We or
// Wc). Its
// fixed time per step when it holds particles is step_send_s + step_return_s +
// step_overhead_s (the extension; all 0 in the paper).
struct WorkerInputs {
  std::string name;
  TierKind kind = TierKind::kEdge;
  double process_s = 0.0;        // Pe or Pc
  double send_s = 0.0;           // observation transfer per particle, all hops from the robot
  double return_s = 0.0;         // location update back per particle, all hops
  double step_send_s = 0.0;      // the scan's transfer to this tier, once per step
  double step_return_s = 0.0;    // the result message's fixed part back, once per step
  double step_overhead_s = 0.0;  // the tier's own fixed time per step
  double step_serial_s = 0.0;    // the coordinator's serial time for it per step (summed)
  double cost = 0.0;             // Ce or Cc
  double cost_weight = 0.0;      // alpha or beta
  bool available = true;
};

// The model generalised to a robot plus any number of workers (K = 1 + workers.size()).
struct OffloadInputs {
  int64_t particles = 0;
  std::optional<int64_t> min_particles;
  double rho = 0.0;
  double deadline_s = 0.0;  // Tres, applies to every tier's x*T
  RobotInputs robot;
  std::vector<WorkerInputs> workers;

  // "" when valid, otherwise one message naming the first bad field and its value.
  std::string Validate() const;
};

// K = 3: robot, edge ("edge"), cloud ("cloud") exactly as DESIGN.md section 5 derives.
OffloadInputs ToOffloadInputs(const PaperInputs& in);

// A per-particle budget on a tier: x * per_particle <= budget.
struct Budget {
  std::string what;  // e.g. "x1*omega <= Ethr"
  double per_particle = 0.0;
  double budget = 0.0;
};

// One tier as the solver sees it.
struct Tier {
  std::string name;
  TierKind kind = TierKind::kRobot;
  double time_s = 0.0;    // T_k: Pr, Te or Tc, per particle
  double fixed_s = 0.0;   // F_k: per step when x_k > 0, overlaps (the extension; 0 in the paper)
  double serial_s = 0.0;  // H_k: per step when x_k > 0 in a split over >= 2 tiers, added
  double cost = 0.0;      // W_k: Er, We or Wc
  bool available = true;
  std::vector<Budget> budgets;
};

// minimise sum_k cost_k x_k + rho * (max_{k: x_k > 0} (fixed_k + time_k x_k)
//                                    + [two or more x_k > 0] sum_{k: x_k > 0} serial_k)
// s.t. sum_k x_k = particles, x_k integer >= 0, each budget of tier k holds,
//      fixed_k + time_k * x_k <= deadline_s for every k with x_k > 0, x_k = 0 when tier
//      k is unavailable.
// Times are evaluated in double as fixed_k + double(x_k) * time_k, the same everywhere
// (with fixed_k = 0, the paper's model, that is exactly double(x_k) * time_k).
struct Model {
  int64_t particles = 0;
  std::optional<int64_t> min_particles;
  double rho = 0.0;
  double deadline_s = 0.0;
  std::vector<Tier> tiers;  // tiers[0] is the robot

  // "" when valid (what BuildModel makes always is), else one message naming the field:
  // counts in range, every time, cost, weight and budget finite and >= 0.
  std::string Validate() const;
};

// Derives Te, Tc, We, Wc and the budgets. Throws std::invalid_argument with
// inputs.Validate()'s message when the inputs are invalid.
Model BuildModel(const OffloadInputs& inputs);

// Largest n >= 0 with double(n) * per_particle <= limit, capped at `cap`
// (per_particle == 0 gives `cap`; limit < 0 gives 0).
int64_t LargestCount(double per_particle, double limit, int64_t cap);
// Largest n >= 0 with fixed + double(n) * per_particle <= limit, capped at `cap`; 0 when
// fixed > limit. With fixed == 0 the same as LargestCount.
int64_t LargestAffineCount(double fixed, double per_particle, double limit, int64_t cap);

// Most particles tier k may hold under its availability, budgets and the deadline,
// capped at the model's particle count.
int64_t TierCapacity(const Model& model, int k);

// Whether any tier has a fixed per-step time (the extension is in use).
bool HasFixedTerms(const Model& model);

// The objective terms of a split (no feasibility check). The makespan is
// max over tiers with x_k > 0 of fixed_k + x_k * time_k, plus serial_k of every such
// tier when there are two or more of them (0 for an empty split).
double SplitCost(const Model& model, const std::vector<int64_t>& x);
double SplitMakespan(const Model& model, const std::vector<int64_t>& x);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_MODEL_H_
