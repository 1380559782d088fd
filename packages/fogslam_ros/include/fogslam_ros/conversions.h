#ifndef FOGSLAM_ROS_CONVERSIONS_H_
#define FOGSLAM_ROS_CONVERSIONS_H_

#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>
#include <mrpt/maps/COccupancyGridMap2D.h>
#include <nav_msgs/MapMetaData.h>
#include <nav_msgs/OccupancyGrid.h>
#include <ros/time.h>
#include <sensor_msgs/LaserScan.h>

#include <array>
#include <string>
#include <vector>

#include "fogslam_io/types.h"

namespace fogslam_ros {

// The grid's metadata: resolution, width, height, origin = the grid's (x_min, y_min)
// corner with no rotation, map_load_time = stamp.
nav_msgs::MapMetaData ToMapMetaData(const mrpt::maps::COccupancyGridMap2D& grid,
                                    const ros::Time& stamp);

// The grid as map_server would publish its saved PGM: each cell classified by
// fogslam_io::ClassifyCell (the rule WriteMapPgmYaml uses) as 100 occupied, 0 free or -1
// unknown; data row-major from the (x_min, y_min) cell, x fastest.
nav_msgs::OccupancyGrid ToOccupancyGrid(const mrpt::maps::COccupancyGridMap2D& grid,
                                        const std::string& frame_id, const ros::Time& stamp);

// A planar pose estimate: mean and row-major 3x3 covariance of (x, y, theta), m and rad.
struct PoseEstimate {
  fogslam_io::Pose2D mean;
  std::array<double, 9> covariance{};
};

// The weighted mean and covariance of particle poses (theta: circular mean, deviations
// normalised about it). Weights are linear, >= 0, not necessarily normalised. Throws
// std::invalid_argument when sizes differ, a weight is negative or not finite, or they
// sum to 0.
PoseEstimate WeightedPoseEstimate(const std::vector<fogslam_io::Pose2D>& poses,
                                  const std::vector<double>& weights);

// The estimate as a 6-D pose with covariance (x, y, z, roll, pitch, yaw): the (x, y, yaw)
// block from the estimate, every z/roll/pitch entry 0 (planar, as amcl publishes).
geometry_msgs::PoseWithCovarianceStamped ToPoseWithCovariance(const PoseEstimate& estimate,
                                                              const std::string& frame_id,
                                                              const ros::Time& stamp);

// map -> odom such that map -> odom -> base equals the filter's base pose in the map:
// Compose(result, base_in_odom) == base_in_map.
fogslam_io::Pose2D MapToOdom(const fogslam_io::Pose2D& base_in_map,
                             const fogslam_io::Pose2D& base_in_odom);

// The rotation by `yaw` about z.
geometry_msgs::Quaternion YawToQuaternion(double yaw);

geometry_msgs::TransformStamped ToTransform(const fogslam_io::Pose2D& pose,
                                            const std::string& parent, const std::string& child,
                                            const ros::Time& stamp);
// The planar part (x, y, yaw) of a transform.
fogslam_io::Pose2D ToPose2D(const geometry_msgs::Transform& transform);

// A sensor_msgs/LaserScan as the filter's scan, with the rule the bag reader uses: beam i
// is valid (a hit) when finite, > 0, >= range_min and < the no-return threshold, which is
// max_range_m when > 0, else range_max. Throws std::invalid_argument naming the field
// when range_max / the threshold is not > 0 or there are fewer than 2 ranges.
fogslam_io::LaserScan FromLaserScanMsg(const sensor_msgs::LaserScan& msg,
                                       const fogslam_io::Pose2D& odom,
                                       const fogslam_io::Pose2D& laser_offset,
                                       double max_range_m = 0.0);

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_CONVERSIONS_H_
