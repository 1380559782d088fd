// fogslam convert: a log (CARMEN, rawlog, bag) as a ROS 1 bag of LaserScan, Odometry and tf.
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_rbpf/options.h"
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
  std::string config_path;
  flags.AddInt("max-scans", &o.max_scans, "convert only the first M scans (0: all)");
  flags.AddString("config", &config_path,
                  "filter config whose [reader] section says how to read the log (default: "
                  "the shipped config `fogslam slam` picks from the log's header)");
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
  fogslam_ros::ConvertStats s;
  try {
    if (config_path.empty()) {
      auto probe = fogslam_io::OpenLog(o.log_path);
      fogslam_io::LaserScan first;
      probe->Next(&first);
      config_path = fogslam_rbpf::ChooseConfig(o.log_path, probe->info().header);
    }
    if (!config_path.empty()) o.reader = fogslam_rbpf::LoadReaderOptions(config_path);
    s = fogslam_ros::ConvertLogToBag(o);
  } catch (const std::exception& e) {
    std::cerr << "fogslam convert: error: " << e.what() << "\n";
    return 1;
  }
  std::printf(
      "converted %lld scans (%lld beams, %lld no return, %lld laser frame%s) over %.3f s -> %s\n",
      static_cast<long long>(s.scans), static_cast<long long>(s.beams),
      static_cast<long long>(s.no_return_beams), static_cast<long long>(s.laser_frames),
      s.laser_frames == 1 ? "" : "s", s.last_stamp_s - s.first_stamp_s, o.bag_path.c_str());
  if (!config_path.empty())
    std::printf("read as [reader] of %s says (odometry lead %.3f s, no-return range %s)\n",
                config_path.c_str(), o.reader.odometry_lead_s,
                o.reader.max_range_m > 0.0 ? (std::to_string(o.reader.max_range_m) + " m").c_str()
                                           : "the log's");
  return 0;
}

}  // namespace fogslam_cli
