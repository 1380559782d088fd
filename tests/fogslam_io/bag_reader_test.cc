// ROS bag reader: bags written here with the rosbag API, odometry from nav_msgs/Odometry
// or from /tf, interpolated to the scan stamps.
#include <geometry_msgs/TransformStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <sensor_msgs/LaserScan.h>
#include <tf2_msgs/TFMessage.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::TempDir;

std::vector<LaserScan> ReadAll(const std::string& path, const ReaderOptions& options = {},
                               LogInfo* info = nullptr) {
  auto reader = OpenLog(path, options);
  std::vector<LaserScan> scans;
  LaserScan scan;
  while (reader->Next(&scan)) scans.push_back(scan);
  if (info != nullptr) *info = reader->info();
  return scans;
}

geometry_msgs::Quaternion YawQuaternion(double yaw) {
  geometry_msgs::Quaternion q;
  q.z = std::sin(yaw / 2);
  q.w = std::cos(yaw / 2);
  return q;
}

// The robot drives x = t, y = 0.5 t, theta = 0.2 t (odom frame): linear in t, so linear
// interpolation between samples is exact.
Pose2D Truth(double t) { return Pose2D{t, 0.5 * t, NormalizeAngle(0.2 * t)}; }

constexpr double kStart = 100.0;
constexpr int kScans = 30;
constexpr double kScanPeriod = 0.1;
constexpr double kOdomPeriod = 0.045;  // never on a scan stamp

sensor_msgs::LaserScan MakeScan(int k) {
  sensor_msgs::LaserScan scan;
  scan.header.stamp = ros::Time(kStart + 0.0123 + k * kScanPeriod);
  scan.header.frame_id = "laser";
  scan.header.seq = k;
  scan.angle_min = -M_PI / 2;
  scan.angle_increment = M_PI / 180;
  scan.angle_max = scan.angle_min + 179 * scan.angle_increment;
  scan.range_min = 0.1f;
  scan.range_max = 30.0f;
  for (int i = 0; i < 180; ++i) scan.ranges.push_back(1.0f + 0.01f * i + 0.1f * k);
  scan.ranges[10] = 30.0f;                                   // at range_max
  scan.ranges[11] = std::numeric_limits<float>::infinity();  // REP-117 no return
  scan.ranges[12] = std::numeric_limits<float>::quiet_NaN();
  scan.ranges[13] = 0.05f;  // below range_min
  return scan;
}

// Writes scans on /scan (bag time = stamp) and odometry samples either as
// nav_msgs/Odometry on /odom or as /tf odom->base_link, plus /tf_static base->laser.
// `scan_delay_s`: scans are recorded that long after their stamp (a driver's latency),
// so several later odometry samples come first in the bag.
void WriteBag(const std::string& path, bool use_tf, const std::string& scan_topic = "/scan",
              double scan_delay_s = 0.0) {
  rosbag::Bag bag;
  bag.open(path, rosbag::bagmode::Write);
  tf2_msgs::TFMessage statics;
  geometry_msgs::TransformStamped laser;
  laser.header.stamp = ros::Time(kStart);
  laser.header.frame_id = "base_link";
  laser.child_frame_id = "laser";
  laser.transform.translation.x = 0.12;
  laser.transform.translation.y = -0.03;
  laser.transform.rotation = YawQuaternion(0.05);
  statics.transforms.push_back(laser);
  bag.write("/tf_static", ros::Time(kStart), statics);
  // Odometry from before the first scan to past the last, and messages written in
  // time order so that each scan is read before the sample after it.
  int k = 0;
  for (int j = 0;; ++j) {
    const double t = kStart + j * kOdomPeriod;
    while (k < kScans && kStart + 0.0123 + k * kScanPeriod + scan_delay_s < t) {
      const auto scan = MakeScan(k);
      bag.write(scan_topic, scan.header.stamp + ros::Duration(scan_delay_s), scan);
      ++k;
    }
    if (k == kScans && t > kStart + kScans * kScanPeriod + scan_delay_s + 0.1) break;
    const Pose2D p = Truth(t);
    if (use_tf) {
      tf2_msgs::TFMessage tf;
      geometry_msgs::TransformStamped odom;
      odom.header.stamp = ros::Time(t);
      odom.header.frame_id = "odom";
      odom.child_frame_id = "base_link";
      odom.transform.translation.x = p.x;
      odom.transform.translation.y = p.y;
      odom.transform.rotation = YawQuaternion(p.theta);
      tf.transforms.push_back(odom);
      bag.write("/tf", ros::Time(t), tf);
    } else {
      nav_msgs::Odometry odom;
      odom.header.stamp = ros::Time(t);
      odom.header.frame_id = "odom";
      odom.child_frame_id = "base_link";
      odom.pose.pose.position.x = p.x;
      odom.pose.pose.position.y = p.y;
      odom.pose.pose.orientation = YawQuaternion(p.theta);
      bag.write("/odom", ros::Time(t), odom);
    }
  }
  bag.close();
}

void ExpectScansMatchTruth(const std::vector<LaserScan>& scans) {
  ASSERT_EQ(scans.size(), static_cast<size_t>(kScans));
  for (int k = 0; k < kScans; ++k) {
    SCOPED_TRACE("scan " + std::to_string(k));
    const LaserScan& s = scans[k];
    const sensor_msgs::LaserScan msg = MakeScan(k);
    EXPECT_NEAR(s.ipc_timestamp, msg.header.stamp.toSec(), 1e-9);
    const Pose2D truth = Truth(s.ipc_timestamp);
    EXPECT_NEAR(s.odom.x, truth.x, 1e-6);
    EXPECT_NEAR(s.odom.y, truth.y, 1e-6);
    EXPECT_NEAR(NormalizeAngle(s.odom.theta - truth.theta), 0.0, 1e-6);
    EXPECT_NEAR(s.laser_offset.x, 0.12, 1e-9);
    EXPECT_NEAR(s.laser_offset.y, -0.03, 1e-9);
    EXPECT_NEAR(s.laser_offset.theta, 0.05, 1e-9);
    EXPECT_FLOAT_EQ(static_cast<float>(s.angle_min_rad), msg.angle_min);
    EXPECT_FLOAT_EQ(static_cast<float>(s.angle_increment_rad), msg.angle_increment);
    EXPECT_EQ(s.max_range_m, 30.0);
    ASSERT_EQ(s.ranges_m.size(), 180u);
    EXPECT_EQ(s.ranges_m[5], msg.ranges[5]);
    for (int i = 0; i < 180; ++i) EXPECT_EQ(s.valid[i], (i >= 10 && i <= 13) ? 0 : 1) << i;
    EXPECT_TRUE(std::isinf(s.ranges_m[11]));  // kept, marked
  }
}

TEST(BagReader, OdometryTopicInterpolatedToScanStamps) {
  TempDir dir;
  const std::string path = dir / "odom.bag";
  WriteBag(path, /*use_tf=*/false);
  std::vector<OdometryReading> odometry;
  ReaderOptions options;
  options.on_odometry = [&](const OdometryReading& r) { odometry.push_back(r); };
  LogInfo info;
  const auto scans = ReadAll(path, options, &info);
  ExpectScansMatchTruth(scans);
  EXPECT_EQ(info.format, "bag");
  EXPECT_EQ(info.front_laser_max_m, 30.0);
  EXPECT_TRUE(info.has_front_laser_offset);
  EXPECT_GT(odometry.size(), 60u);
  EXPECT_EQ(info.odometry_readings, static_cast<long>(odometry.size()));
  EXPECT_EQ(info.max_range_source, MaxRangeSource::kLog);
}

TEST(BagReader, TfOdometryInterpolatedToScanStamps) {
  TempDir dir;
  const std::string path = dir / "tf.bag";
  WriteBag(path, /*use_tf=*/true, "scan");  // topic without the leading slash
  ExpectScansMatchTruth(ReadAll(path));
}

TEST(BagReader, LateScansStillInterpolated) {
  TempDir dir;
  const std::string path = dir / "late.bag";
  WriteBag(path, /*use_tf=*/false, "/scan", /*scan_delay_s=*/0.8);
  ExpectScansMatchTruth(ReadAll(path));
}

TEST(BagReader, MaxRangeOptionAndTopicErrors) {
  TempDir dir;
  const std::string path = dir / "odom.bag";
  WriteBag(path, false);
  ReaderOptions options;
  options.max_range_m = 1.5;
  const auto scans = ReadAll(path, options);
  ASSERT_FALSE(scans.empty());
  EXPECT_EQ(scans[0].max_range_m, 1.5);
  EXPECT_EQ(scans[0].valid[0], 1);   // 1.00 m
  EXPECT_EQ(scans[0].valid[60], 0);  // 1.60 m
  ReaderOptions wrong;
  wrong.scan_topic = "/base_scan";
  try {
    OpenLog(path, wrong);
    ADD_FAILURE() << "no LogError";
  } catch (const LogError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find("/base_scan"), std::string::npos) << e.what();
  }
  // With neither the odometry topic nor /tf there is no odometry: an error.
  ReaderOptions no_odom;
  no_odom.odom_topic = "/wheel_odom";
  EXPECT_THROW(OpenLog(path, no_odom), LogError);
}

TEST(BagReader, InspectReadsABag) {
  TempDir dir;
  const std::string path = dir / "odom.bag";
  WriteBag(path, false);
  const auto r = fogslam_test::RunFogslam("inspect --json --log '" + path + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"format\":\"bag\",\"scans\":30,"), std::string::npos) << r.output;
  // 4 no-return beams per scan (at range_max, inf, nan, below range_min).
  EXPECT_NE(r.output.find("\"no_returns\":120,"), std::string::npos) << r.output;
}

// A record length that runs past the end of the file (a corrupt or hostile bag) is an
// error naming the byte, before rosbag allocates what the length says.
TEST(BagReader, CorruptRecordLengthsAreErrorsNamingTheByte) {
  TempDir dir;
  const std::string path = dir / "odom.bag";
  WriteBag(path, false);
  std::string bytes = fogslam_test::ReadFile(path);
  ASSERT_GT(bytes.size(), 4200u);
  // The record after the bag header record (at byte 13: header length, header, data
  // length, data) gets a header length of ~2 GB (little-endian, top byte 0x7f).
  const auto u32 = [&](size_t at) {
    return uint32_t{static_cast<unsigned char>(bytes[at])} |
           uint32_t{static_cast<unsigned char>(bytes[at + 1])} << 8 |
           uint32_t{static_cast<unsigned char>(bytes[at + 2])} << 16 |
           uint32_t{static_cast<unsigned char>(bytes[at + 3])} << 24;
  };
  const size_t data_at = 13 + 4 + u32(13);
  const size_t second = data_at + 4 + u32(data_at);
  ASSERT_LT(second + 4, bytes.size());
  const std::string corrupt = dir / "corrupt.bag";
  bytes[second + 3] = static_cast<char>(0x7f);
  {
    std::ofstream out(corrupt, std::ios::binary);
    out << bytes;
  }
  try {
    OpenLog(corrupt);
    ADD_FAILURE() << "no error";
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt bag record at byte " + std::to_string(second) +
                                         ": header length"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("runs past the end"), std::string::npos) << e.what();
  }
}

TEST(BagReader, NotABag) {
  TempDir dir;
  const std::string path = dir / "fake.bag";
  {
    std::ofstream out(path);
    out << "hello\n";
  }
  EXPECT_THROW(OpenLog(path), LogError);
}

}  // namespace
}  // namespace fogslam_io
