#ifndef FOGSLAM_IO_LOG_READER_H_
#define FOGSLAM_IO_LOG_READER_H_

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

// What a log says about its robot, from CARMEN PARAM lines, a rawlog or a bag.
struct LogInfo {
  std::string format;              // "carmen", "rawlog" or "bag"
  Pose2D front_laser_offset;       // robot_frontlaser_offset (x only in CARMEN), base frame
  double front_laser_max_m = 0.0;  // robot_front_laser_max; 0 when the log does not say
  std::string header;              // the log's leading comment lines, for config auto-selection
};

struct ReaderOptions {
  // Beams at or beyond this range are "no return". 0: use the log's own max range
  // (PARAM robot_front_laser_max), else the scan's largest reading as CARMEN logs do.
  double max_range_m = 0.0;
  // Bag topics.
  std::string scan_topic = "scan";
  std::string odom_topic = "odom";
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

// Opens a log by its name: *.clf / *.log (CARMEN, also .gz and .bz2), *.rawlog (MRPT,
// also .gz), *.bag (ROS). Throws LogError when the file cannot be opened or the format
// is unknown.
std::unique_ptr<LogReaderInterface> OpenLog(const std::string& path,
                                            const ReaderOptions& options = {});

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_LOG_READER_H_
