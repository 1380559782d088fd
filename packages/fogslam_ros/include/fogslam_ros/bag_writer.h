#ifndef FOGSLAM_ROS_BAG_WRITER_H_
#define FOGSLAM_ROS_BAG_WRITER_H_

#include <cstdint>
#include <string>

#include "fogslam_io/log_reader.h"

namespace fogslam_ros {

// What `fogslam convert` writes. Topics and frames follow REP-105.
struct ConvertOptions {
  std::string log_path;   // any log fogslam_io::OpenLog reads (CARMEN .clf[.gz|.bz2], ...)
  std::string bag_path;   // the ROS 1 bag to write (replaced atomically)
  int64_t max_scans = 0;  // 0: every scan; else the first max_scans
  std::string scan_topic = "scan";
  std::string odom_topic = "odom";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  // The laser's frame. A log whose scans carry different laser offsets (a CARMEN line
  // whose laser pose is not odometry + the stated offset) gets one frame per distinct
  // offset: laser_frame, laser_frame_1, laser_frame_2, ...
  std::string laser_frame = "laser";
  // How the log is read (a config's [reader]: no-return range, odometry lead), so that
  // the bag carries what `fogslam slam` sees.
  fogslam_io::ReaderOptions reader;

  // "" when valid, else the first bad field and its value.
  std::string Validate() const;
};

struct ConvertStats {
  int64_t scans = 0;
  int64_t beams = 0;
  int64_t no_return_beams = 0;
  int64_t laser_frames = 0;  // distinct laser offsets, each with its /tf_static frame
  double first_stamp_s = 0.0;
  double last_stamp_s = 0.0;
};

// Converts a log to a bag, per scan (in log order; bag time = header stamp =
// ipc_timestamp, rounded to the nanosecond):
//  * sensor_msgs/LaserScan on scan_topic, frame laser_frame; range_min 0, range_max the
//    scan's no-return threshold as float (so the same beams count as hits); hits keep
//    their recorded range; no-return beams follow REP-117: +inf for a beam recorded at
//    or beyond the threshold ("nothing in range", e.g. intel's 81.83 code), NaN for a
//    non-finite or non-positive reading ("erroneous"). The recorded no-return code
//    itself is not kept.
//  * nav_msgs/Odometry on odom_topic (odom_frame -> base_frame, the scan's odometry,
//    zero twist, covariances unknown = 0) and the same pose on /tf.
//  * /tf_static base_frame -> laser frame from the scan's laser offset, written once per
//    distinct offset, just before the first scan that uses it.
// Odometry readings not attached to a scan (CARMEN ODOM lines) are not written: each
// scan already carries the odometry at its stamp, so fogslam_io's bag reader gives back
// exactly the scan's pose. The bag is written to a temporary name next to bag_path and
// renamed when complete; nothing is left behind on error. Throws std::runtime_error
// (fogslam_io::LogError for the log) naming the file and, for a bad scan, the scan.
ConvertStats ConvertLogToBag(const ConvertOptions& options);

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_BAG_WRITER_H_
