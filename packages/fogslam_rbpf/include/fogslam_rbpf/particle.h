#ifndef FOGSLAM_RBPF_PARTICLE_H_
#define FOGSLAM_RBPF_PARTICLE_H_

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "fogslam_io/types.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_rbpf/random.h"
#include "fogslam_rbpf/scan_matcher.h"
#include "fogslam_rbpf/tiled_grid.h"

namespace fogslam_rbpf {

// One node of the shared ancestry tree: the pose a lineage had at one processed scan.
// Children hold their parent; a node is freed when no particle descends from it.
struct TrajectoryNode {
  TrajectoryNode(std::shared_ptr<const TrajectoryNode> parent_node, uint64_t step_index,
                 double time, const Pose2D& p);
  ~TrajectoryNode();  // iterative: freeing a long chain does not recurse
  TrajectoryNode(const TrajectoryNode&) = delete;
  TrajectoryNode& operator=(const TrajectoryNode&) = delete;

  mutable std::shared_ptr<const TrajectoryNode> parent;  // mutable only for ~
  uint64_t step;     // filter step (processed-scan index) of this pose
  double timestamp;  // ipc_timestamp of the scan
  Pose2D pose;
  // Id of the particle whose step made this node (its random draws depend on it), so a
  // tier holding the parent's map can recompute the pose; kUnknownParticle where the
  // node was not made by a step that recorded it.
  static constexpr uint64_t kUnknownParticle = ~uint64_t{0};
  uint64_t particle_id = kUnknownParticle;

  // Nodes alive in this process (for the pruning test and memory accounting).
  static long LiveCount();

 private:
  static std::atomic<long> live_;
};

// Poses of the lineage ending at `head`, oldest first.
std::vector<const TrajectoryNode*> LineageOf(const TrajectoryNode* head);

// A particle: everything the per-particle step reads and writes.
struct Particle {
  uint64_t id = 0;  // assigned by the coordinator, unique within a run
  Pose2D pose;
  double log_weight = 0.0;  // accumulated since the last resampling
  TiledGrid map;
  std::shared_ptr<const TrajectoryNode> head;
};

// Outcome of one step, for statistics and the coordinator.
struct StepResult {
  bool matched = false;        // false: the match failed and the motion model was used
  double score = 0.0;          // matcher score at the match
  double log_increment = 0.0;  // added to log_weight
  bool loop_closed = false;    // the loop-closure search's pose was taken
};

// The odometry motion model (GMapping's): the increment u in the robot frame is
// perturbed with zero-mean Gaussians of std srr|dx|+str|dth|+0.3 srr|dy| (x),
// srr|dy|+str|dth|+0.3 srr|dx| (y), stt|dth|+srt|d| (theta).
Pose2D SampleMotion(const Pose2D& from, const Pose2D& u, const FilterOptions& o, CounterRng* rng);
// log p(x | from, u) under the same model (diagonal Gaussian on the increment, with a
// small floor so a zero motion still has a proper density).
double MotionLogDensity(const Pose2D& from, const Pose2D& u, const Pose2D& x,
                        const FilterOptions& o);

// The Gaussian of the improved proposal from the K poses around `match`.
struct Proposal {
  Eigen::Vector3d mean;  // x, y, theta (theta not normalised: near match.theta)
  Eigen::Matrix3d cov;
  double log_eta = 0.0;  // log sum_j tau_j
};
Proposal ComputeProposal(const TiledGrid& map, const PreparedScan& scan, const Pose2D& from,
                         const Pose2D& u, const Pose2D& match, const FilterOptions& o,
                         MatchWindows* windows = nullptr);

// Whether a particle whose lineage ends at `head` has just come back to a place it
// mapped long ago (the loop-closure search's trigger, FilterOptions loop_search_*):
// `pose` at `step` lies within loop_search_radius_m of a node at least
// loop_search_min_age_steps steps older, and one of the last loop_search_window_steps
// nodes of the lineage did not (each against the nodes that much older than itself).
// A function of the lineage's steps and poses only.
bool ReenteringOldTrajectory(const TrajectoryNode* head, const Pose2D& pose, uint64_t step,
                             const FilterOptions& options);

// THE UNIT OF WORK (DESIGN.md 2, steps 1-5). Its result depends only on (particle
// state, scan, u, options, run seed, particle id, step): all random numbers come from
// CounterRng(seed, particle->id, step, ...). `u` is the odometry increment since the
// particle's last step, in the robot frame. Appends a trajectory node and inserts the
// scan into the particle's map.
StepResult StepParticle(const FilterOptions& options, const PreparedScan& scan, const Pose2D& u,
                        uint64_t seed, uint64_t step, Particle* particle);

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_PARTICLE_H_
