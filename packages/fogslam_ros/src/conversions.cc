#include "fogslam_ros/conversions.h"

#include <cmath>
#include <stdexcept>

#include "fogslam_io/geometry.h"
#include "fogslam_io/map_writers.h"

namespace fogslam_ros {
geometry_msgs::Quaternion YawToQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(0.5 * yaw);
  q.w = std::cos(0.5 * yaw);
  return q;
}

namespace {

double Yaw(const geometry_msgs::Quaternion& q) {
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}

}  // namespace

nav_msgs::MapMetaData ToMapMetaData(const mrpt::maps::COccupancyGridMap2D& grid,
                                    const ros::Time& stamp) {
  nav_msgs::MapMetaData m;
  m.map_load_time = stamp;
  m.resolution = grid.getResolution();
  m.width = grid.getSizeX();
  m.height = grid.getSizeY();
  m.origin.position.x = grid.getXMin();
  m.origin.position.y = grid.getYMin();
  m.origin.orientation.w = 1.0;
  return m;
}

nav_msgs::OccupancyGrid ToOccupancyGrid(const mrpt::maps::COccupancyGridMap2D& grid,
                                        const std::string& frame_id, const ros::Time& stamp) {
  nav_msgs::OccupancyGrid msg;
  msg.header.frame_id = frame_id;
  msg.header.stamp = stamp;
  msg.info = ToMapMetaData(grid, stamp);
  const unsigned w = grid.getSizeX(), h = grid.getSizeY();
  msg.data.resize(static_cast<size_t>(w) * h);
  for (unsigned y = 0; y < h; ++y) {
    for (unsigned x = 0; x < w; ++x) {
      int8_t v = -1;
      switch (fogslam_io::ClassifyCell(grid.getCell(x, y))) {
        case fogslam_io::CellClass::kOccupied:
          v = 100;
          break;
        case fogslam_io::CellClass::kFree:
          v = 0;
          break;
        case fogslam_io::CellClass::kUnknown:
          v = -1;
          break;
      }
      msg.data[static_cast<size_t>(y) * w + x] = v;
    }
  }
  return msg;
}

PoseEstimate WeightedPoseEstimate(const std::vector<fogslam_io::Pose2D>& poses,
                                  const std::vector<double>& weights) {
  if (poses.size() != weights.size()) {
    throw std::invalid_argument("WeightedPoseEstimate: " + std::to_string(poses.size()) +
                                " poses but " + std::to_string(weights.size()) + " weights");
  }
  double total = 0.0;
  for (size_t i = 0; i < weights.size(); ++i) {
    if (!std::isfinite(weights[i]) || weights[i] < 0.0) {
      throw std::invalid_argument("WeightedPoseEstimate: weight " + std::to_string(i) +
                                  " must be finite and >= 0, got " + std::to_string(weights[i]));
    }
    total += weights[i];
  }
  if (!(total > 0.0)) throw std::invalid_argument("WeightedPoseEstimate: weights sum to 0");
  PoseEstimate e;
  double s = 0.0, c = 0.0;
  for (size_t i = 0; i < poses.size(); ++i) {
    const double w = weights[i] / total;
    e.mean.x += w * poses[i].x;
    e.mean.y += w * poses[i].y;
    s += w * std::sin(poses[i].theta);
    c += w * std::cos(poses[i].theta);
  }
  e.mean.theta = std::atan2(s, c);
  for (size_t i = 0; i < poses.size(); ++i) {
    const double w = weights[i] / total;
    const double d[3] = {poses[i].x - e.mean.x, poses[i].y - e.mean.y,
                         fogslam_io::NormalizeAngle(poses[i].theta - e.mean.theta)};
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) e.covariance[r * 3 + k] += w * d[r] * d[k];
    }
  }
  return e;
}

geometry_msgs::PoseWithCovarianceStamped ToPoseWithCovariance(const PoseEstimate& estimate,
                                                              const std::string& frame_id,
                                                              const ros::Time& stamp) {
  geometry_msgs::PoseWithCovarianceStamped msg;
  msg.header.frame_id = frame_id;
  msg.header.stamp = stamp;
  msg.pose.pose.position.x = estimate.mean.x;
  msg.pose.pose.position.y = estimate.mean.y;
  msg.pose.pose.orientation = YawToQuaternion(estimate.mean.theta);
  // (x, y, theta) -> rows/columns (0, 1, 5) of the 6x6 (x, y, z, roll, pitch, yaw).
  constexpr int kIndex[3] = {0, 1, 5};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      msg.pose.covariance[kIndex[r] * 6 + kIndex[c]] = estimate.covariance[r * 3 + c];
    }
  }
  return msg;
}

fogslam_io::Pose2D MapToOdom(const fogslam_io::Pose2D& base_in_map,
                             const fogslam_io::Pose2D& base_in_odom) {
  return fogslam_io::Compose(base_in_map, fogslam_io::Inverse(base_in_odom));
}

geometry_msgs::TransformStamped ToTransform(const fogslam_io::Pose2D& pose,
                                            const std::string& parent, const std::string& child,
                                            const ros::Time& stamp) {
  geometry_msgs::TransformStamped t;
  t.header.stamp = stamp;
  t.header.frame_id = parent;
  t.child_frame_id = child;
  t.transform.translation.x = pose.x;
  t.transform.translation.y = pose.y;
  t.transform.rotation = YawToQuaternion(pose.theta);
  return t;
}

fogslam_io::Pose2D ToPose2D(const geometry_msgs::Transform& transform) {
  return fogslam_io::Pose2D{transform.translation.x, transform.translation.y,
                            fogslam_io::NormalizeAngle(Yaw(transform.rotation))};
}

fogslam_io::LaserScan FromLaserScanMsg(const sensor_msgs::LaserScan& msg,
                                       const fogslam_io::Pose2D& odom,
                                       const fogslam_io::Pose2D& laser_offset, double max_range_m) {
  fogslam_io::LaserScan scan;
  scan.ipc_timestamp = msg.header.stamp.toSec();
  scan.odom = odom;
  scan.laser_offset = laser_offset;
  scan.angle_min_rad = msg.angle_min;
  scan.angle_increment_rad = msg.angle_increment;
  scan.max_range_m = max_range_m > 0.0 ? max_range_m : msg.range_max;
  if (!(scan.max_range_m > 0.0)) {
    throw std::invalid_argument("LaserScan range_max must be > 0, got " +
                                std::to_string(msg.range_max));
  }
  if (msg.ranges.size() < 2) {
    throw std::invalid_argument("LaserScan ranges must hold at least 2 beams, got " +
                                std::to_string(msg.ranges.size()));
  }
  scan.ranges_m.assign(msg.ranges.begin(), msg.ranges.end());
  scan.valid.resize(scan.ranges_m.size());
  const float threshold = static_cast<float>(scan.max_range_m);
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const float r = scan.ranges_m[i];
    scan.valid[i] = (std::isfinite(r) && r > 0.0f && r >= msg.range_min && r < threshold) ? 1 : 0;
  }
  scan.source = "LaserScan seq " + std::to_string(msg.header.seq);
  return scan;
}

}  // namespace fogslam_ros
