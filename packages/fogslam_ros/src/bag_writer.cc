#include "fogslam_ros/bag_writer.h"

#include <geometry_msgs/TransformStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/names.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>
#include <sys/stat.h>
#include <tf2_msgs/TFMessage.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <vector>

#include "fogslam_io/log_reader.h"
#include "fogslam_ros/conversions.h"

namespace fogslam_ros {
namespace {

bool SamePose(const fogslam_io::Pose2D& a, const fogslam_io::Pose2D& b) {
  return a.x == b.x && a.y == b.y && a.theta == b.theta;
}

std::string CheckTopic(const char* field, const std::string& name) {
  std::string why;
  if (name.empty()) return std::string(field) + " must not be empty";
  if (!ros::names::validate(name, why)) {
    return std::string(field) + " '" + name + "' is not a valid ROS name: " + why;
  }
  if (name[0] == '~')
    return std::string(field) + " '" + name + "': a private name has no node to resolve it in a bag";
  return "";
}

// Removes the temporary bag unless Release() was called.
class TempFile {
 public:
  explicit TempFile(std::string path) : path_(std::move(path)) {}
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  const std::string& path() const { return path_; }
  void Release() { path_.clear(); }

 private:
  std::string path_;
};

}  // namespace

std::string ConvertOptions::Validate() const {
  if (log_path.empty()) return "log_path must not be empty";
  if (bag_path.empty()) return "bag_path must not be empty";
  if (bag_path == log_path) return "bag_path must differ from log_path ('" + log_path + "')";
  if (max_scans < 0) return "max_scans must be >= 0, got " + std::to_string(max_scans);
  for (const auto& [field, name] :
       {std::pair<const char*, const std::string*>{"scan_topic", &scan_topic},
        {"odom_topic", &odom_topic}}) {
    if (std::string e = CheckTopic(field, *name); !e.empty()) return e;
  }
  if (scan_topic == odom_topic || ros::names::clean("/" + scan_topic) == "/tf" ||
      ros::names::clean("/" + odom_topic) == "/tf" ||
      ros::names::clean("/" + scan_topic) == "/tf_static" ||
      ros::names::clean("/" + odom_topic) == "/tf_static") {
    return "scan_topic '" + scan_topic + "' and odom_topic '" + odom_topic +
           "' must differ from each other and from /tf, /tf_static";
  }
  for (const auto& [field, name] :
       {std::pair<const char*, const std::string*>{"odom_frame", &odom_frame},
        {"base_frame", &base_frame},
        {"laser_frame", &laser_frame}}) {
    if (name->empty() || name->find_first_of(" \t\n/") != std::string::npos) {
      return std::string(field) + " '" + *name +
             "' must be a non-empty frame name without '/' or spaces";
    }
  }
  if (odom_frame == base_frame || base_frame == laser_frame || odom_frame == laser_frame) {
    return "odom_frame, base_frame and laser_frame must be distinct (got '" + odom_frame + "', '" +
           base_frame + "', '" + laser_frame + "')";
  }
  return "";
}

ConvertStats ConvertLogToBag(const ConvertOptions& options) {
  if (const std::string e = options.Validate(); !e.empty()) {
    throw std::invalid_argument("convert options: " + e);
  }
  auto log = fogslam_io::OpenLog(options.log_path, options.reader);

  std::string pattern = options.bag_path + ".partial-XXXXXX";
  std::vector<char> name(pattern.begin(), pattern.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    throw std::runtime_error(
        options.bag_path + ": cannot create a temporary file next to it: " + std::strerror(errno));
  }
  TempFile temp(name.data());
  // mkstemp creates the file 0600; the bag gets the mode a plain create would give.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  ::close(fd);

  ConvertStats stats;
  rosbag::Bag bag;
  try {
    bag.open(temp.path(), rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    throw std::runtime_error(options.bag_path + ": cannot write bag: " + e.what());
  }
  // Written resolved in the root namespace, as `rosbag record` writes them ("scan" is
  // stored as "/scan"), so that tools filtering a bag by topic find them.
  const std::string odom_topic = ros::names::clean("/" + options.odom_topic);
  const std::string scan_topic = ros::names::clean("/" + options.scan_topic);
  // Record times are strictly increasing in write order (stamp, or 1 ns after the
  // previous message when that is later), so a reader sees the messages exactly in the
  // order written even where stamps tie or go back. Header stamps are the log's.
  ros::Time last_record;
  bool any_record = false;
  auto record_time = [&](const ros::Time& stamp) {
    ros::Time t = stamp;
    if (any_record && t <= last_record) t = last_record + ros::Duration(0, 1);
    last_record = t;
    any_record = true;
    return t;
  };
  std::vector<fogslam_io::Pose2D> offsets;  // index k -> frame laser_frame[_k]
  fogslam_io::LaserScan scan;
  while ((options.max_scans == 0 || stats.scans < options.max_scans) && log->Next(&scan)) {
    ros::Time stamp;
    try {
      stamp = ros::Time(scan.ipc_timestamp);
    } catch (const std::exception& e) {
      throw std::runtime_error(scan.source + ": ipc_timestamp " +
                               std::to_string(scan.ipc_timestamp) +
                               " is not a ROS time: " + e.what());
    }
    size_t frame_index = offsets.size();
    for (size_t k = 0; k < offsets.size(); ++k) {
      if (SamePose(offsets[k], scan.laser_offset)) frame_index = k;
    }
    const std::string laser_frame = frame_index == 0
                                        ? options.laser_frame
                                        : options.laser_frame + "_" + std::to_string(frame_index);
    try {
      if (frame_index == offsets.size()) {
        offsets.push_back(scan.laser_offset);
        tf2_msgs::TFMessage tf_static;
        tf_static.transforms.push_back(
            ToTransform(scan.laser_offset, options.base_frame, laser_frame, stamp));
        bag.write("/tf_static", record_time(stamp), tf_static);
      }
      nav_msgs::Odometry odom;
      odom.header.stamp = stamp;
      odom.header.frame_id = options.odom_frame;
      odom.child_frame_id = options.base_frame;
      odom.pose.pose.position.x = scan.odom.x;
      odom.pose.pose.position.y = scan.odom.y;
      odom.pose.pose.orientation = YawToQuaternion(scan.odom.theta);
      bag.write(odom_topic, record_time(stamp), odom);
      tf2_msgs::TFMessage tf;
      tf.transforms.push_back(
          ToTransform(scan.odom, options.odom_frame, options.base_frame, stamp));
      bag.write("/tf", record_time(stamp), tf);

      sensor_msgs::LaserScan msg;
      msg.header.seq = static_cast<uint32_t>(stats.scans);
      msg.header.stamp = stamp;
      msg.header.frame_id = laser_frame;
      const size_t n = scan.ranges_m.size();
      msg.angle_min = static_cast<float>(scan.angle_min_rad);
      msg.angle_increment = static_cast<float>(scan.angle_increment_rad);
      msg.angle_max = static_cast<float>(scan.angle_min_rad +
                                         scan.angle_increment_rad * static_cast<double>(n - 1));
      msg.range_min = 0.0f;
      // The readers count a beam as a hit when r < float(max_range_m): the same float.
      msg.range_max = static_cast<float>(scan.max_range_m);
      msg.ranges.resize(n);
      for (size_t i = 0; i < n; ++i) {
        const float r = scan.ranges_m[i];
        if (scan.valid[i]) {
          msg.ranges[i] = r;
        } else {
          ++stats.no_return_beams;
          msg.ranges[i] = (std::isfinite(r) && r >= msg.range_max)
                              ? std::numeric_limits<float>::infinity()
                              : std::numeric_limits<float>::quiet_NaN();
        }
      }
      bag.write(scan_topic, record_time(stamp), msg);
    } catch (const rosbag::BagException& e) {
      throw std::runtime_error(options.bag_path + ": cannot write bag: " + e.what());
    }
    if (stats.scans == 0) stats.first_stamp_s = stamp.toSec();
    stats.last_stamp_s = stamp.toSec();
    ++stats.scans;
    stats.beams += static_cast<int64_t>(scan.ranges_m.size());
  }
  if (stats.scans == 0) throw std::runtime_error(options.log_path + ": no laser scans in the log");
  try {
    bag.close();
  } catch (const std::exception& e) {
    throw std::runtime_error(options.bag_path + ": cannot write bag: " + e.what());
  }
  if (std::rename(temp.path().c_str(), options.bag_path.c_str()) != 0) {
    throw std::runtime_error(options.bag_path + ": cannot rename " + temp.path() +
                             " to it: " + std::strerror(errno));
  }
  temp.Release();
  stats.laser_frames = static_cast<int64_t>(offsets.size());
  return stats;
}

}  // namespace fogslam_ros
