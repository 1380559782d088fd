// The policy registry and the four built-in policies.
#include "fogslam_offload/policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "fogslam_offload/bench.h"

namespace fogslam_offload {
namespace {

PaperInputs Inputs() {
  PaperInputs in;
  in.particles = 50;
  in.rho = 10.0;
  in.robot_process_s = 0.006;
  in.edge_process_s = 0.002;
  in.cloud_process_s = 0.001;
  in.robot_to_edge_s = 0.0003;
  in.edge_to_cloud_s = 0.002;
  in.edge_to_robot_s = 0.0001;
  in.cloud_to_edge_s = 0.0005;
  in.robot_energy_j = 0.03;
  in.comm_energy_j = 0.002;
  in.energy_factor = 1.0;
  in.energy_budget_j = 100;
  in.edge_cost = 0.01;
  in.cloud_cost = 0.004;
  in.edge_cost_weight = 1;
  in.cloud_cost_weight = 1.5;
  in.deadline_s = 1.0;
  return in;
}

TEST(PolicyTest, RegistryListsTheBuiltIns) {
  const std::vector<std::string> names = PolicyNames();
  for (const char* n : {"ilp", "static_cloud", "static_edge", "static_robot"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
    EXPECT_EQ(CreatePolicy(n)->Name(), n);
  }
  try {
    CreatePolicy("greedy");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown offload policy 'greedy' (known: ilp,"),
              std::string::npos)
        << e.what();
  }
  SolveOptions bad;
  bad.relative_tolerance = -1;
  EXPECT_THROW(CreatePolicy("ilp", bad), std::invalid_argument);
}

TEST(PolicyTest, StaticPoliciesUseOnlyTheirTier) {
  const Model m = BuildModel(ToOffloadInputs(Inputs()));
  const SolveResult robot = CreatePolicy("static_robot")->Decide(m, nullptr);
  const SolveResult edge = CreatePolicy("static_edge")->Decide(m, nullptr);
  const SolveResult cloud = CreatePolicy("static_cloud")->Decide(m, nullptr);
  EXPECT_EQ(robot.x, (std::vector<int64_t>{50, 0, 0}));
  EXPECT_EQ(edge.x, (std::vector<int64_t>{0, 50, 0}));
  EXPECT_EQ(cloud.x, (std::vector<int64_t>{0, 0, 50}));
  // Objective of the full model: 50 * W + rho * 50 * T.
  EXPECT_NEAR(robot.objective, 50 * 0.03 + 10 * 50 * 0.006, 1e-12);
  EXPECT_NEAR(edge.objective, 50 * 0.012 + 10 * 50 * 0.0024, 1e-12);
  const SolveResult ilp = CreatePolicy("ilp")->Decide(m, nullptr);
  EXPECT_LT(ilp.objective, std::min({robot.objective, edge.objective, cloud.objective}));
}

TEST(PolicyTest, StaticPolicyDegradesOrFailsLikeTheSolver) {
  PaperInputs in = Inputs();
  in.energy_budget_j = 20;  // robot holds at most 20 (omega = 1)
  Model m = BuildModel(ToOffloadInputs(in));
  EXPECT_EQ(CreatePolicy("static_robot")->Decide(m, nullptr).status, SolveStatus::kInfeasible);
  m.min_particles = 10;
  const SolveResult r = CreatePolicy("static_robot")->Decide(m, nullptr);
  EXPECT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_TRUE(r.degraded);
  EXPECT_EQ(r.x, (std::vector<int64_t>{20, 0, 0}));
  in.cloud_available = false;
  EXPECT_EQ(CreatePolicy("static_cloud")->Decide(BuildModel(ToOffloadInputs(in)), nullptr).status,
            SolveStatus::kInfeasible);
}

TEST(PolicyTest, StaticEdgeSplitsAmongSeveralEdges) {
  const Model m = BenchInstance(8, 1000, 5);  // robot + 4 edges + 3 clouds
  const SolveResult r = CreatePolicy("static_edge")->Decide(m, nullptr);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  int used = 0;
  for (size_t k = 0; k < m.tiers.size(); ++k) {
    if (m.tiers[k].kind != TierKind::kEdge) {
      EXPECT_EQ(r.x[k], 0) << k;
    }
    used += m.tiers[k].kind == TierKind::kEdge && r.x[k] > 0;
  }
  EXPECT_GE(used, 2);
}

TEST(PolicyTest, IlpIsNeverWorseThanAStaticSplit) {
  for (uint64_t seed = 0; seed < 300; ++seed) {
    const Model m = BenchInstance(seed % 2 ? 8 : 3, 10 + static_cast<int64_t>(seed) * 7, seed);
    const SolveResult ilp = CreatePolicy("ilp")->Decide(m, nullptr);
    ASSERT_EQ(ilp.status, SolveStatus::kOptimal);
    for (const char* name : {"static_robot", "static_edge", "static_cloud"}) {
      const SolveResult s = CreatePolicy(name)->Decide(m, nullptr);
      if (s.status == SolveStatus::kInfeasible || s.degraded) continue;
      EXPECT_LE(ilp.objective, s.objective * (1 + 1e-12)) << name << " seed " << seed;
    }
  }
}

TEST(PolicyTest, IlpUsesTheMigration) {
  const Model m = BuildModel(ToOffloadInputs(Inputs()));
  Migration mig;
  mig.current = {0, 50, 0};
  mig.migrate_s = {10.0, 0.0, 10.0};  // moving anything costs more than it saves
  const SolveResult r = CreatePolicy("ilp")->Decide(m, &mig);
  EXPECT_EQ(r.x, mig.current);
  EXPECT_NE(CreatePolicy("ilp")->Decide(m, nullptr).x, mig.current);
}

class FixedPolicy : public PolicyInterface {
 public:
  std::string Name() const override { return "test_all_on_cloud"; }
  SolveResult Decide(const Model& model, const Migration*) const override {
    SolveResult r;
    r.status = SolveStatus::kOptimal;
    r.x.assign(model.tiers.size(), 0);
    r.x.back() = model.particles;
    return r;
  }
};

TEST(PolicyTest, RegisterAddsAPolicy) {
  RegisterPolicy("test_all_on_cloud",
                 [](const SolveOptions&) { return std::make_unique<FixedPolicy>(); });
  const Model m = BuildModel(ToOffloadInputs(Inputs()));
  EXPECT_EQ(CreatePolicy("test_all_on_cloud")->Decide(m, nullptr).x,
            (std::vector<int64_t>{0, 0, 50}));
  EXPECT_THROW(
      RegisterPolicy("ilp", [](const SolveOptions&) { return std::make_unique<FixedPolicy>(); }),
      std::invalid_argument);
  EXPECT_THROW(
      RegisterPolicy("", [](const SolveOptions&) { return std::make_unique<FixedPolicy>(); }),
      std::invalid_argument);
}

}  // namespace
}  // namespace fogslam_offload
