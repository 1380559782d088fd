// fogslam convert's library: a log written as a bag reads back through fogslam_io's bag
// reader as the same scans (count, stamps, ranges, validity, odometry, laser offset).
#include "fogslam_ros/bag_writer.h"

#include <dirent.h>
#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/LaserScan.h>
#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_io/simulator.h"
#include "test_util.h"

namespace fogslam_ros {
namespace {

using fogslam_test::TempDir;

std::vector<fogslam_io::LaserScan> ReadAll(const std::string& path, int64_t max_scans = 0) {
  auto reader = fogslam_io::OpenLog(path);
  std::vector<fogslam_io::LaserScan> scans;
  fogslam_io::LaserScan scan;
  while ((max_scans == 0 || static_cast<int64_t>(scans.size()) < max_scans) &&
         reader->Next(&scan)) {
    scans.push_back(scan);
  }
  return scans;
}

std::vector<std::string> DirEntries(const std::string& dir) {
  std::vector<std::string> names;
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return names;
  while (dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (n != "." && n != "..") names.push_back(n);
  }
  closedir(d);
  return names;
}

// Everything the bag keeps exactly is compared exactly; what goes through a float
// (angles), a ros::Time (stamps, 1 ns plus the double's resolution at 1e9 s) or a
// quaternion (theta) within the stated tolerance. No-return beams are +inf or NaN in the
// bag (REP-117), so only their validity is compared.
void ExpectSameScans(const std::vector<fogslam_io::LaserScan>& log,
                     const std::vector<fogslam_io::LaserScan>& bag) {
  ASSERT_EQ(log.size(), bag.size());
  for (size_t k = 0; k < log.size(); ++k) {
    const auto& a = log[k];
    const auto& b = bag[k];
    SCOPED_TRACE("scan " + std::to_string(k) + " (" + a.source + ")");
    EXPECT_NEAR(a.ipc_timestamp, b.ipc_timestamp, 1e-6);
    EXPECT_NEAR(a.odom.x, b.odom.x, 1e-9);
    EXPECT_NEAR(a.odom.y, b.odom.y, 1e-9);
    EXPECT_NEAR(fogslam_io::NormalizeAngle(a.odom.theta - b.odom.theta), 0.0, 1e-9);
    EXPECT_NEAR(a.laser_offset.x, b.laser_offset.x, 1e-12);
    EXPECT_NEAR(a.laser_offset.y, b.laser_offset.y, 1e-12);
    EXPECT_NEAR(fogslam_io::NormalizeAngle(a.laser_offset.theta - b.laser_offset.theta), 0.0, 1e-9);
    EXPECT_NEAR(a.angle_min_rad, b.angle_min_rad, 1e-6);
    EXPECT_NEAR(a.angle_increment_rad, b.angle_increment_rad, 1e-7);
    EXPECT_EQ(static_cast<float>(a.max_range_m), static_cast<float>(b.max_range_m));
    ASSERT_EQ(a.ranges_m.size(), b.ranges_m.size());
    ASSERT_EQ(a.valid, b.valid);
    for (size_t i = 0; i < a.ranges_m.size(); ++i) {
      if (a.valid[i]) {
        EXPECT_EQ(a.ranges_m[i], b.ranges_m[i]) << "beam " << i;
      } else {
        EXPECT_FALSE(std::isfinite(b.ranges_m[i])) << "beam " << i;
      }
    }
  }
}

class BagWriterSim : public ::testing::Test {
 protected:
  void SetUp() override {
    fogslam_io::SimulatorOptions o;
    o.seed = 7;
    o.laser_offset_x_m = 0.12;
    run_ = fogslam_io::Simulate(o);
    fogslam_io::WriteSimulation(run_, o, fogslam_io::BuildOfficeWorld(o.resolution_m),
                                dir_ / "sim");
    log_ = dir_ / "sim/sim.clf";
  }
  TempDir dir_;
  fogslam_io::SimulatedRun run_;
  std::string log_;
};

TEST_F(BagWriterSim, RoundTripGivesTheSameScans) {
  ConvertOptions o;
  o.log_path = log_;
  o.bag_path = dir_ / "sim.bag";
  const ConvertStats stats = ConvertLogToBag(o);
  const auto from_log = ReadAll(log_);
  ASSERT_EQ(from_log.size(), run_.scans.size());
  EXPECT_EQ(stats.scans, static_cast<int64_t>(from_log.size()));
  EXPECT_EQ(stats.no_return_beams, static_cast<int64_t>(run_.max_range_beams));
  ASSERT_GT(stats.no_return_beams, 0);  // the sim has no-return beams to carry over
  EXPECT_EQ(stats.laser_frames, 1);
  EXPECT_NEAR(from_log.front().laser_offset.x, 0.12, 1e-12);
  ExpectSameScans(from_log, ReadAll(o.bag_path));
  // The bag reader's info: laser offset from /tf_static, range_max from the scans.
  auto reader = fogslam_io::OpenLog(o.bag_path);
  fogslam_io::LaserScan scan;
  ASSERT_TRUE(reader->Next(&scan));
  EXPECT_TRUE(reader->info().has_front_laser_offset);
  EXPECT_EQ(reader->info().max_range_source, fogslam_io::MaxRangeSource::kLog);
  EXPECT_NO_FATAL_FAILURE();
  // Nothing left next to the bag.
  std::vector<std::string> names = DirEntries(dir_.path());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"sim", "sim.bag"}));
}

TEST_F(BagWriterSim, MessagesFollowRep105AndRep117) {
  ConvertOptions o;
  o.log_path = log_;
  o.bag_path = dir_ / "sim.bag";
  o.max_scans = 20;
  ConvertLogToBag(o);
  rosbag::Bag bag(o.bag_path);
  rosbag::View view(bag);
  int scans = 0, odom = 0, tf = 0, tf_static = 0;
  for (const rosbag::MessageInstance& m : view) {
    const std::string t = m.getTopic();
    if (t == "/scan") {  // stored resolved, as rosbag record stores them
      auto msg = m.instantiate<sensor_msgs::LaserScan>();
      ASSERT_TRUE(msg);
      EXPECT_EQ(msg->header.frame_id, "laser");
      EXPECT_FLOAT_EQ(msg->range_max, 30.0f);
      EXPECT_EQ(msg->range_min, 0.0f);
      for (float r : msg->ranges) EXPECT_TRUE(r < msg->range_max || std::isinf(r)) << r;
      ++scans;
    }
    odom += t == "/odom";
    tf += t == "/tf";
    tf_static += t == "/tf_static";
  }
  EXPECT_EQ(scans, 20);
  EXPECT_EQ(odom, 20);
  EXPECT_EQ(tf, 20);
  EXPECT_EQ(tf_static, 1);
  EXPECT_EQ(view.size(), 61u);
}

TEST_F(BagWriterSim, MaxScansAndTopicsAreHonoured) {
  ConvertOptions o;
  o.log_path = log_;
  o.bag_path = dir_ / "short.bag";
  o.max_scans = 37;
  o.scan_topic = "front/scan";
  o.odom_topic = "/wheel_odom";
  EXPECT_EQ(ConvertLogToBag(o).scans, 37);
  {
    rosbag::Bag bag(o.bag_path);
    std::set<std::string> topics;
    for (const rosbag::ConnectionInfo* c : rosbag::View(bag).getConnections())
      topics.insert(c->topic);
    EXPECT_EQ(topics, (std::set<std::string>{"/front/scan", "/wheel_odom", "/tf", "/tf_static"}));
  }
  fogslam_io::ReaderOptions r;
  r.scan_topic = "front/scan";
  r.odom_topic = "wheel_odom";
  auto reader = fogslam_io::OpenLog(o.bag_path, r);
  std::vector<fogslam_io::LaserScan> back;
  fogslam_io::LaserScan scan;
  while (reader->Next(&scan)) back.push_back(scan);
  ExpectSameScans(ReadAll(log_, 37), back);
}

TEST_F(BagWriterSim, ChangingLaserOffsetGetsItsOwnFrame) {
  // A CARMEN line whose laser pose is not odom (+) stated offset keeps the offset it
  // implies; such scans must come back with that offset.
  std::ifstream in(log_);
  std::ofstream out(dir_ / "moved.clf");
  std::string line;
  int flaser = 0;
  while (std::getline(in, line)) {
    if (line.rfind("FLASER ", 0) == 0 && ++flaser > 10 && flaser <= 20) {
      // Move the laser pose (the 3 fields after the ranges) 5 cm sideways.
      std::istringstream ss(line);
      std::vector<std::string> f;
      for (std::string w; ss >> w;) f.push_back(w);
      const int n = std::stoi(f[1]);
      const double y = std::stod(f[2 + n + 1]) + 0.05;
      f[2 + n + 1] = std::to_string(y);
      line.clear();
      for (const auto& w : f) line += (line.empty() ? "" : " ") + w;
    }
    out << line << "\n";
  }
  out.close();
  ConvertOptions o;
  o.log_path = dir_ / "moved.clf";
  o.bag_path = dir_ / "moved.bag";
  o.max_scans = 40;
  const ConvertStats stats = ConvertLogToBag(o);
  const auto from_log = ReadAll(o.log_path, 40);
  EXPECT_GE(stats.laser_frames, 2);
  EXPECT_GT(std::fabs(from_log[15].laser_offset.y - from_log[5].laser_offset.y), 0.01);
  ExpectSameScans(from_log, ReadAll(o.bag_path));
}

TEST_F(BagWriterSim, ErrorLeavesNothingAndKeepsTheOldBag) {
  // A log that breaks after a few good scans.
  std::ifstream in(log_);
  std::ofstream out(dir_ / "broken.clf");
  std::string line;
  int flaser = 0;
  while (std::getline(in, line)) {
    if (line.rfind("FLASER ", 0) == 0 && ++flaser == 5) line = "FLASER 180 1.0 2.0 oops";
    out << line << "\n";
  }
  out.close();
  {
    std::ofstream old(dir_ / "out.bag");
    old << "previous";
  }
  ConvertOptions o;
  o.log_path = dir_ / "broken.clf";
  o.bag_path = dir_ / "out.bag";
  try {
    ConvertLogToBag(o);
    FAIL() << "a broken log must not convert";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("broken.clf"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fogslam_test::ReadFile(dir_ / "out.bag"), "previous");
  std::vector<std::string> names = DirEntries(dir_.path());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"broken.clf", "out.bag", "sim"}));
}

TEST(BagWriterOptions, ValidateNamesTheField) {
  ConvertOptions o;
  EXPECT_NE(o.Validate().find("log_path"), std::string::npos);
  o.log_path = "a.clf";
  o.bag_path = "a.bag";
  EXPECT_EQ(o.Validate(), "");
  o.max_scans = -1;
  EXPECT_NE(o.Validate().find("max_scans"), std::string::npos);
  o.max_scans = 0;
  o.scan_topic = "bad topic";
  EXPECT_NE(o.Validate().find("scan_topic"), std::string::npos);
  o.scan_topic = "~scan";
  EXPECT_NE(o.Validate().find("scan_topic '~scan': a private name"), std::string::npos)
      << o.Validate();
  o.scan_topic = "odom";
  EXPECT_NE(o.Validate().find("must differ"), std::string::npos);
  o.scan_topic = "scan";
  o.laser_frame = "base_link";
  EXPECT_NE(o.Validate().find("distinct"), std::string::npos);
  o.laser_frame = "";
  EXPECT_NE(o.Validate().find("laser_frame"), std::string::npos);
  EXPECT_THROW(ConvertLogToBag(o), std::invalid_argument);
}

TEST(BagWriterIntel, FirstScansRoundTrip) {
  FOGSLAM_REQUIRE_DATASET(intel, "intel.clf.gz");
  TempDir dir;
  ConvertOptions o;
  o.log_path = intel;
  o.bag_path = dir / "intel.bag";
  o.max_scans = 400;
  const ConvertStats stats = ConvertLogToBag(o);
  EXPECT_EQ(stats.scans, 400);
  EXPECT_GT(stats.no_return_beams, 0);
  ExpectSameScans(ReadAll(intel, 400), ReadAll(o.bag_path));
}

}  // namespace
}  // namespace fogslam_ros
