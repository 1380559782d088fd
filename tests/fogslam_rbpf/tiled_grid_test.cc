#include "fogslam_rbpf/tiled_grid.h"

#include <gtest/gtest.h>

namespace fogslam_rbpf {
namespace {

TEST(TiledGridTest, GrowsOnDemandIncludingNegativeCoordinates) {
  TiledGrid g(0.05);
  EXPECT_EQ(g.AllocatedTiles(), 0);
  g.MutableAt(0, 0).visits = 1;
  g.MutableAt(-1000, 2000).hits = 3;  // 50 m away, negative x
  g.MutableAt(5000, -7000).visits = 2;
  EXPECT_EQ(g.At(0, 0).visits, 1);
  EXPECT_EQ(g.At(-1000, 2000).hits, 3);
  EXPECT_EQ(g.At(5000, -7000).visits, 2);
  EXPECT_EQ(g.At(1, 0).visits, 0);
  EXPECT_EQ(g.At(-99999, 99999).visits, 0);  // outside every tile: the empty cell
  EXPECT_EQ(g.AllocatedTiles(), 3);
  EXPECT_EQ(g.WorldToCell(-0.01), -1);
  EXPECT_EQ(g.WorldToCell(0.049), 0);
}

TEST(TiledGridTest, CopyOnWriteLeavesSiblingUnchangedAndUntouchedTilesShared) {
  TiledGrid a(0.05);
  for (int i = 0; i < 200; ++i) a.MutableAt(i, i).visits = 7;  // 7 diagonal tiles
  ASSERT_EQ(a.AllocatedTiles(), 7);
  TiledGrid b = a;  // copies pointers only
  EXPECT_EQ(a.SharedTiles(), 7);
  EXPECT_EQ(b.SharedTiles(), 7);
  const uint64_t hash_before = a.tile_slot(0, 0)->Hash();
  b.MutableAt(3, 3).visits = 99;  // a shared tile is written: it is copied first
  EXPECT_EQ(a.At(3, 3).visits, 7);
  EXPECT_EQ(b.At(3, 3).visits, 99);
  EXPECT_EQ(a.tile_slot(0, 0)->Hash(), hash_before);
  EXPECT_NE(b.tile_slot(0, 0)->Hash(), hash_before);
  EXPECT_EQ(b.SharedTiles(), 6);  // the other six are still the same objects
  for (int t = 1; t < 7; ++t) {
    EXPECT_EQ(a.tile_slot(t, t).get(), b.tile_slot(t, t).get()) << "tile " << t;
  }
  EXPECT_NE(a.tile_slot(0, 0).get(), b.tile_slot(0, 0).get());
  // Once exclusive, writes go in place (no further copy).
  const Tile* exclusive = b.tile_slot(0, 0).get();
  b.MutableAt(4, 4).visits = 1;
  EXPECT_EQ(b.tile_slot(0, 0).get(), exclusive);
}

TEST(TiledGridTest, HashFollowsContent) {
  TiledGrid a(0.05), b(0.05);
  a.MutableAt(10, 10).hits = 2;
  b.MutableAt(10, 10).hits = 2;
  EXPECT_EQ(a.tile_slot(0, 0)->Hash(), b.tile_slot(0, 0)->Hash());
  b.MutableAt(11, 10).visits = 1;
  EXPECT_NE(a.tile_slot(0, 0)->Hash(), b.tile_slot(0, 0)->Hash());
  const auto bytes = b.tile_slot(0, 0)->Serialize();
  EXPECT_EQ(bytes.size(), kTileCells * sizeof(Cell));
  EXPECT_EQ(Tile::Deserialize(bytes)->Hash(), b.tile_slot(0, 0)->Hash());
  EXPECT_THROW(Tile::Deserialize("short"), std::runtime_error);
}

TEST(TiledGridTest, ExportsToMrptWithFreeProbabilityConvention) {
  TiledGrid g(0.1);
  Cell& occ = g.MutableAt(-5, 3);  // occupied: 4 of 4
  occ.hits = 4;
  occ.visits = 4;
  g.MutableAt(40, -7).visits = 10;  // free: 0 of 10, in another tile
  mrpt::maps::COccupancyGridMap2D m;
  g.ExportTo(&m);
  EXPECT_NEAR(m.getResolution(), 0.1, 1e-6);
  // MRPT cells hold p(free): 0 = occupied.
  EXPECT_LT(m.getPos(-0.45, 0.35), 0.05);
  EXPECT_GT(m.getPos(4.05, -0.65), 0.95);
  EXPECT_NEAR(m.getPos(1.05, 0.05), 0.5, 0.01);  // never visited
  EXPECT_LE(m.getXMin(), -0.5);
  EXPECT_GE(m.getXMax(), 4.1);
}

}  // namespace
}  // namespace fogslam_rbpf

namespace fogslam_rbpf {
namespace {

TEST(CellTest, MeanAndSaturation) {
  Cell c;
  c.Hit(0.25, -0.5);
  EXPECT_NEAR(c.MeanX(), 0.25, 1.0 / 256);
  EXPECT_NEAR(c.MeanY(), -0.5, 1.0 / 256);
  c.Hit(-0.25, -0.5);
  EXPECT_NEAR(c.MeanX(), 0.0, 1.0 / 256);
  EXPECT_EQ(c.hits, 2);
  EXPECT_EQ(c.visits, 2);
  // 1 hit in 4 observations, kept when the counts saturate and halve.
  Cell f;
  for (int i = 0; i < 1000; ++i) {
    if (i % 4 == 0) f.Hit(0, 0); else f.Visit();
    ASSERT_LE(f.hits, f.visits);
  }
  EXPECT_NEAR(static_cast<double>(f.hits) / f.visits, 0.25, 0.02);
  EXPECT_TRUE(f.Occupied(0.2));
  EXPECT_FALSE(f.Occupied(0.3));
  EXPECT_FALSE(Cell().Occupied(0.0));
}

}  // namespace
}  // namespace fogslam_rbpf
