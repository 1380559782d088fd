#include "fogslam_rbpf/scan_matcher.h"

#include <gtest/gtest.h>

#include <cmath>

#include "fogslam_io/geometry.h"
#include "fogslam_rbpf/random.h"
#include "test_world.h"

namespace fogslam_rbpf {
namespace {

using fogslam_rbpf_test::CastScan;
using fogslam_rbpf_test::ExactMap;
using fogslam_rbpf_test::RoomWorld;

// A map built from a few scans at known poses.
TiledGrid KnownMap(const FilterOptions& o) {
  TiledGrid map(o.resolution_m);
  const auto world = RoomWorld();
  for (const Pose2D& p : {Pose2D{0, 0, 0}, Pose2D{0.5, -1, 1.5}, Pose2D{-3, 1, -2.5},
                          Pose2D{1, 2.5, 3.0}, Pose2D{4.5, -1, 2.2}}) {
    InsertScan(PrepareScan(CastScan(world, p), o), p, &map);
  }
  return map;
}

const Pose2D kOffsets[] = {{0.15, -0.1, 0.05},
                           {-0.12, 0.08, -0.06},
                           {0.0, 0.18, 0.0},
                           {0.08, -0.05, 0.03},
                           {-0.05, 0.07, -0.04}};

TEST(ScanMatcherTest, RecoversAKnownOffsetOnAnExactMap) {
  FilterOptions o;
  const TiledGrid map = ExactMap(o.resolution_m);
  const Pose2D truth{0.3, -0.2, 0.1};
  const PreparedScan scan = PrepareScan(CastScan(RoomWorld(), truth), o);
  for (const Pose2D& off : kOffsets) {
    const Pose2D start{truth.x + off.x, truth.y + off.y, truth.theta + off.theta};
    ScanFit fit;
    const Pose2D m = MatchScan(map, scan, start, o, &fit);
    EXPECT_NEAR(m.x, truth.x, 0.015) << "offset " << off.x << "," << off.y << "," << off.theta;
    EXPECT_NEAR(m.y, truth.y, 0.015) << "offset " << off.x << "," << off.y << "," << off.theta;
    EXPECT_NEAR(m.theta, truth.theta, 0.006);
    EXPECT_GT(fit.matched_beams, 170);
    EXPECT_GT(fit.score, EvaluateScan(map, scan, start, o).score);
  }
}

// The same on a map the filter itself built from a few scans (walls partly eroded by
// grazing beams, as in GMapping's counting model): a looser bound.
TEST(ScanMatcherTest, RecoversAKnownOffsetOnAnInsertedMap) {
  FilterOptions o;
  const TiledGrid map = KnownMap(o);
  const Pose2D truth{0.3, -0.2, 0.1};
  const PreparedScan scan = PrepareScan(CastScan(RoomWorld(), truth), o);
  for (const Pose2D& off : kOffsets) {
    const Pose2D start{truth.x + off.x, truth.y + off.y, truth.theta + off.theta};
    ScanFit fit;
    const Pose2D m = MatchScan(map, scan, start, o, &fit);
    const double err = std::hypot(m.x - truth.x, m.y - truth.y);
    EXPECT_LT(err, 0.5 * std::hypot(off.x, off.y) + 0.01) << off.x << "," << off.y;
    EXPECT_LT(err, 0.04) << "offset " << off.x << "," << off.y << "," << off.theta;
    EXPECT_NEAR(m.theta, truth.theta, 0.015);
  }
}

// Offsets beyond hill climbing's basin (about a cell and a few degrees on this map):
// the wide search recovers them; off (fraction 0) it is the plain match.
TEST(ScanMatcherTest, WideSearchRecoversOffsetsBeyondHillClimbing) {
  FilterOptions o;
  const TiledGrid map = ExactMap(o.resolution_m);
  const Pose2D truth{0.3, -0.2, 0.1};
  const PreparedScan scan = PrepareScan(CastScan(RoomWorld(), truth), o);
  FilterOptions wide = o;
  wide.wide_match_score_fraction = 0.9;
  wide.wide_match_linear_m = 0.3;
  wide.wide_match_angular_rad = 0.15;
  wide.wide_match_angular_steps = 3;
  int plain_misses = 0;
  for (const Pose2D& off : {Pose2D{0.6, -0.5, 0.45}, Pose2D{-0.55, 0.45, -0.4},
                            Pose2D{0.3, 0.4, 0.4}, Pose2D{-0.5, -0.6, 0.35}}) {
    const Pose2D start{truth.x + off.x, truth.y + off.y, truth.theta + off.theta};
    ScanFit plain_fit, wide_fit, off_fit;
    const Pose2D plain = MatchScan(map, scan, start, o, &plain_fit);
    plain_misses += std::hypot(plain.x - truth.x, plain.y - truth.y) > 0.05;
    const Pose2D m = MatchScanWide(map, scan, start, wide, &wide_fit);
    EXPECT_NEAR(m.x, truth.x, 0.015) << "offset " << off.x << "," << off.y << "," << off.theta;
    EXPECT_NEAR(m.y, truth.y, 0.015) << "offset " << off.x << "," << off.y << "," << off.theta;
    EXPECT_NEAR(m.theta, truth.theta, 0.006);
    EXPECT_GE(wide_fit.score, plain_fit.score);
    const Pose2D same = MatchScanWide(map, scan, start, o, &off_fit);
    EXPECT_EQ(same.x, plain.x);
    EXPECT_EQ(same.y, plain.y);
    EXPECT_EQ(same.theta, plain.theta);
    EXPECT_EQ(off_fit.score, plain_fit.score);
  }
  EXPECT_GE(plain_misses, 3) << "the offsets must lie beyond hill climbing's reach";
}

TEST(ScanMatcherTest, ScoreAndLikelihoodPeakAtTheTruth) {
  FilterOptions o;
  const Pose2D truth{-1.0, 1.0, -0.4};
  const PreparedScan scan = PrepareScan(CastScan(RoomWorld(), truth), o);
  const TiledGrid map = ExactMap(o.resolution_m);
  const ScanFit at = EvaluateScan(map, scan, truth, o);
  const ScanFit off = EvaluateScan(map, scan, {truth.x + 0.05, truth.y, truth.theta}, o);
  EXPECT_GT(at.score, off.score);
  EXPECT_GT(at.log_likelihood, off.log_likelihood);
  // An empty map matches nothing: every beam gets the null likelihood.
  const ScanFit empty = EvaluateScan(TiledGrid(o.resolution_m), scan, truth, o);
  EXPECT_EQ(empty.matched_beams, 0);
  EXPECT_EQ(empty.score, 0.0);
  int used = 0;
  for (const auto& b : scan.beams) used += b.use_in_likelihood;
  EXPECT_NEAR(empty.log_likelihood, used * o.null_likelihood / o.likelihood_sigma_m2, 1e-9);
}

// The windows are a memo: through them every score, likelihood and match is the same
// double as without, for poses that keep the windows, move them (far jumps, 0.3 rad
// turns) and read off the map's edge, kernels of 1 to 3 cells and every beam skip.
TEST(ScanMatcherTest, WindowsGiveTheSameValuesBitForBit) {
  const auto world = RoomWorld();
  for (int k : {1, 2, 3}) {
    for (int skip : {0, 3}) {
      FilterOptions o;
      o.kernel_size = k;
      o.beam_skip = skip;
      o.likelihood_beam_skip = skip == 0 ? 2 : 0;
      const TiledGrid map = KnownMap(o);
      const Pose2D truth{0.3, -0.2, 0.1};
      const PreparedScan scan = PrepareScan(CastScan(world, truth), o);
      MatchWindows windows;
      windows.Reset(scan);
      CounterRng rng(7, k, skip);
      int matched = 0;
      for (int q = 0; q < 300; ++q) {
        // Mostly small steps around the truth, some far (beyond the map: 12 m), some turns.
        const double spread = q % 10 == 0 ? 12.0 : (q % 3 == 0 ? 0.5 : 0.06);
        const Pose2D p{truth.x + spread * (rng.Uniform() - 0.5),
                       truth.y + spread * (rng.Uniform() - 0.5),
                       truth.theta + (q % 7 == 0 ? 0.6 : 0.05) * (rng.Uniform() - 0.5)};
        const ScanFit a = EvaluateScan(map, scan, p, o),
                      b = EvaluateScan(map, scan, p, o, &windows);
        EXPECT_EQ(a.score, b.score) << "k " << k << " pose " << q;
        EXPECT_EQ(a.log_likelihood, b.log_likelihood) << "k " << k << " pose " << q;
        EXPECT_EQ(a.matched_beams, b.matched_beams) << "k " << k << " pose " << q;
        EXPECT_EQ(ScoreScan(map, scan, p, o), ScoreScan(map, scan, p, o, &windows));
        EXPECT_EQ(ScanLogLikelihood(map, scan, p, o), ScanLogLikelihood(map, scan, p, o, &windows));
        matched += a.matched_beams > 0;
      }
      EXPECT_GT(matched, 200) << "most poses must see the map";
      ScanFit fa, fb;
      const Pose2D start{truth.x + 0.12, truth.y - 0.08, truth.theta + 0.04};
      windows.Reset(scan);
      const Pose2D ma = MatchScan(map, scan, start, o, &fa);
      const Pose2D mb = MatchScan(map, scan, start, o, &fb, &windows);
      EXPECT_EQ(ma.x, mb.x);
      EXPECT_EQ(ma.y, mb.y);
      EXPECT_EQ(ma.theta, mb.theta);
      EXPECT_EQ(fa.log_likelihood, fb.log_likelihood);
    }
  }
}

TEST(ScanMatcherTest, InsertMarksEndpointsOccupiedAndRaysFree) {
  FilterOptions o;
  TiledGrid map(o.resolution_m);
  const Pose2D pose{0, 0, 0};
  InsertScan(PrepareScan(CastScan(RoomWorld(), pose), o), pose, &map);
  // Beam straight ahead (0 rad) hits the wall x = 6 at (6, 0): on the boundary, cell 120.
  const Cell& wall = map.At(map.WorldToCell(6.0 - 1e-9), map.WorldToCell(0.0));
  const Cell& wall2 = map.At(map.WorldToCell(6.0), map.WorldToCell(0.0));
  EXPECT_GT(wall.hits + wall2.hits, 0);
  const Cell& mid = map.At(map.WorldToCell(3.0), map.WorldToCell(0.0));
  EXPECT_GT(mid.visits, 0);
  EXPECT_EQ(mid.hits, 0);
  // Nothing behind the wall.
  EXPECT_EQ(map.At(map.WorldToCell(7.0), map.WorldToCell(0.0)).visits, 0);
}

TEST(ScanMatcherTest, NoReturnBeamsAreNeverHits) {
  FilterOptions o;
  o.usable_range_m = 30.0;
  fogslam_io::LaserScan s = CastScan(RoomWorld(), {0, 0, 0}, 3.0);  // short range: many misses
  int misses = 0;
  for (auto v : s.valid) misses += v == 0;
  ASSERT_GT(misses, 20);
  PreparedScan skip = PrepareScan(s, o);
  EXPECT_EQ(static_cast<int>(skip.beams.size()), 180 - misses);
  o.no_return_clears = true;
  PreparedScan clear = PrepareScan(s, o);
  EXPECT_EQ(clear.beams.size(), 180u);
  int hits = 0;
  for (const auto& b : clear.beams) hits += b.hit;
  EXPECT_EQ(hits, 180 - misses);
  TiledGrid map(o.resolution_m);
  InsertScan(clear, {0, 0, 0}, &map);
  // The beam straight ahead is a miss at 3 m: free up to the usable range, no hit.
  for (double x = 3.5; x < 5.9; x += 0.5) {
    const Cell& c = map.At(map.WorldToCell(x), map.WorldToCell(0.01));
    EXPECT_GT(c.visits, 0) << x;
    EXPECT_EQ(c.hits, 0) << x;
  }
}

}  // namespace
}  // namespace fogslam_rbpf
