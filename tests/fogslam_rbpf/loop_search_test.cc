// The loop-closure search (FilterOptions loop_search_*): the wide coarse-to-fine search
// recovers a pose metres off where hill climbing and the wide match fail; its trigger
// fires only on coming back to an old part of the particle's own trajectory; the step
// takes the closure only when the option is on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "fogslam_io/geometry.h"
#include "fogslam_rbpf/filter.h"
#include "fogslam_rbpf/particle.h"
#include "fogslam_rbpf/scan_matcher.h"
#include "test_world.h"

namespace fogslam_rbpf {
namespace {

using fogslam_rbpf_test::CastScan;
using fogslam_rbpf_test::ExactMap;
using fogslam_rbpf_test::RoomWorld;

FilterOptions LoopOptions() {
  FilterOptions o;
  o.wide_match_score_fraction = 0.5;  // as mit-killian.ini: the local search at its widest
  o.loop_search_linear_m = 3.0;
  o.loop_search_angular_rad = 0.07;
  o.loop_search_min_age_steps = 50;
  o.loop_search_radius_m = 5.0;
  o.loop_search_window_steps = 3;
  return o;
}

const Pose2D kTruth{0.3, -0.2, 0.1};
// Beliefs metres (and degrees) off the truth, all inside the room.
const Pose2D kOffsets[] = {{2.0, -1.5, 0.04}, {-2.5, 1.0, -0.05}, {1.2, 2.2, 0.03}};

TEST(LoopSearchTest, RecoversAPoseMetresOffWhereTheLocalMatchFails) {
  const FilterOptions o = LoopOptions();
  const TiledGrid map = ExactMap(o.resolution_m);
  const PreparedScan scan = PrepareScan(CastScan(RoomWorld(), kTruth), o);
  for (const Pose2D& off : kOffsets) {
    const Pose2D start{kTruth.x + off.x, kTruth.y + off.y, kTruth.theta + off.theta};
    ScanFit local_fit;
    const Pose2D local = MatchScanWide(map, scan, start, o, &local_fit);
    EXPECT_GT(std::hypot(local.x - kTruth.x, local.y - kTruth.y), 0.5)
        << "offset " << off.x << "," << off.y << ": must lie beyond the local match";
    ScanFit fit;
    double score = 0.0;
    const Pose2D m = SearchLoopClosure(map, scan, local, o, &fit, &score);
    EXPECT_NEAR(m.x, kTruth.x, 0.02) << "offset " << off.x << "," << off.y;
    EXPECT_NEAR(m.y, kTruth.y, 0.02) << "offset " << off.x << "," << off.y;
    EXPECT_NEAR(m.theta, kTruth.theta, 0.008) << "offset " << off.x << "," << off.y;
    EXPECT_EQ(score, ScoreScan(map, scan, m, o));
    EXPECT_GT(score, (1.0 + o.loop_search_score_margin) * ScoreScan(map, scan, local, o));
    EXPECT_GT(fit.matched_beams, 170);
  }
}

// A lineage: step 0 at `old_pose`, then steps 1..n far away (a long excursion), ending
// with the last `recent` nodes at `recent_pose`.
std::shared_ptr<const TrajectoryNode> Lineage(const Pose2D& old_pose, int n, int recent,
                                              const Pose2D& recent_pose) {
  auto head = std::make_shared<const TrajectoryNode>(nullptr, 0, 0.0, old_pose);
  for (int s = 1; s <= n; ++s) {
    const Pose2D p = s > n - recent ? recent_pose : Pose2D{100.0 + s, 50.0, 0.0};
    head = std::make_shared<const TrajectoryNode>(head, s, 0.1 * s, p);
  }
  return head;
}

TEST(LoopSearchTest, TriggerFiresOnlyOnComingBackToAnOldPlace) {
  const FilterOptions o = LoopOptions();
  const Pose2D here{kTruth.x + 2.0, kTruth.y - 1.5, kTruth.theta};
  const Pose2D far{100.0, 50.0, 0.0};
  // Back after a long excursion: fires.
  EXPECT_TRUE(ReenteringOldTrajectory(Lineage(kTruth, 100, 0, far).get(), here, 101, o));
  // Not near anything old: no.
  EXPECT_FALSE(
      ReenteringOldTrajectory(Lineage(kTruth, 100, 0, far).get(), {150.0, -50.0, 0.0}, 101, o));
  // Near the excursion's own old nodes (steps 1-4 lie within 5 m of (100, 50)): fires too.
  EXPECT_TRUE(ReenteringOldTrajectory(Lineage(kTruth, 100, 0, far).get(), far, 101, o));
  // The old node is too young (40 steps back with a 50-step minimum age): no.
  EXPECT_FALSE(ReenteringOldTrajectory(Lineage(kTruth, 40, 0, far).get(), here, 41, o));
  // Near the old place for the last 2 steps (inside the 3-step window): still fires;
  // for the last 3 and more: no longer.
  EXPECT_TRUE(ReenteringOldTrajectory(Lineage(kTruth, 100, 2, here).get(), here, 101, o));
  EXPECT_FALSE(ReenteringOldTrajectory(Lineage(kTruth, 100, 3, here).get(), here, 101, o));
  EXPECT_FALSE(ReenteringOldTrajectory(Lineage(kTruth, 100, 10, here).get(), here, 101, o));
  EXPECT_FALSE(ReenteringOldTrajectory(nullptr, here, 101, o));
}

// A particle that comes back to its old map (ExactMap, mapped at step 0 from kTruth)
// believing it is metres off: with the search on, the step lands on the truth and the
// proposal's motion term sees only this step's motion; with it off (the default), the
// particle stays off.
TEST(LoopSearchTest, StepTakesTheClosureOnlyWhenOn) {
  const Pose2D u{0.3, 0.0, 0.02};  // this step's odometry increment
  const Pose2D now = fogslam_io::Compose(kTruth, u);
  const PreparedScan scan = PrepareScan(CastScan(RoomWorld(), now), LoopOptions());
  for (const Pose2D& off : kOffsets) {
    Particle base;
    base.id = 7;
    base.map = ExactMap(0.05);
    const Pose2D belief{kTruth.x + off.x, kTruth.y + off.y, kTruth.theta + off.theta};
    base.pose = belief;
    base.head = Lineage(kTruth, 100, 1, belief);

    FilterOptions on = LoopOptions();
    Particle p_on = base;
    const StepResult r_on = StepParticle(on, scan, u, 1, 101, &p_on);
    EXPECT_TRUE(r_on.loop_closed) << "offset " << off.x << "," << off.y;
    EXPECT_TRUE(r_on.matched);
    EXPECT_NEAR(p_on.pose.x, now.x, 0.03) << "offset " << off.x << "," << off.y;
    EXPECT_NEAR(p_on.pose.y, now.y, 0.03) << "offset " << off.x << "," << off.y;
    EXPECT_NEAR(p_on.pose.theta, now.theta, 0.015) << "offset " << off.x << "," << off.y;
    EXPECT_TRUE(std::isfinite(r_on.log_increment));
    // The same again: a pure function of the particle state and the step's inputs.
    Particle p_again = base;
    StepParticle(on, scan, u, 1, 101, &p_again);
    EXPECT_EQ(p_again.pose.x, p_on.pose.x);
    EXPECT_EQ(p_again.pose.y, p_on.pose.y);
    EXPECT_EQ(p_again.pose.theta, p_on.pose.theta);

    FilterOptions off_opts = LoopOptions();
    off_opts.loop_search_linear_m = 0.0;  // the default: off
    EXPECT_EQ(FilterOptions().loop_search_linear_m, 0.0);
    Particle p_off = base;
    const StepResult r_off = StepParticle(off_opts, scan, u, 1, 101, &p_off);
    EXPECT_FALSE(r_off.loop_closed);
    EXPECT_GT(std::hypot(p_off.pose.x - now.x, p_off.pose.y - now.y), 0.5)
        << "offset " << off.x << "," << off.y;
  }
}

// With the search on, the filter still gives the same particles for 1 and 2 threads
// (the search is part of the per-particle step), on a drive that triggers it.
TEST(LoopSearchTest, FilterWithTheSearchOnIsBitIdenticalForOneAndTwoThreads) {
  const fogslam_rbpf_test::Drive d = fogslam_rbpf_test::MakeDrive();
  FilterOptions o = LoopOptions();
  o.linear_update_m = 0.5;
  o.angular_update_rad = 0.4;
  o.loop_search_min_age_steps = 15;
  o.loop_search_radius_m = 1.0;
  o.loop_search_linear_m = 1.0;
  Filter f1(o, 8, 42, 1), f2(o, 8, 42, 2);
  for (const auto& s : d.scans) {
    f1.Process(s);
    f2.Process(s);
  }
  ASSERT_GT(f1.steps(), 20u);
  EXPECT_EQ(f1.loop_closures(), f2.loop_closures());
  ASSERT_EQ(f1.particles().size(), f2.particles().size());
  for (size_t i = 0; i < f1.particles().size(); ++i) {
    const Particle& p = f1.particles()[i];
    const Particle& q = f2.particles()[i];
    EXPECT_EQ(std::memcmp(&p.pose, &q.pose, sizeof(Pose2D)), 0) << "particle " << i;
    EXPECT_EQ(std::memcmp(&p.log_weight, &q.log_weight, sizeof(double)), 0) << i;
    EXPECT_EQ(p.map.TileHashes(), q.map.TileHashes()) << i;
  }
  // The drive comes back to where it started: the trigger fired on the way.
  int fired = 0;
  for (const TrajectoryNode* n = f1.particles()[0].head.get(); n && n->parent; n = n->parent.get())
    fired += ReenteringOldTrajectory(n->parent.get(), n->pose, n->step, o);
  EXPECT_GT(fired, 0);
}

TEST(LoopSearchTest, OptionsAreValidated) {
  FilterOptions o = LoopOptions();
  EXPECT_TRUE(o.Validate().empty());
  o.loop_search_linear_m = -1.0;
  o.loop_search_window_steps = 0;
  o.loop_search_coarse_m = 0.01;  // below the map resolution
  const auto errors = o.Validate();
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_NE(errors[0].find("loop_search_linear_m"), std::string::npos);
  EXPECT_NE(errors[1].find("loop_search_coarse_m"), std::string::npos);
  EXPECT_NE(errors[2].find("loop_search_window_steps"), std::string::npos);
}

}  // namespace
}  // namespace fogslam_rbpf
