// fogslam convert: a log (CARMEN, rawlog, bag) as a ROS 1 bag of LaserScan, Odometry and tf.
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_ros/bag_writer.h"

namespace fogslam_cli {

int RunConvert(int argc, char** argv, int first) {
  fogslam_ros::ConvertOptions o;
  FlagParser flags(
      "fogslam convert",
      "Writes a log as a ROS 1 bag (REP-105 frames): per scan a sensor_msgs/LaserScan (no-return "
      "beams as +inf per REP-117, range_max = the no-return threshold), a nav_msgs/Odometry and "
      "the odom->base_link tf at the scan's stamp (ipc_timestamp), and base_link->laser on "
      "/tf_static from the laser offset. The bag is written to a temporary name and renamed.");
  flags.AddString("log", &o.log_path, "input log (.clf/.log, .gz/.bz2, .rawlog, .bag)", true);
  flags.AddString("bag", &o.bag_path, "output bag (replaced)", true);
  flags.AddInt("max-scans", &o.max_scans, "convert only the first M scans (0: all)");
  flags.AddString("scan-topic", &o.scan_topic, "LaserScan topic");
  flags.AddString("odom-topic", &o.odom_topic, "Odometry topic");
  flags.AddString("odom-frame", &o.odom_frame, "odometry frame");
  flags.AddString("base-frame", &o.base_frame, "robot base frame");
  flags.AddString("laser-frame", &o.laser_frame, "laser frame");
  if (auto code = ParseOrExit(flags, argc, argv, first)) return *code;
  if (const std::string err = o.Validate(); !err.empty()) {
    std::cerr << "fogslam convert: error: " << err << "\n";
    return 2;
  }
  const fogslam_ros::ConvertStats s = fogslam_ros::ConvertLogToBag(o);
  std::printf(
      "converted %lld scans (%lld beams, %lld no return, %lld laser frame%s) over %.3f s -> %s\n",
      static_cast<long long>(s.scans), static_cast<long long>(s.beams),
      static_cast<long long>(s.no_return_beams), static_cast<long long>(s.laser_frames),
      s.laser_frames == 1 ? "" : "s", s.last_stamp_s - s.first_stamp_s, o.bag_path.c_str());
  return 0;
}

}  // namespace fogslam_cli
