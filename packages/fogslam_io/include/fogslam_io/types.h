#ifndef FOGSLAM_IO_TYPES_H_
#define FOGSLAM_IO_TYPES_H_

#include <cstdint>
#include <string>
#include <vector>

namespace fogslam_io {

// A planar pose: x, y in metres, theta in radians (counter-clockwise, normalised to
// (-pi, pi] by every producer in this package).
struct Pose2D {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;
};

// One laser scan as every reader yields it, with the robot's odometry at acquisition.
// Frames follow REP-105: `odom` is the robot base pose in the odometry frame;
// `laser_offset` is the laser pose in the base frame.
struct LaserScan {
  double ipc_timestamp = 0.0;  // acquisition time, seconds (CARMEN ipc_timestamp)
  Pose2D odom;                 // base pose in the odom frame at acquisition
  Pose2D laser_offset;         // laser pose in the base frame
  double angle_min_rad = 0.0;  // bearing of beam 0 in the laser frame
  double angle_increment_rad = 0.0;
  double max_range_m = 0.0;    // the sensor's maximum range
  std::vector<float> ranges_m;
  // valid[i] == 1: ranges_m[i] is a hit; 0: no return (at or beyond max range, or not
  // finite). A "no return" reading is never to be inserted as an obstacle.
  std::vector<uint8_t> valid;
  // Where the scan came from, for error messages: "file:line" or "file#index".
  std::string source;
};

// One odometry reading not attached to a scan (CARMEN ODOM lines, nav_msgs/Odometry).
struct OdometryReading {
  double ipc_timestamp = 0.0;
  Pose2D pose;                 // base pose in the odom frame
};

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_TYPES_H_
