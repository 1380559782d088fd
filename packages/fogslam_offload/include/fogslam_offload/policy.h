#ifndef FOGSLAM_OFFLOAD_POLICY_H_
#define FOGSLAM_OFFLOAD_POLICY_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {

// A placement policy: decides how many particles each tier runs. Implementations are
// stateless and cheap to call; the broker calls Decide on every re-decision trigger.
class PolicyInterface {
 public:
  PolicyInterface() = default;
  PolicyInterface(const PolicyInterface&) = delete;
  PolicyInterface& operator=(const PolicyInterface&) = delete;
  virtual ~PolicyInterface() = default;

  // The registry name, e.g. "ilp".
  virtual std::string Name() const = 0;

  // Decides a split for `model`. `migration` is null at start and set after resampling
  // (the current split); policies that ignore placement history ignore it. The result's
  // objective is always the full model's objective of the returned split.
  virtual SolveResult Decide(const Model& model, const Migration* migration) const = 0;

  // Whether the split depends on the measured estimates: the broker then re-decides when
  // they drift and applies its rules around the solver (docs/offload.md). A static split
  // does not (the default).
  virtual bool AdaptsToEstimates() const { return false; }

  // Whether the split it would give now may differ from the one it gave last because of
  // decisions made outside this broker (another robot's, on the tiers they share: the
  // joint policy, joint_policy.h); the coordinator then re-decides (kSharedLoad).
  virtual bool SharedLoadChanged() const { return false; }
};

// Makes a policy by name; throws std::invalid_argument naming the unknown name and the
// known ones. Built in:
//   static_robot  every particle on the robot tier(s)
//   static_edge   every particle on the edge tier(s), split optimally among them
//   static_cloud  every particle on the cloud tier(s), split optimally among them
//   ilp           the exact solver over all tiers (migration-aware when given one)
// A static policy whose tiers cannot hold the particles degrades like the solver (largest
// feasible N >= X_min) or reports infeasible.
std::unique_ptr<PolicyInterface> CreatePolicy(const std::string& name,
                                              const SolveOptions& options = {});

// Registered names in sorted order.
std::vector<std::string> PolicyNames();

using PolicyFactory = std::function<std::unique_ptr<PolicyInterface>(const SolveOptions&)>;

// Adds a policy to the registry (e.g. from another package); throws std::invalid_argument
// when the name is empty or taken. Not thread-safe against concurrent CreatePolicy.
void RegisterPolicy(const std::string& name, PolicyFactory factory);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_POLICY_H_
