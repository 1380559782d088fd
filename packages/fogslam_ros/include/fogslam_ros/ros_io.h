#ifndef FOGSLAM_ROS_ROS_IO_H_
#define FOGSLAM_ROS_ROS_IO_H_

#include <mrpt/maps/COccupancyGridMap2D.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <std_srvs/Trigger.h>
#include <tf2_msgs/TFMessage.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_broadcaster.h>
#include <tf2_ros/transform_listener.h>

#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "fogslam_io/types.h"
#include "fogslam_ros/conversions.h"
#include "fogslam_ros/params.h"

namespace fogslam_ros {

// Where a tier node meets the robot's software on the input side: subscribes `scan`
// (relative to `nh`) and hands each scan on as the core's LaserScan with the robot's
// odometry at the scan's stamp and the laser's pose in the base frame (tf base_frame ->
// scan frame). Odometry is the odom_frame -> base_frame tf at the stamp (odom_source
// "tf") or nav_msgs/Odometry on `odom` (odom_source "topic": interpolated between the
// samples around the stamp, as fogslam_io's bag reader does). Topics are not ordered
// against each other, so scans wait, in arrival order, until what they need has come
// (retried on every message and every 20 ms); a scan still waiting after
// options.tf_wait_s (wall time), or pushed out of a full queue, is dropped and counted.
// A scan stamped earlier than one already received (CARMEN logs converted to bags do
// this: their scans are in logging order and some ipc stamps go back) is bracketed by
// odometry that arrived before it, so interpolating at once would depend on whether its
// own sample had arrived yet; such a scan waits (up to tf_wait_s) for an odometry sample
// at exactly its stamp and only then falls back to interpolation, counted and warned.
// Scans lost before reaching the node show as gaps in header.seq and are counted.
// Scans are delivered in arrival order; the callback runs in the spinner's thread.
class ScanInput {
 public:
  using Callback = std::function<void(const fogslam_io::LaserScan&)>;
  ScanInput(ros::NodeHandle nh, const NodeOptions& options, Callback callback);
  ScanInput(const ScanInput&) = delete;
  ScanInput& operator=(const ScanInput&) = delete;

  int64_t scans_delivered() const { return delivered_; }
  int64_t scans_dropped() const { return dropped_; }
  // Scans stamped earlier than an earlier scan whose own odometry sample did not come
  // within tf_wait_s, so their odometry was interpolated.
  int64_t scans_interpolated_back() const { return interpolated_back_; }
  // Scans that never reached this node: gaps in LaserScan header.seq (a publisher that
  // leaves seq at 0 counts none), i.e. dropped by the publisher, the network or a full
  // subscriber queue, which ROS does silently.
  int64_t scans_missed() const { return missed_; }
  // Settles every scan still waiting for its transforms now, as if tf_wait_s had passed:
  // delivered if they can be, else dropped and counted. For the end of a run.
  void Flush();

 private:
  void OnScan(const sensor_msgs::LaserScan::ConstPtr& msg);
  void OnOdometry(const nav_msgs::Odometry::ConstPtr& msg);
  void OnTf(const tf2_msgs::TFMessage::ConstPtr& msg);
  void ReleasePending(bool force_expiry = false);
  // The base pose in the odom frame at `t`, when already known.
  std::optional<fogslam_io::Pose2D> OdomAt(const ros::Time& t);
  // The odometry sample stamped exactly `t`, when one has come.
  std::optional<fogslam_io::Pose2D> ExactOdomAt(const ros::Time& t);
  void Deliver(const sensor_msgs::LaserScan& msg, const fogslam_io::Pose2D& odom,
               const fogslam_io::Pose2D& laser_offset);

  NodeOptions options_;
  Callback callback_;
  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
  ros::Subscriber scan_sub_, odom_sub_, tf_sub_;
  // Wall time, as tf_wait_s is: a bag's /clock stops with its last message, and the
  // scans still waiting then must be settled all the same.
  ros::WallTimer retry_timer_;
  struct Sample {
    double t = 0.0;
    fogslam_io::Pose2D pose;
  };
  std::deque<Sample> samples_;  // odom_source "topic", sorted by t
  // odom_source "tf": direct odom_frame -> base_frame samples from /tf by stamp (ns),
  // the last minute of them, for scans whose stamp went back.
  std::map<uint64_t, fogslam_io::Pose2D> tf_samples_;
  struct Pending {
    sensor_msgs::LaserScan::ConstPtr msg;
    ros::WallTime arrived;
    bool went_back = false;  // stamped earlier than a scan received before it
  };
  std::deque<Pending> pending_;
  ros::Time newest_scan_stamp_;
  bool any_scan_ = false;
  int64_t delivered_ = 0;
  int64_t dropped_ = 0;
  int64_t interpolated_back_ = 0;
  uint32_t last_seq_ = 0;
  int64_t missed_ = 0;
};

// The output side: `map` (nav_msgs/OccupancyGrid, latched) and `map_metadata` at most
// every map_publish_period_s, `pose` (geometry_msgs/PoseWithCovarianceStamped) and (when
// publish_tf) the tf map_frame -> odom_frame, rebroadcast every
// transform_publish_period_s (when > 0) stamped transform_tolerance_s ahead, never twice
// at the same stamp; and the ~save_map service (std_srvs/Trigger),
// which writes the newest map as <save_map_stem>.pgm/.yaml (map_server format) and .bt.
// Update* may be called from any thread.
class SlamOutput {
 public:
  SlamOutput(ros::NodeHandle nh, ros::NodeHandle private_nh, const NodeOptions& options);
  SlamOutput(const SlamOutput&) = delete;
  SlamOutput& operator=(const SlamOutput&) = delete;

  // The filter's estimate of the base pose in the map at `stamp`, and the odometry
  // (base in odom) it was computed from: publishes `pose` and map -> odom.
  void UpdatePose(const PoseEstimate& estimate, const fogslam_io::Pose2D& odom,
                  const ros::Time& stamp);
  // Stores the map; publishes it when the period has passed since the last (or `force`).
  // Returns whether it was published.
  bool UpdateMap(const mrpt::maps::COccupancyGridMap2D& grid, const ros::Time& stamp,
                 bool force = false);

 private:
  bool OnSaveMap(std_srvs::Trigger::Request& request, std_srvs::Trigger::Response& response);
  void OnTransformTimer(const ros::TimerEvent& event);
  void SendTransform(const ros::Time& stamp);

  NodeOptions options_;
  ros::Publisher map_pub_, metadata_pub_, pose_pub_;
  ros::ServiceServer save_map_srv_;
  ros::Timer transform_timer_;
  tf2_ros::TransformBroadcaster broadcaster_;
  std::mutex mutex_;
  mrpt::maps::COccupancyGridMap2D map_;
  bool have_map_ = false;
  ros::WallTime last_map_publish_;
  bool have_transform_ = false;
  fogslam_io::Pose2D map_to_odom_;
  ros::Time transform_stamp_;
  bool have_sent_ = false;
  ros::Time last_sent_;  // stamp of the last map -> odom sent
};

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_ROS_IO_H_
