#ifndef FOGSLAM_OFFLOAD_JOINT_POLICY_H_
#define FOGSLAM_OFFLOAD_JOINT_POLICY_H_

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "fogslam_offload/joint_model.h"
#include "fogslam_offload/policy.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {

// The joint decision at run time (docs/offload.md "Several robots"): every robot keeps its
// own broker, and each broker decides through a JointPolicy of one shared JointDecider.
// The decider keeps every robot's model as of its last decision and, when any robot
// decides, solves the joint model of them all (SolveJoint); the deciding robot gets its
// row, the others' rows are their new shares, which they take at their next step
// (Changed(), the coordinator's kSharedLoad re-decision).
//
// The joint model from the robots' single-robot models (Model, tiers[0] the robot, then
// the edge and the clouds by name):
// * robot r's own tier is its model's tiers[0], its count, range and deadline its model's;
// * a shared tier's time per particle and fixed time are the largest over the robots'
//   models (each one's includes its own link transfers: the slowest bounds the step);
// * a shared tier is available only while every robot's model has it available (the
//   joint model has no per-robot availability);
// * serial terms are left out (the joint model has none), so are migrations: a robot's
//   share is solved afresh; the returned objective is its own model's for that split, its
//   migration included.
// Thread-safe: the robots' coordinators call it from their own threads.
class JointDecider {
 public:
  explicit JointDecider(SolveOptions options = {},
                        JointObjective objective = JointObjective::kWorstRobot);

  // Robot `robot`'s split for `model` (in its model's tier order) and the new shares of
  // every other robot. Infeasible (x empty) when the joint model is; the other robots'
  // shares are then left as they were.
  SolveResult Decide(int robot, const Model& model, const Migration* migration);
  // The robot left the run (its log ended, or it was lost): its share of the shared tiers
  // is free, and the robots left re-decide.
  void Leave(int robot);
  // Whether the last joint solution gives `robot` a split other than the one it was last
  // given (another robot's decision, join or leave moved it).
  bool Changed(int robot) const;
  // The robots that decided and have not left.
  std::vector<int> Robots() const;
  int64_t solves() const;

 private:
  struct Entry {
    Model model;
    std::vector<int64_t> given;  // its last decision's split, in its model's order
    std::vector<int64_t> share;  // its row of the last joint solution, same order
  };
  // Solves the joint model of every entry; fills each entry's share. Requires mutex_.
  JointSolveResult SolveLocked(int robot);

  const SolveOptions options_;
  const JointObjective objective_;
  mutable std::mutex mutex_;
  std::map<int, Entry> robots_;
  int64_t solves_ = 0;
};

// The policy robot `robot`'s broker decides with: "joint", adaptive, its split from
// `decider`. SharedLoadChanged() is decider->Changed(robot).
std::unique_ptr<PolicyInterface> CreateJointPolicy(std::shared_ptr<JointDecider> decider,
                                                   int robot);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_JOINT_POLICY_H_
