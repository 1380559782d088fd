#ifndef FOGSLAM_TIERS_ROBOT_PARTS_H_
#define FOGSLAM_TIERS_ROBOT_PARTS_H_

#include "fogslam_tiers/tier_config.h"

namespace fogslam_tiers {

// An edge or cloud tier serving config.robots > 1 robots: one tier per robot in this
// process (RobotPartConfig: robot i's channels, the edge's outputs in out_dir/robot-<i>),
// sharing its CPUs. On the edge with policy ilp and joint_decision, every robot's broker
// decides through one fogslam_offload::JointDecider; a robot whose run ends (its log
// done, or the robot lost) leaves it, and the others re-decide. Runs until every robot's
// tier has ended; returns the largest of their exit codes.
int RunRobotParts(const TierConfig& config);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_ROBOT_PARTS_H_
