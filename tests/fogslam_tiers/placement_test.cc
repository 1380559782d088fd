// Placement of a resampling's children and the replay charge, on inline particle books.
#include "placement.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace fogslam_tiers {
namespace {

using fogslam_rbpf::TrajectoryNode;

// Six particles with lineages of `steps` nodes each (step 0 shared): ids 0-2 on the edge,
// 3-5 on cloud-1.
ParticleBook Book(int steps) {
  ParticleBook b;
  auto root = std::make_shared<TrajectoryNode>(nullptr, 0, 0.0, fogslam_io::Pose2D{});
  for (uint64_t id = 0; id < 6; ++id) {
    b.slots.push_back(id);
    b.holder[id] = id < 3 ? "edge" : "cloud-1";
    std::shared_ptr<const TrajectoryNode> head = root;
    for (int s = 1; s < steps; ++s)
      head = std::make_shared<TrajectoryNode>(head, s, s, fogslam_io::Pose2D{1.0 * id, 0, 0});
    b.heads[id] = head;
  }
  return b;
}

int Rank(const std::string& id) { return id == "robot" ? 0 : id == "edge" ? 1 : 2; }

std::map<std::string, int64_t> Counts(const std::vector<std::string>& dests) {
  std::map<std::string, int64_t> c;
  for (const auto& d : dests) ++c[d];
  return c;
}

TEST(PlacementTest, ChildrenStayWithTheirParentsWhereTheSplitAllows) {
  const ParticleBook b = Book(5);
  const ReplayPricing pricing{"edge", false, 0.15};
  const std::vector<int> parents{0, 0, 0, 3, 3, 4};
  const auto dests = PlaceChildren(b, pricing, parents, {{"edge", 3}, {"cloud-1", 3}}, Rank);
  EXPECT_EQ(dests,
            (std::vector<std::string>{"edge", "edge", "edge", "cloud-1", "cloud-1", "cloud-1"}));
}

TEST(PlacementTest, AnOverFullTierGivesAwayWholeFamiliesFirst) {
  const ParticleBook b = Book(5);
  const ReplayPricing pricing{"edge", false, 0.15};
  // The edge's family of three must shrink to one; cloud-1 keeps its own and takes two.
  const std::vector<int> parents{0, 0, 0, 3, 3, 4};
  const auto dests = PlaceChildren(b, pricing, parents, {{"edge", 1}, {"cloud-1", 5}}, Rank);
  EXPECT_EQ(Counts(dests), (std::map<std::string, int64_t>{{"edge", 1}, {"cloud-1", 5}}));
  for (size_t k = 3; k < 6; ++k) EXPECT_EQ(dests[k], "cloud-1") << k;
  // Families of one and two on the cloud, a robot wanting two: the family of two moves whole.
  const auto to_robot =
      PlaceChildren(b, pricing, parents, {{"robot", 2}, {"edge", 3}, {"cloud-1", 1}}, Rank);
  EXPECT_EQ(to_robot[3], "robot");
  EXPECT_EQ(to_robot[4], "robot");
  EXPECT_EQ(to_robot[5], "cloud-1");
}

TEST(PlacementTest, ReplayUnitsChargeInsertionsAndRecomputedSteps) {
  const ParticleBook b = Book(11);  // heads at step 10
  HeldNodes cache;
  // Only inserting (the poses travel): every step of the lineage, at the insert fraction.
  EXPECT_DOUBLE_EQ(ReplayUnits(b, {"edge", false, 0.2}, b.Head(3), "robot", &cache), 0.2 * 11);
  // The hub inserts the whole lineage even when receivers recompute.
  EXPECT_DOUBLE_EQ(ReplayUnits(b, {"edge", true, 0.2}, b.Head(3), "edge", &cache), 0.2 * 11);
  // Recomputing on cloud-1, which holds particle 4 (sharing only step 0 with 3): one
  // insertion of the shared root, then steps 1-10 recomputed.
  HeldNodes fresh;
  EXPECT_DOUBLE_EQ(ReplayUnits(b, {"edge", true, 0.2}, b.Head(0), "cloud-1", &fresh), 0.2 * 1 + 10);
  // Its own particle's lineage: all held, inserted up to the head, nothing recomputed.
  EXPECT_DOUBLE_EQ(ReplayUnits(b, {"edge", true, 0.2}, b.Head(4), "cloud-1", &fresh), 0.2 * 11);
  // The planned replay of a placement counts a family once.
  const auto units =
      PlannedReplayUnits(b, {"edge", false, 0.2}, {3, 3, 0}, {"robot", "robot", "edge"});
  EXPECT_DOUBLE_EQ(units.at("robot"), 0.2 * 11);
  EXPECT_EQ(units.count("edge"), 0u);
}

}  // namespace
}  // namespace fogslam_tiers
