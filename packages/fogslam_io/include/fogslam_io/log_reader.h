#ifndef FOGSLAM_IO_LOG_READER_H_
#define FOGSLAM_IO_LOG_READER_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

#include "fogslam_io/types.h"

namespace fogslam_io {

// Malformed or unreadable input. what() reads "FILE:LINE: what is wrong" (or
// "FILE: ..." when no line applies).
class LogError : public std::runtime_error {
 public:
  LogError(const std::string& file, long line, const std::string& message);
  const std::string& file() const { return file_; }
  long line() const { return line_; }  // 0 when not tied to a line

 private:
  std::string file_;
  long line_;
};

// Below this many metres nothing in the shared logs is a "no return" code, at or above
// it everything is: intel marks no return with 81.83 (SICK LMS error code), fr079 with
// 81.91, aces clamps to 50.00 and Killian to 51.05..51.22; no genuine hit in those logs
// lies at or beyond 50 m except ~0.01 % of Killian's (which are then dropped, not
// turned into obstacles). Used only when neither the options nor the log say otherwise.
inline constexpr double kDefaultNoReturnRangeM = 50.0;

// Where LaserScan::max_range_m (the no-return threshold) of a log's scans comes from.
enum class MaxRangeSource {
  kDefault,  // kDefaultNoReturnRangeM
  kOption,   // ReaderOptions::max_range_m
  kLog,      // the log: CARMEN PARAM robot_front_laser_max or the ROBOTLASER1
             // maximum_range field, MRPT maxRange, sensor_msgs/LaserScan range_max
};
const char* ToString(MaxRangeSource source);  // "default", "option", "log"

// What a log says about its robot, from CARMEN PARAM lines, a rawlog or a bag.
struct LogInfo {
  std::string format;  // "carmen", "rawlog" or "bag"
  // Laser pose in the base frame: CARMEN PARAM robot_frontlaser_offset (x),
  // robot_frontlaser_side_offset (y), robot_frontlaser_angular_offset (theta); the
  // first MRPT scan's sensorPose; the bag's base->laser tf. Zero when absent. Each
  // LaserScan carries its own laser_offset, which is what consumers should use.
  Pose2D front_laser_offset;
  bool has_front_laser_offset = false;  // the log stated it (PARAM / sensorPose / tf)
  // The sensor's maximum range as the log states it: CARMEN PARAM robot_front_laser_max,
  // else the first ROBOTLASER1's maximum_range; MRPT maxRange; LaserScan range_max.
  // 0 when the log does not say.
  double front_laser_max_m = 0.0;
  // CARMEN: the front laser's field of view from PARAM laser_front_laser_fov (given in
  // degrees), which sets the beam angles of FLASER lines; 0 when the log does not say
  // (FLASER: 180 degrees).
  double front_laser_fov_rad = 0.0;
  // The no-return threshold given to the most recent scan, and where it came from
  // (ReaderOptions::max_range_m wins over the log, the log over the default).
  double max_range_m = kDefaultNoReturnRangeM;
  MaxRangeSource max_range_source = MaxRangeSource::kDefault;
  // The log's leading comment lines (CARMEN '#' lines before the first message, each
  // with its '#' and a '\n'), for config auto-selection. Empty for rawlogs and bags.
  std::string header;
  long odometry_readings = 0;  // ODOM lines / CObservationOdometry / odometry msgs
  // CARMEN: scans whose line's laser pose is not odom (+) front_laser_offset (to 1 mm,
  // 1e-3 rad); those keep the offset the line implies, Between(odom, laser pose). Non-zero
  // means the log's laser poses are not plain odometry (a corrected log, or a laser
  // mounted off the stated offset): check before trusting it.
  long laser_pose_mismatches = 0;
  // CARMEN: odometry steps that advanced the pose while the log's velocity (ODOM /
  // ROBOTLASER1 tv) said the robot was reversing, read as steps backwards (the reader's
  // "Reversing" comment). Non-zero: the log's base integrates its pose without the sign of
  // travel.
  long odometry_reversals = 0;
  // CARMEN: > 0 when the log ends in a line cut off part-way (a recording that crashed:
  // a last line without newline that does not parse, or a compressed stream that ends
  // early): that line's number. The line is skipped, the scans before it are read as
  // usual, and ReaderOptions::on_warning is told, naming the line.
  long cut_off_line = 0;
};

struct ReaderOptions {
  // Beams at or beyond this range are "no return" (valid = 0). > 0 overrides the log.
  // 0: the log's own max range (CARMEN PARAM robot_front_laser_max, ROBOTLASER1's
  // maximum_range field, MRPT maxRange, LaserScan range_max), else
  // kDefaultNoReturnRangeM.
  double max_range_m = 0.0;
  // CARMEN only: the odometry pose written with a scan is the robot's pose this many
  // seconds after the scan was taken (a laser whose data reaches the logger late, so
  // that the pose interpolated at its ipc_timestamp runs ahead of it). > 0: each scan's
  // odometry (LaserScan::odom) is the odometry of the log's scan lines interpolated
  // (linearly, the angle on the shortest arc) at ipc_timestamp - odometry_lead_s; scans
  // earlier than that in the log get the first scan's odometry. laser_offset and
  // ipc_timestamp are unchanged. 0: as written. Must be in [0, 10].
  double odometry_lead_s = 0.0;
  // Bag topics ("scan" and "/scan" are the same topic). When odom_topic is empty or not
  // in the bag, odometry comes from /tf (odom_frame -> base_frame), interpolated to each
  // scan's stamp.
  std::string scan_topic = "scan";
  std::string odom_topic = "odom";
  std::string odom_frame = "odom";
  std::string base_frame = "base_link";
  // Called, in log order, for every odometry reading that is not part of a scan (CARMEN
  // ODOM lines, MRPT CObservationOdometry, nav_msgs/Odometry, odom->base tf samples),
  // from inside Next(). May be empty.
  std::function<void(const OdometryReading&)> on_odometry;
  // Called with a warning ("FILE:LINE: what"), e.g. a log that ends in a cut-off line.
  // Empty: the warning goes to stderr as "warning: FILE:LINE: what".
  std::function<void(const std::string&)> on_warning;

  // Empty when fine, else what is wrong (naming the field and value).
  std::string Validate() const;
};

// A stream of laser scans, read incrementally: a whole file is never loaded.
class LogReaderInterface {
 public:
  virtual ~LogReaderInterface() = default;
  LogReaderInterface() = default;
  LogReaderInterface(const LogReaderInterface&) = delete;
  LogReaderInterface& operator=(const LogReaderInterface&) = delete;

  // Reads the next laser scan into *scan. Returns false at the end of the log.
  // Throws LogError on malformed input, naming file and line.
  virtual bool Next(LaserScan* scan) = 0;

  // Metadata seen so far (PARAM lines may come before the first scan).
  virtual const LogInfo& info() const = 0;
};

// Opens a log by its content and name: CARMEN (*.clf / *.log / anything else that is
// text, plain or gzip or bzip2 compressed, recognised by magic bytes), *.rawlog (MRPT,
// also gzip-compressed, also *.rawlog.gz), *.bag (ROS 1, recognised by its "#ROSBAG"
// magic). Throws LogError when the file cannot be opened or the options are invalid.
std::unique_ptr<LogReaderInterface> OpenLog(const std::string& path,
                                            const ReaderOptions& options = {});

// How many laser scans a log holds, where that is cheap to know without parsing them
// (for a progress bar's total): CARMEN counts its FLASER and ROBOTLASER1 lines (through
// the decompressor), a bag reads its index for the scan topic. -1 for a rawlog (every
// record would have to be deserialised) and whenever the count fails: bad input is the
// reader's to report.
int64_t CountScansCheaply(const std::string& path, const ReaderOptions& options = {});

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_LOG_READER_H_
