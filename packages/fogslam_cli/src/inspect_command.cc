// fogslam inspect: reads a log end to end and prints what it holds.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_io/stats_writer.h"

namespace fogslam_cli {

int RunInspect(int argc, char** argv, int first) {
  std::string log;
  bool json = false;
  double max_range_m = 0.0;
  std::string scan_topic = "scan";
  std::string odom_topic = "odom";
  FlagParser parser("fogslam inspect",
                    "read a log (CARMEN .clf[.gz|.bz2], MRPT .rawlog[.gz], ROS .bag) end to end "
                    "and print what it holds");
  parser.AddString("log", &log, "the log file", /*required=*/true);
  parser.AddBool("json", &json, "print one JSON object instead of text");
  parser.AddDouble("max-range", &max_range_m,
                   "no-return threshold in metres; 0: the log's own, else 50");
  parser.AddString("scan-topic", &scan_topic, "bags: sensor_msgs/LaserScan topic");
  parser.AddString("odom-topic", &odom_topic,
                   "bags: nav_msgs/Odometry topic (else /tf odom->base_link)");
  if (auto exit_code = ParseOrExit(parser, argc, argv, first)) return *exit_code;

  fogslam_io::ReaderOptions options;
  options.max_range_m = max_range_m;
  options.scan_topic = scan_topic;
  options.odom_topic = odom_topic;
  const std::string problem = options.Validate();
  if (!problem.empty()) {
    std::cerr << "fogslam inspect: --max-range/--scan-topic: " << problem << "\n";
    return 2;
  }

  const auto start = std::chrono::steady_clock::now();
  auto reader = fogslam_io::OpenLog(log, options);
  fogslam_io::LaserScan scan;
  long scans = 0;
  long beams = 0;
  long no_returns = 0;
  size_t min_beams = std::numeric_limits<size_t>::max();
  size_t max_beams = 0;
  double range_min = std::numeric_limits<double>::infinity();
  double range_max = -std::numeric_limits<double>::infinity();  // over all readings
  double hit_max = -std::numeric_limits<double>::infinity();    // over valid ones
  double t_first = 0.0;
  double t_last = 0.0;
  double scan_max_range_min = std::numeric_limits<double>::infinity();
  double scan_max_range_max = 0.0;
  fogslam_io::Pose2D first_offset;
  bool offset_constant = true;
  while (reader->Next(&scan)) {
    if (scans == 0) {
      t_first = scan.ipc_timestamp;
      first_offset = scan.laser_offset;
    } else if (scan.laser_offset.x != first_offset.x || scan.laser_offset.y != first_offset.y ||
               scan.laser_offset.theta != first_offset.theta) {
      offset_constant = false;
    }
    t_last = scan.ipc_timestamp;
    ++scans;
    const size_t n = scan.ranges_m.size();
    beams += static_cast<long>(n);
    min_beams = std::min(min_beams, n);
    max_beams = std::max(max_beams, n);
    scan_max_range_min = std::min(scan_max_range_min, scan.max_range_m);
    scan_max_range_max = std::max(scan_max_range_max, scan.max_range_m);
    for (size_t i = 0; i < n; ++i) {
      const double r = scan.ranges_m[i];
      if (std::isfinite(r)) {
        range_min = std::min(range_min, r);
        range_max = std::max(range_max, r);
      }
      if (scan.valid[i]) {
        hit_max = std::max(hit_max, r);
      } else {
        ++no_returns;
      }
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const fogslam_io::LogInfo& info = reader->info();
  if (scans == 0) {
    min_beams = 0;
    range_min = range_max = hit_max = 0.0;
    scan_max_range_min = scan_max_range_max = 0.0;
  }
  if (!std::isfinite(hit_max)) hit_max = 0.0;
  const double fov_deg =
      scans > 0 ? scan.angle_increment_rad * (scan.ranges_m.size() - 1) * 180.0 / M_PI : 0.0;

  if (json) {
    fogslam_io::JsonObject offset;
    offset.Add("x", first_offset.x).Add("y", first_offset.y).Add("theta", first_offset.theta);
    fogslam_io::JsonObject out;
    out.Add("log", log)
        .Add("format", info.format)
        .Add("scans", scans)
        .Add("beams_total", beams)
        .Add("beams_min", min_beams)
        .Add("beams_max", max_beams)
        .Add("fov_deg", fov_deg)
        .Add("range_min_m", static_cast<float>(range_min))
        .Add("range_max_m", static_cast<float>(range_max))
        .Add("hit_range_max_m", static_cast<float>(hit_max))
        .Add("no_returns", no_returns)
        .Add("max_range_m", scan_max_range_max)
        .Add("max_range_source", fogslam_io::ToString(info.max_range_source))
        .Add("front_laser_max_m", info.front_laser_max_m)
        .Add("t_first", t_first)
        .Add("t_last", t_last)
        .Add("duration_s", t_last - t_first)
        .Add("laser_offset", offset)
        .Add("laser_offset_constant", offset_constant)
        .Add("laser_pose_mismatches", info.laser_pose_mismatches)
        .Add("odometry_readings", info.odometry_readings)
        .Add("odometry_reversals", info.odometry_reversals)
        .Add("header", info.header)
        .Add("read_s", seconds);
    std::cout << out.str() << "\n";
    return 0;
  }
  std::cout << std::fixed;
  std::cout << "log:              " << log << "\n"
            << "format:           " << info.format << "\n"
            << "scans:            " << scans << "\n"
            << "beams per scan:   " << min_beams;
  if (max_beams != min_beams) std::cout << ".." << max_beams;
  std::cout << std::setprecision(2) << "  (field of view " << fov_deg << " deg)\n"
            << "beams total:      " << beams << "\n"
            << std::setprecision(3) << "range min/max:    " << range_min << " / " << range_max
            << " m (largest hit " << hit_max << " m)\n"
            << "no-return:        " << no_returns << " readings (" << std::setprecision(2)
            << (beams > 0 ? 100.0 * no_returns / beams : 0.0) << " %) at or beyond "
            << std::setprecision(3) << scan_max_range_min;
  if (scan_max_range_max != scan_max_range_min) std::cout << ".." << scan_max_range_max;
  std::cout << " m (from " << fogslam_io::ToString(info.max_range_source) << ")\n";
  if (info.front_laser_max_m > 0.0) {
    std::cout << "log's laser max:  " << info.front_laser_max_m << " m\n";
  }
  std::cout << std::setprecision(6) << "time span:        " << t_first << " .. " << t_last << " ("
            << std::setprecision(3) << (t_last - t_first) << " s)\n"
            << std::setprecision(4) << "laser offset:     x " << first_offset.x << " y "
            << first_offset.y << " theta " << first_offset.theta << " (base frame"
            << (offset_constant ? "" : ", varies between scans")
            << (info.has_front_laser_offset ? ", stated by the log" : "") << ")\n"
            << "odometry:         " << info.odometry_readings << " separate readings\n";
  if (info.laser_pose_mismatches > 0) {
    std::cout << "warning:          " << info.laser_pose_mismatches
              << " scans' laser pose is not odometry (+) the stated laser offset\n";
  }
  if (info.odometry_reversals > 0) {
    std::cout << "odometry sign:    " << info.odometry_reversals
              << " steps taken while reversing were written as forward; read as backwards\n";
  }
  std::cout << std::setprecision(3) << "read time:        " << seconds << " s\n";
  return 0;
}

}  // namespace fogslam_cli
