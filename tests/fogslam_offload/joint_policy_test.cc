#include "fogslam_offload/joint_policy.h"

#include <gtest/gtest.h>

#include <memory>

#include "fogslam_offload/joint_model.h"
#include "fogslam_offload/policy.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {
namespace {

// One robot's single-robot model as its broker builds it: its robot, the edge, a cloud.
// The robot is slow, the edge fast but shared, the cloud's step has a fixed link part.
Model RobotModel(int64_t particles) {
  Model m;
  m.particles = particles;
  m.rho = 1.0;
  m.deadline_s = 1.0;
  Tier robot{"robot", TierKind::kRobot, 0.010, 0.0, 0.0, 1e-6, true, {}};
  Tier edge{"edge", TierKind::kEdge, 0.002, 0.001, 0.0, 2e-6, true, {}};
  Tier cloud{"cloud", TierKind::kCloud, 0.001, 0.020, 0.0, 4e-6, true, {}};
  m.tiers = {robot, edge, cloud};
  return m;
}

TEST(JointDecider, OneRobotDecidesAsTheExactSolverDoes) {
  auto decider = std::make_shared<JointDecider>();
  Model m = RobotModel(30);
  m.tiers[1].serial_s = m.tiers[2].serial_s = 0.0005;
  const SolveResult joint = decider->Decide(1, m, nullptr);
  Model no_serial = m;
  for (Tier& t : no_serial.tiers) t.serial_s = 0.0;  // the joint model has no serial terms
  const SolveResult alone = Solve(no_serial);
  ASSERT_EQ(joint.status, SolveStatus::kOptimal);
  EXPECT_EQ(joint.x, alone.x);
  EXPECT_NEAR(joint.makespan_s, SplitMakespan(m, alone.x), 1e-15);
  // The objective reported is the given model's, its serial terms included.
  EXPECT_NEAR(joint.objective, SplitCost(m, joint.x) + m.rho * SplitMakespan(m, joint.x), 1e-12);
  EXPECT_EQ(joint.particles, 30);
  EXPECT_FALSE(decider->Changed(1));
}

// Two robots on one edge: the second one's decision moves the first one's share (the edge
// is shared), the first takes it at its next decision, and both rows are the joint
// solver's for the two models.
TEST(JointDecider, AnotherRobotsDecisionMovesTheShare) {
  auto decider = std::make_shared<JointDecider>();
  const Model m = RobotModel(60);
  const SolveResult first = decider->Decide(1, m, nullptr);
  const SolveResult second = decider->Decide(2, m, nullptr);
  ASSERT_EQ(second.status, SolveStatus::kOptimal);
  EXPECT_TRUE(decider->Changed(1));
  EXPECT_FALSE(decider->Changed(2));
  const SolveResult again = decider->Decide(1, m, nullptr);
  EXPECT_FALSE(decider->Changed(1));
  EXPECT_FALSE(decider->Changed(2));
  EXPECT_NE(again.x, first.x);
  JointModel jm;
  jm.rho = 1.0;
  for (size_t k = 1; k < m.tiers.size(); ++k) {
    Tier t = m.tiers[k];
    t.serial_s = 0.0;
    jm.shared.push_back(t);
  }
  for (int r = 0; r < 2; ++r) {
    JointRobot rb;
    rb.particles = 60;
    rb.deadline_s = 1.0;
    rb.own = m.tiers[0];
    rb.shared_cost = {m.tiers[1].cost, m.tiers[2].cost};
    jm.robots.push_back(rb);
  }
  const JointSolveResult j = SolveJoint(jm);
  ASSERT_EQ(j.status, SolveStatus::kOptimal);
  EXPECT_EQ(again.x, j.x[0]);
  EXPECT_EQ(second.x, j.x[1]);
  // Each row's objective is its own model's for that split.
  EXPECT_NEAR(again.objective, SplitCost(m, again.x) + SplitMakespan(m, again.x), 1e-12);
  // The robot that leaves frees its share: the one left goes back to its lone split.
  decider->Leave(2);
  EXPECT_TRUE(decider->Changed(1));
  EXPECT_EQ(decider->Decide(1, m, nullptr).x, first.x);
  EXPECT_EQ(decider->Robots(), std::vector<int>{1});
}

// A shared tier one robot's broker sees lost is used by neither robot.
TEST(JointDecider, ATierLostToOneRobotServesNone) {
  auto decider = std::make_shared<JointDecider>();
  Model with = RobotModel(40), without = RobotModel(40);
  without.tiers[2].available = false;
  decider->Decide(1, with, nullptr);
  const SolveResult r = decider->Decide(2, without, nullptr);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_EQ(r.x[2], 0);
  const SolveResult r1 = decider->Decide(1, with, nullptr);
  EXPECT_EQ(r1.x[2], 0);
  EXPECT_EQ(r1.particles, 40);
}

// A robot whose model makes the joint model infeasible gets no split, and the others
// keep their shares (no re-decision for them).
TEST(JointDecider, AnInfeasibleModelLeavesTheOthersShares) {
  auto decider = std::make_shared<JointDecider>();
  decider->Decide(1, RobotModel(60), nullptr);
  Model impossible = RobotModel(60);
  impossible.deadline_s = 1e-6;
  const SolveResult r = decider->Decide(2, impossible, nullptr);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_TRUE(r.x.empty());
  EXPECT_FALSE(decider->Changed(1));
  EXPECT_FALSE(decider->Changed(2));
}

// The migration term is charged in the returned objective, as the contract of
// PolicyInterface says.
TEST(JointDecider, TheObjectiveChargesTheMigration) {
  auto decider = std::make_shared<JointDecider>();
  const Model m = RobotModel(20);
  Migration mig;
  mig.current = {20, 0, 0};
  mig.migrate_s = {0.001, 0.001, 0.002};
  const SolveResult r = decider->Decide(1, m, &mig);
  ASSERT_GT(r.x[0], -1);
  const int64_t moved_off_robot = 20 - r.x[0];
  double worst = static_cast<double>(moved_off_robot) * 0.001;
  worst = std::max(worst, static_cast<double>(r.x[1]) * 0.001);
  worst = std::max(worst, static_cast<double>(r.x[2]) * 0.002);
  EXPECT_NEAR(r.migration_s, worst, 1e-15);
  EXPECT_NEAR(r.objective, r.cost + m.rho * (r.makespan_s + r.migration_s), 1e-12);
}

TEST(JointPolicy, IsAdaptiveAndReportsItsShareMoved) {
  auto decider = std::make_shared<JointDecider>();
  auto p1 = CreateJointPolicy(decider, 1), p2 = CreateJointPolicy(decider, 2);
  EXPECT_EQ(p1->Name(), "joint");
  EXPECT_TRUE(p1->AdaptsToEstimates());
  const Model m = RobotModel(60);
  p1->Decide(m, nullptr);
  EXPECT_FALSE(p1->SharedLoadChanged());
  p2->Decide(m, nullptr);
  EXPECT_TRUE(p1->SharedLoadChanged());
  EXPECT_FALSE(p2->SharedLoadChanged());
  EXPECT_THROW(CreateJointPolicy(nullptr, 1), std::invalid_argument);
}

}  // namespace
}  // namespace fogslam_offload
