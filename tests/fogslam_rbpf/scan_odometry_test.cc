// ScanOdometry: the wheel odometry's heading corrected by matching each scan against a
// keyframe scan (coordination.h).
#include <gtest/gtest.h>

#include <cmath>

#include "fogslam_io/geometry.h"
#include "fogslam_rbpf/coordination.h"
#include "test_world.h"

namespace fogslam_rbpf {
namespace {

using fogslam_io::Pose2D;
using fogslam_rbpf_test::CastScan;
using fogslam_rbpf_test::MakeDrive;
using fogslam_rbpf_test::RoomWorld;

double HeadingError(const Pose2D& a, const Pose2D& b) {
  return std::fabs(fogslam_io::NormalizeAngle(a.theta - b.theta));
}

// The drive's odometry drifts 1 degree per metre and over-reads distance by 5 %; relative
// to the start, the laser's estimate ends the loop (about 25 m and two full turns) far
// closer to the truth than the wheels, in heading and in position.
TEST(ScanOdometryTest, FollowsTheTruthBetterThanTheWheelsOverALoop) {
  const auto drive = MakeDrive();
  FilterOptions o;
  ScanOdometry odometry(o);
  const Pose2D t0 = drive.truth.front(), w0 = drive.scans.front().odom;
  Pose2D c0, c, w, truth;
  for (size_t i = 0; i < drive.scans.size(); ++i) {
    const Pose2D corrected = odometry.Correct(drive.scans[i]);
    if (i == 0) {
      EXPECT_EQ(corrected.x, w0.x);
      EXPECT_EQ(corrected.theta, w0.theta);
      c0 = corrected;
    }
    truth = fogslam_io::Between(t0, drive.truth[i]);
    c = fogslam_io::Between(c0, corrected);
    w = fogslam_io::Between(w0, drive.scans[i].odom);
  }
  const double wheel_m = std::hypot(w.x - truth.x, w.y - truth.y);
  const double laser_m = std::hypot(c.x - truth.x, c.y - truth.y);
  EXPECT_GT(HeadingError(w, truth), 5.0 * M_PI / 180.0) << "the wheels' drift must matter";
  EXPECT_LT(HeadingError(c, truth), HeadingError(w, truth) / 3.0);
  EXPECT_GT(wheel_m, 0.5);
  EXPECT_LT(laser_m, wheel_m / 3.0);
}

// A scan the keyframe cannot explain (too few beams find a mapped cell) leaves the
// wheels' increment as it is; so does a scan with no hits at all.
TEST(ScanOdometryTest, UnexplainedScansKeepTheWheelIncrement) {
  const auto world = RoomWorld();
  FilterOptions o;
  ScanOdometry odometry(o);
  const Pose2D start{-1.0, -3.0, 0.0};
  odometry.Correct(CastScan(world, start));
  // The robot really turned 0.1 rad; the wheels say 0.3 rad, and every beam of the
  // scan reads "no return".
  auto blind = CastScan(world, {start.x, start.y, 0.1});
  for (auto& v : blind.valid) v = 0;
  blind.odom = {start.x, start.y, 0.3};
  const Pose2D c = odometry.Correct(blind);
  EXPECT_NEAR(c.theta, 0.3, 1e-12);
  // The next scan sees again; the keyframe is now the blind scan, which maps nothing,
  // so that one is not corrected either, and the one after it is matched against it.
  auto seeing = CastScan(world, {start.x, start.y, 0.15});
  seeing.odom = {start.x, start.y, 0.35};
  EXPECT_NEAR(odometry.Correct(seeing).theta, 0.35, 1e-12);
  auto next = CastScan(world, {start.x, start.y, 0.2});
  next.odom = {start.x, start.y, 0.45};  // wheels: +0.1, truth: +0.05
  EXPECT_NEAR(odometry.Correct(next).theta, 0.35 + 0.05, 0.01);
}

// The gate passes a scan early when the laser disagrees with the wheels, and the
// increment it hands the particles is still the wheels'.
TEST(ScanOdometryTest, GatePassesAScanWhenTheLaserDisagreesWithTheWheels) {
  const auto world = RoomWorld();
  FilterOptions o;  // 1 m / 0.5 rad gate
  o.scan_odometry_trigger_rad = 0.1;  // four scans of this turn, well clear of the match's error
  auto run = [&](bool scan_odometry) {
    o.scan_odometry = scan_odometry;
    MotionGate gate(o);
    Pose2D u;
    bool first = false;
    std::vector<int> passed;
    // The robot turns on the spot by 0.03 rad per scan; the wheels report nothing.
    for (int i = 0; i < 11; ++i) {
      auto scan = CastScan(world, {-1.0, -3.0, 0.03 * i});
      scan.odom = {-1.0, -3.0, 0.0};
      if (gate.Offer(scan, &u, &first)) {
        passed.push_back(i);
        EXPECT_EQ(u.theta, 0.0) << "the increment is the wheels'";
      }
    }
    return passed;
  };
  EXPECT_EQ(run(false), std::vector<int>({0}));
  // 0.1 rad of disagreement after four scans (0.12 rad), then again four later.
  EXPECT_EQ(run(true), std::vector<int>({0, 4, 8}));
}

}  // namespace
}  // namespace fogslam_rbpf
