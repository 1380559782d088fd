#ifndef FOGSLAM_ROS_TIER_NODE_H_
#define FOGSLAM_ROS_TIER_NODE_H_

#include <ros/ros.h>

#include <atomic>
#include <memory>
#include <string>

#include "fogslam_ros/params.h"
#include "fogslam_ros/policy_loader.h"
#include "fogslam_ros/ros_io.h"
#include "fogslam_tiers/tier.h"

namespace fogslam_ros {

// Everything a tier node is, shared by the nodelets and the standalone nodes: loads the
// parameters of `private_nh` (NodeOptions at the top, ~filter, ~tier, ~<policy>; see
// params.h), validates them, logs the effective options, builds the tier core
// (fogslam_tiers::CreateTier) and wires it to ROS, then starts it:
//  * robot: scans from `scan` + odometry (ScanInput) pushed into the tier, or, when
//    ~tier/log is set, the tier reads that log itself (no subscription);
//  * robot and edge: `map`, `map_metadata`, `pose`, tf map -> odom and ~save_map
//    (SlamOutput) from the whole filter's estimate after every processed scan (one INFO
//    line each) and the best particle's map whenever this tier holds a copy of it (the
//    edge always at the end of the run);
//  * edge: the broker policy plugin named by ~policy (PolicyLoader).
// A cloud tier meets ROS only through its parameters and rosconsole.
class TierNode {
 public:
  // role: "robot", "edge" or "cloud". Throws ParamError for a bad parameter (naming it),
  // std::invalid_argument for an unknown policy (listing the known ones),
  // std::runtime_error when the tier cannot start (LCM, log, out_dir).
  TierNode(ros::NodeHandle nh, ros::NodeHandle private_nh, const std::string& role);
  // Stops the tier and joins its threads.
  ~TierNode();
  TierNode(const TierNode&) = delete;
  TierNode& operator=(const TierNode&) = delete;

  // True once the tier's run has ended by itself.
  bool finished() const { return finished_.load(); }

 private:
  void OnScan(const fogslam_io::LaserScan& scan);
  void OnEstimate(const fogslam_tiers::TierEstimate& estimate);
  void OnMap(const mrpt::maps::COccupancyGridMap2D& map,
             const fogslam_tiers::TierEstimate& estimate, bool final);
  void OnFinished(int exit_code);
  void OnIdleTimer(const ros::WallTimerEvent& event);

  std::string role_, name_;
  NodeOptions options_;
  fogslam_tiers::TierConfig config_;
  std::unique_ptr<PolicyLoader> policy_loader_;  // outlives the policy it made
  std::shared_ptr<PolicyPlugin> policy_;
  std::shared_ptr<fogslam_tiers::PushScanSource> source_;
  std::unique_ptr<SlamOutput> output_;
  std::unique_ptr<ScanInput> input_;
  ros::WallTimer idle_timer_;  // end_after_idle_s, and a status line every 5 s
  ros::WallTime next_status_;
  int64_t status_received_ = 0, status_dropped_ = 0;
  std::atomic<double> last_scan_wall_s_{0.0};
  std::atomic<bool> closed_{false}, finished_{false};
  std::atomic<int64_t> reported_drops_{0};
  std::unique_ptr<fogslam_tiers::TierInterface> tier_;
};

// A standalone node's main(): ros::init with the role's default name (robot_tier,
// edge_tier, cloud_tier), a TierNode, ros::spin. Returns 1 with a FATAL message when the
// node cannot start (bad parameter, ...), 0 after a clean shutdown.
int TierNodeMain(int argc, char** argv, const std::string& role);

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_TIER_NODE_H_
