#include "fogslam_io/map_merge.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace fogslam_io {
namespace {

// A 4 m x 4 m grid at 0.1 m, unobserved but for a free disc of radius 1 m around the
// origin and one occupied cell at (x, y). MRPT stores a cell's probability of being free.
mrpt::maps::COccupancyGridMap2D Grid(double x, double y) {
  mrpt::maps::COccupancyGridMap2D g(-2.0f, 2.0f, -2.0f, 2.0f, 0.1f);
  for (unsigned cy = 0; cy < g.getSizeY(); ++cy)
    for (unsigned cx = 0; cx < g.getSizeX(); ++cx)
      if (std::hypot(g.idx2x(cx), g.idx2y(cy)) < 1.0) g.setCell(cx, cy, 0.9f);
  g.setCell(g.x2idx(x), g.y2idx(y), 0.05f);
  return g;
}

CellClass At(const mrpt::maps::COccupancyGridMap2D& g, double x, double y) {
  return ClassifyCell(g.getCell(g.x2idx(x), g.y2idx(y)));
}

TEST(MergeGrids, OneGridWhereItIsIsItself) {
  const auto g = Grid(1.55, 0.05);
  mrpt::maps::COccupancyGridMap2D merged;
  MergeGrids({{&g, {0.0, 0.0, 0.0}, {}}}, &merged);
  ASSERT_EQ(merged.getSizeX(), g.getSizeX());
  ASSERT_EQ(merged.getSizeY(), g.getSizeY());
  for (unsigned cy = 0; cy < g.getSizeY(); ++cy)
    for (unsigned cx = 0; cx < g.getSizeX(); ++cx)
      ASSERT_EQ(ClassifyCell(merged.getCell(cx, cy)), ClassifyCell(g.getCell(cx, cy)))
          << cx << " " << cy;
}

TEST(MergeGrids, AGridIsPlacedAtItsPose) {
  const auto g = Grid(1.55, 0.05);
  mrpt::maps::COccupancyGridMap2D merged;
  // Its frame turned a quarter turn and moved 10 m along x: (1.55, 0.05) lands at
  // (10 - 0.05, 1.55).
  MergeGrids({{&g, {10.0, 0.0, M_PI / 2}, {}}}, &merged);
  EXPECT_EQ(At(merged, 9.95, 1.55), CellClass::kOccupied);
  EXPECT_EQ(At(merged, 10.0, 0.0), CellClass::kFree);
  EXPECT_EQ(At(merged, 11.5, 1.5), CellClass::kUnknown);
  EXPECT_NEAR(merged.getXMin(), 8.0, 0.11);
  EXPECT_NEAR(merged.getXMax(), 12.0, 0.11);
}

// Independent evidence: where two maps agree it is kept, where one map alone has seen a
// cell it is that map's, and an occupied cell against a free one of the same strength is
// unknown again.
TEST(MergeGrids, EvidenceCombines) {
  const auto a = Grid(1.55, 0.05), b = Grid(-1.55, 0.05);
  mrpt::maps::COccupancyGridMap2D merged;
  MergeGrids({{&a, {0.0, 0.0, 0.0}, {}}, {&b, {0.0, 0.0, 0.0}, {}}}, &merged);
  EXPECT_EQ(At(merged, 1.55, 0.05), CellClass::kOccupied);   // only a has seen it
  EXPECT_EQ(At(merged, -1.55, 0.05), CellClass::kOccupied);  // only b
  EXPECT_EQ(At(merged, 0.3, 0.3), CellClass::kFree);         // both free
  mrpt::maps::COccupancyGridMap2D c(-2.0f, 2.0f, -2.0f, 2.0f, 0.1f), d = c;
  c.setCell(c.x2idx(0.55), c.y2idx(0.55), 0.1f);  // occupied, 0.9
  d.setCell(d.x2idx(0.55), d.y2idx(0.55), 0.9f);  // free, 0.9
  MergeGrids({{&c, {0.0, 0.0, 0.0}, {}}, {&d, {0.0, 0.0, 0.0}, {}}}, &merged);
  EXPECT_NEAR(merged.getCell(merged.x2idx(0.55), merged.y2idx(0.55)), 0.5f, 0.02f);
}

TEST(MergeGrids, TrajectoriesArePlacedToo) {
  const auto g = Grid(1.55, 0.05);
  const auto placed = PlacedTrajectories({{&g, {1.0, 2.0, M_PI}, {{5.0, {1.0, 0.0, 0.0}}}}});
  ASSERT_EQ(placed.size(), 1u);
  ASSERT_EQ(placed[0].size(), 1u);
  EXPECT_NEAR(placed[0][0].pose.x, 0.0, 1e-12);
  EXPECT_NEAR(placed[0][0].pose.y, 2.0, 1e-12);
  EXPECT_DOUBLE_EQ(placed[0][0].ipc_timestamp, 5.0);
}

TEST(MergeGrids, TheMapFrameFromTheFirstPose) {
  // First pose (1, 0, pi/2) in its map frame, (5, 5, 0) in the common frame: its map
  // frame's origin lies at (5, 5) + R(-pi/2) (-1, 0) = (5, 6), turned -pi/2.
  const Pose2D f = MapFramePose({5.0, 5.0, 0.0}, {1.0, 0.0, M_PI / 2});
  EXPECT_NEAR(f.x, 5.0, 1e-12);
  EXPECT_NEAR(f.y, 6.0, 1e-12);
  EXPECT_NEAR(f.theta, -M_PI / 2, 1e-12);
}

TEST(MergeGrids, BadInputIsNamed) {
  mrpt::maps::COccupancyGridMap2D merged;
  EXPECT_THROW(MergeGrids({}, &merged), std::invalid_argument);
  const auto g = Grid(1.55, 0.05);
  try {
    MergeGrids({{&g, {0, 0, 0}, {}}, {&g, {std::nan(""), 0, 0}, {}}}, &merged);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("grid 1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fogslam_io
