// Map, pose, tf and scan conversions between the core's plain types and ROS messages.
#include "fogslam_ros/conversions.h"

#include <gtest/gtest.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_io/simulator.h"
#include "fogslam_ros/bag_writer.h"
#include "test_util.h"

namespace fogslam_ros {
namespace {

using fogslam_io::Pose2D;
using fogslam_test::TempDir;

// A 7 x 5 grid at 0.1 m from (-0.3, -0.2): a few occupied and free cells, the rest unknown.
mrpt::maps::COccupancyGridMap2D SmallGrid() {
  mrpt::maps::COccupancyGridMap2D grid(-0.3f, 0.4f, -0.2f, 0.3f, 0.1f);
  grid.setCell(0, 0, 0.05f);  // occupied (getCell is the probability of FREE)
  grid.setCell(6, 4, 0.05f);
  grid.setCell(2, 1, 0.95f);  // free
  grid.setCell(3, 1, 0.95f);
  grid.setCell(5, 3, 0.45f);  // too uncertain: unknown
  return grid;
}

TEST(OccupancyGrid, CellsAndMetadata) {
  const auto grid = SmallGrid();
  ASSERT_EQ(grid.getSizeX(), 7u);
  ASSERT_EQ(grid.getSizeY(), 5u);
  const ros::Time stamp(100, 5);
  const nav_msgs::OccupancyGrid msg = ToOccupancyGrid(grid, "map", stamp);
  EXPECT_EQ(msg.header.frame_id, "map");
  EXPECT_EQ(msg.header.stamp, stamp);
  EXPECT_EQ(msg.info.width, 7u);
  EXPECT_EQ(msg.info.height, 5u);
  EXPECT_FLOAT_EQ(msg.info.resolution, 0.1f);
  EXPECT_NEAR(msg.info.origin.position.x, -0.3, 1e-6);
  EXPECT_NEAR(msg.info.origin.position.y, -0.2, 1e-6);
  EXPECT_EQ(msg.info.origin.orientation.w, 1.0);
  ASSERT_EQ(msg.data.size(), 35u);
  int occupied = 0, free = 0, unknown = 0;
  for (int8_t v : msg.data) {
    occupied += v == 100;
    free += v == 0;
    unknown += v == -1;
  }
  EXPECT_EQ(occupied, 2);
  EXPECT_EQ(free, 2);
  EXPECT_EQ(unknown, 31);
  EXPECT_EQ(msg.data[0], 100);          // (0, 0): row-major from the (x_min, y_min) cell
  EXPECT_EQ(msg.data[4 * 7 + 6], 100);  // (6, 4)
  EXPECT_EQ(msg.data[1 * 7 + 2], 0);
  EXPECT_EQ(msg.data[3 * 7 + 5], -1);
}

// The published grid agrees cell by cell with the PGM that ~save_map writes.
TEST(OccupancyGrid, AgreesWithThePgmWriter) {
  TempDir dir;
  const auto grid = SmallGrid();
  fogslam_io::WriteMapPgmYaml(grid, dir / "map");
  const nav_msgs::OccupancyGrid msg = ToOccupancyGrid(grid, "map", ros::Time(1));
  std::ifstream pgm(dir / "map.pgm", std::ios::binary);
  std::string magic, comment;
  int w = 0, h = 0, maxval = 0;
  pgm >> magic >> std::ws;
  while (pgm.peek() == '#') std::getline(pgm, comment);  // header comment lines
  pgm >> w >> h >> maxval;
  pgm.get();
  ASSERT_EQ(magic, "P5");
  ASSERT_EQ(w, 7);
  ASSERT_EQ(h, 5);
  for (int row = 0; row < h; ++row) {
    for (int x = 0; x < w; ++x) {
      const int pixel = pgm.get();
      const int8_t v = msg.data[(h - 1 - row) * w + x];  // PGM row 0 is the top (largest y)
      const int expected = v == 100 ? 0 : v == 0 ? 254 : 205;
      EXPECT_EQ(pixel, expected) << "x " << x << " row " << row;
    }
  }
}

TEST(PoseEstimate, WeightedMeanAndCovarianceAcrossPi) {
  // Two poses either side of +-pi with equal weight: mean theta pi, not 0.
  const auto e =
      WeightedPoseEstimate({{1.0, 2.0, M_PI - 0.1}, {3.0, 2.0, -M_PI + 0.1}}, {2.0, 2.0});
  EXPECT_NEAR(e.mean.x, 2.0, 1e-12);
  EXPECT_NEAR(e.mean.y, 2.0, 1e-12);
  EXPECT_NEAR(std::fabs(e.mean.theta), M_PI, 1e-12);
  EXPECT_NEAR(e.covariance[0], 1.0, 1e-12);   // var x
  EXPECT_NEAR(e.covariance[4], 0.0, 1e-12);   // var y
  EXPECT_NEAR(e.covariance[8], 0.01, 1e-12);  // var theta
  // x and theta move together: (-1)(-0.1) and (1)(0.1) -> +0.1 ... signs depend on the
  // sign of the mean's theta; the magnitude does not.
  EXPECT_NEAR(std::fabs(e.covariance[2]), 0.1, 1e-12);
  EXPECT_EQ(e.covariance[2], e.covariance[6]);
  // Weights 3:1 pull the mean.
  const auto w = WeightedPoseEstimate({{0, 0, 0}, {4, 0, 0}}, {3, 1});
  EXPECT_NEAR(w.mean.x, 1.0, 1e-12);
  EXPECT_NEAR(w.covariance[0], 3.0, 1e-12);  // 0.75 * 1 + 0.25 * 9
  EXPECT_THROW(WeightedPoseEstimate({{0, 0, 0}}, {0.0}), std::invalid_argument);
  EXPECT_THROW(WeightedPoseEstimate({{0, 0, 0}}, {-1.0}), std::invalid_argument);
  EXPECT_THROW(WeightedPoseEstimate({{0, 0, 0}}, {1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(WeightedPoseEstimate({{0, 0, 0}}, {NAN}), std::invalid_argument);
}

TEST(PoseEstimate, SixDimensionalCovarianceLayout) {
  PoseEstimate e;
  e.mean = {1.0, -2.0, 0.5};
  e.covariance = {1, 2, 3, 2, 4, 5, 3, 5, 6};
  const auto msg = ToPoseWithCovariance(e, "map", ros::Time(7));
  EXPECT_EQ(msg.header.frame_id, "map");
  EXPECT_EQ(msg.pose.pose.position.x, 1.0);
  EXPECT_EQ(msg.pose.pose.position.y, -2.0);
  EXPECT_NEAR(ToPose2D(ToTransform({0, 0, 0.5}, "a", "b", ros::Time(1)).transform).theta, 0.5,
              1e-12);
  EXPECT_NEAR(2 * std::atan2(msg.pose.pose.orientation.z, msg.pose.pose.orientation.w), 0.5, 1e-12);
  const auto& c = msg.pose.covariance;
  EXPECT_EQ(c[0], 1);   // xx
  EXPECT_EQ(c[1], 2);   // xy
  EXPECT_EQ(c[5], 3);   // x yaw
  EXPECT_EQ(c[7], 4);   // yy
  EXPECT_EQ(c[11], 5);  // y yaw
  EXPECT_EQ(c[30], 3);  // yaw x
  EXPECT_EQ(c[35], 6);  // yaw yaw
  double rest = 0;
  for (int i : {2,  3,  4,  8,  9,  10, 12, 13, 14, 15, 16, 17, 18, 19,
                20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 32, 33, 34}) {
    rest += std::fabs(c[i]);
  }
  EXPECT_EQ(rest, 0.0);
}

TEST(MapToOdom, ComposesBackToTheMapPose) {
  // Odometry says (1, 0, 0); the filter says the robot is at (1, 1, pi/2) in the map.
  const Pose2D m2o = MapToOdom({1, 1, M_PI / 2}, {1, 0, 0});
  EXPECT_NEAR(m2o.x, 1.0, 1e-12);
  EXPECT_NEAR(m2o.y, 0.0, 1e-12);
  EXPECT_NEAR(m2o.theta, M_PI / 2, 1e-12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5, 5), a(-M_PI, M_PI);
  for (int i = 0; i < 100; ++i) {
    const Pose2D map{u(rng), u(rng), a(rng)}, odom{u(rng), u(rng), a(rng)};
    const Pose2D back = fogslam_io::Compose(MapToOdom(map, odom), odom);
    EXPECT_NEAR(back.x, map.x, 1e-9);
    EXPECT_NEAR(back.y, map.y, 1e-9);
    EXPECT_NEAR(fogslam_io::NormalizeAngle(back.theta - map.theta), 0.0, 1e-9);
  }
}

// A LaserScan message becomes the scan the bag reader makes of the same message.
TEST(LaserScanMsg, SameScanAsTheBagReader) {
  TempDir dir;
  fogslam_io::SimulatorOptions so;
  so.seed = 5;
  const auto run = fogslam_io::Simulate(so);
  fogslam_io::WriteSimulation(run, so, fogslam_io::BuildOfficeWorld(so.resolution_m), dir / "sim");
  ConvertOptions co;
  co.log_path = dir / "sim/sim.clf";
  co.bag_path = dir / "sim.bag";
  co.max_scans = 30;
  ConvertLogToBag(co);
  auto reader = fogslam_io::OpenLog(co.bag_path);
  rosbag::Bag bag(co.bag_path);
  rosbag::View view(bag, rosbag::TopicQuery("/scan"));
  int n = 0;
  for (const rosbag::MessageInstance& m : view) {
    auto msg = m.instantiate<sensor_msgs::LaserScan>();
    ASSERT_TRUE(msg);
    fogslam_io::LaserScan want;
    ASSERT_TRUE(reader->Next(&want));
    const auto got = FromLaserScanMsg(*msg, want.odom, want.laser_offset);
    EXPECT_EQ(got.ipc_timestamp, want.ipc_timestamp);
    EXPECT_EQ(got.max_range_m, want.max_range_m);
    EXPECT_EQ(got.angle_min_rad, want.angle_min_rad);
    EXPECT_EQ(got.valid, want.valid);
    ASSERT_EQ(got.ranges_m.size(), want.ranges_m.size());
    for (size_t i = 0; i < got.ranges_m.size(); ++i) {
      if (got.valid[i]) EXPECT_EQ(got.ranges_m[i], want.ranges_m[i]);
    }
    ++n;
  }
  EXPECT_EQ(n, 30);
  sensor_msgs::LaserScan bad;
  bad.ranges = {1.0f, 2.0f};
  EXPECT_THROW(FromLaserScanMsg(bad, {}, {}), std::invalid_argument);  // range_max 0
  bad.range_max = 10.0f;
  bad.range_min = 1.5f;
  const auto s = FromLaserScanMsg(bad, {}, {});
  EXPECT_EQ(s.valid, (std::vector<uint8_t>{0, 1}));  // below range_min is no return
  EXPECT_EQ(FromLaserScanMsg(bad, {}, {}, 1.5).valid, (std::vector<uint8_t>{0, 0}));
  bad.ranges = {1.0f};
  EXPECT_THROW(FromLaserScanMsg(bad, {}, {}), std::invalid_argument);
}

}  // namespace
}  // namespace fogslam_ros
