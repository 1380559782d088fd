#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <stdexcept>

#include "fogslam_offload/joint_model.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {
namespace {

// The enumeration computes feasibility and the objective straight from the model's
// definition (joint_model.h), independently of the solver's code.
struct Enumerated {
  bool feasible = false;
  int64_t total = -1;
  double objective = 0.0;
};

double Finish(const Tier& t, int64_t n) { return t.fixed_s + static_cast<double>(n) * t.time_s; }

Enumerated Enumerate(const JointModel& m) {
  const size_t R = m.robots.size(), J = m.shared.size();
  // Every row (x_r0, x_r1, ..) of robot r whose sum is in [X_min,r, X_r].
  std::vector<std::vector<std::vector<int64_t>>> rows(R);
  for (size_t r = 0; r < R; ++r) {
    const JointRobot& rb = m.robots[r];
    const int64_t lo = rb.min_particles ? *rb.min_particles : rb.particles;
    std::vector<int64_t> row(1 + J, 0);
    std::function<void(size_t, int64_t)> rec = [&](size_t k, int64_t used) {
      if (k == J + 1) {
        if (used >= lo) rows[r].push_back(row);
        return;
      }
      for (int64_t v = 0; used + v <= rb.particles; ++v) {
        row[k] = v;
        rec(k + 1, used + v);
      }
      row[k] = 0;
    };
    rec(0, 0);
  }
  Enumerated best;
  JointSplit x(R);
  std::function<void(size_t)> rec = [&](size_t r) {
    if (r < R) {
      for (const auto& row : rows[r]) {
        x[r] = row;
        rec(r + 1);
      }
      return;
    }
    std::vector<int64_t> load(J, 0);
    int64_t total = 0;
    for (size_t i = 0; i < R; ++i) {
      for (size_t j = 0; j < J; ++j) load[j] += x[i][1 + j];
      for (int64_t v : x[i]) total += v;
    }
    double cost = 0.0, worst = 0.0, weighted = 0.0;
    for (size_t i = 0; i < R; ++i) {
      const JointRobot& rb = m.robots[i];
      double mk = 0.0;
      if (x[i][0] > 0) {
        if (!rb.own.available) return;
        for (const Budget& b : rb.own.budgets)
          if (static_cast<double>(x[i][0]) * b.per_particle > b.budget) return;
        mk = Finish(rb.own, x[i][0]);
      }
      cost += rb.own.cost * static_cast<double>(x[i][0]);
      for (size_t j = 0; j < J; ++j) {
        if (x[i][1 + j] == 0) continue;
        if (!m.shared[j].available) return;
        mk = std::max(mk, Finish(m.shared[j], load[j]));
        cost += rb.shared_cost[j] * static_cast<double>(x[i][1 + j]);
      }
      if (mk > rb.deadline_s) return;
      worst = std::max(worst, mk);
      weighted += rb.weight * mk;
    }
    const double obj =
        cost + m.rho * (m.objective == JointObjective::kWorstRobot ? worst : weighted);
    if (!best.feasible || total > best.total || (total == best.total && obj < best.objective)) {
      best.feasible = true;
      best.total = total;
      best.objective = obj;
    }
  };
  rec(0);
  return best;
}

// Small random instances with ties, zeros, unavailable tiers and tight deadlines.
JointModel RandomInstance(std::mt19937_64& rng, int robots, int shared, int64_t max_x) {
  auto uni = [&rng](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  auto pick = [&rng](int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng); };
  // Grid values make ties (equal tiers, equal products) common.
  auto value = [&](double lo, double hi) {
    switch (pick(4)) {
      case 0: return 0.0;
      case 1: return lo + (hi - lo) * 0.25 * pick(5);
      default: return uni(lo, hi);
    }
  };
  JointModel m;
  m.rho = pick(6) == 0 ? 0.0 : uni(0.1, 50.0);
  m.objective = pick(2) ? JointObjective::kWorstRobot : JointObjective::kWeightedSum;
  for (int j = 0; j < shared; ++j) {
    Tier t;
    t.name = j == 0 ? "edge" : "cloud" + std::to_string(j);
    t.kind = j == 0 ? TierKind::kEdge : TierKind::kCloud;
    t.time_s = value(0.001, 0.01);
    t.fixed_s = pick(2) ? 0.0 : value(0.0, 0.01);
    t.available = pick(8) != 0;
    m.shared.push_back(t);
  }
  if (shared == 2 && pick(5) == 0) m.shared[1] = m.shared[0];  // a cloud identical to the edge
  for (int r = 0; r < robots; ++r) {
    JointRobot rb;
    rb.name = "r" + std::to_string(r);
    rb.particles = std::uniform_int_distribution<int64_t>(0, max_x)(rng);
    if (pick(2)) rb.min_particles = std::uniform_int_distribution<int64_t>(0, rb.particles)(rng);
    rb.weight = pick(3) == 0 ? 1.0 : uni(0.2, 3.0);
    rb.own.name = rb.name;
    rb.own.time_s = value(0.002, 0.02);
    rb.own.fixed_s = pick(2) ? 0.0 : value(0.0, 0.005);
    rb.own.cost = value(0.0, 0.05);
    rb.own.available = pick(10) != 0;
    if (pick(2)) {
      rb.own.budgets.push_back({"x*Er <= Ethr", rb.own.cost,
                                rb.own.cost * std::uniform_int_distribution<int>(0, 4)(rng) + 1e-12});
    }
    for (int j = 0; j < shared; ++j) rb.shared_cost.push_back(value(0.0, 0.05));
    // Deadlines from impossible to loose, on the grid of finish times now and then.
    const double scale = 0.01 * static_cast<double>(max_x * robots);
    rb.deadline_s = pick(4) == 0 ? 0.005 * pick(6) : uni(0.0, 1.5) * scale;
    m.robots.push_back(rb);
  }
  return m;
}

void ExpectMatchesEnumeration(const JointModel& m, const std::string& what, int* infeasible,
                              int* degraded, int* split) {
  const Enumerated want = Enumerate(m);
  const JointSolveResult got = SolveJoint(m);
  ASSERT_EQ(want.feasible, got.status != SolveStatus::kInfeasible) << what;
  if (!want.feasible) {
    ++*infeasible;
    return;
  }
  ASSERT_EQ(got.status, SolveStatus::kOptimal) << what;
  std::string why;
  ASSERT_TRUE(JointSplitFeasible(m, got.x, &why)) << what << ": " << why;
  int64_t total = 0, want_full = 0;
  for (size_t r = 0; r < m.robots.size(); ++r) {
    int64_t n = 0, used = 0;
    for (int64_t v : got.x[r]) {
      n += v;
      used += v > 0;
    }
    EXPECT_EQ(n, got.particles[r]) << what;
    total += n;
    want_full += m.robots[r].particles;
    *split += used >= 2;
  }
  ASSERT_EQ(total, want.total) << what;
  *degraded += total < want_full;
  const double obj = JointSplitCost(m, got.x) + m.rho * JointTimeTerm(m, JointMakespans(m, got.x));
  EXPECT_NEAR(obj, got.objective, 1e-12 * std::max(1.0, std::fabs(obj))) << what;
  EXPECT_NEAR(got.objective, want.objective, 1e-9 * std::max(1.0, std::fabs(want.objective)))
      << what;
}

TEST(JointSolverTest, MatchesEnumerationOnRandomInstances) {
  std::mt19937_64 rng(20250);
  int infeasible = 0, degraded = 0, split = 0, count = 0;
  struct Cell { int robots, shared; int64_t max_x; int instances; };
  for (const Cell& c : {Cell{1, 1, 8, 1000}, Cell{1, 2, 7, 1000}, Cell{2, 1, 7, 2000},
                        Cell{2, 2, 5, 2000}, Cell{3, 1, 4, 1000}, Cell{3, 2, 4, 500},
                        Cell{2, 3, 3, 500}, Cell{4, 1, 3, 500}}) {
    for (int i = 0; i < c.instances; ++i) {
      const JointModel m = RandomInstance(rng, c.robots, c.shared, c.max_x);
      ExpectMatchesEnumeration(m,
                               "R=" + std::to_string(c.robots) + " J=" + std::to_string(c.shared) +
                                   " instance " + std::to_string(i),
                               &infeasible, &degraded, &split);
      if (HasFailure()) return;
      ++count;
    }
  }
  // The generator must exercise every branch of the rule.
  EXPECT_GT(infeasible, count / 50);
  EXPECT_GT(degraded, count / 50);
  EXPECT_GT(split, count / 10);
}

// One robot: the joint model is the single-robot model (no serial terms), so the two
// solvers agree, at sizes enumeration cannot reach.
TEST(JointSolverTest, OneRobotAgreesWithTheSingleRobotSolver) {
  std::mt19937_64 rng(77);
  for (int i = 0; i < 500; ++i) {
    JointModel m = RandomInstance(rng, 1, 1 + i % 3, 5);
    m.robots[0].particles = std::uniform_int_distribution<int64_t>(0, 400)(rng);
    if (m.robots[0].min_particles) m.robots[0].min_particles = m.robots[0].particles / 3;
    for (Budget& b : m.robots[0].own.budgets) b.budget *= 40;
    m.robots[0].deadline_s *= 30;
    m.robots[0].weight = 1.0;  // the single-robot objective has no weight
    const Model single = RobotAloneModel(m, 0);
    const SolveResult want = Solve(single);
    const JointSolveResult got = SolveJoint(m);
    ASSERT_EQ(want.status == SolveStatus::kInfeasible, got.status == SolveStatus::kInfeasible) << i;
    if (want.status == SolveStatus::kInfeasible) continue;
    ASSERT_EQ(want.particles, got.particles[0]) << i;
    EXPECT_NEAR(got.objective, want.objective, 1e-9 * std::max(1.0, std::fabs(want.objective))) << i;
  }
}

JointModel TwoRobotsOneEdge() {
  JointModel m;
  m.rho = 10.0;
  Tier edge;
  edge.name = "edge";
  edge.kind = TierKind::kEdge;
  edge.time_s = 0.002;
  m.shared.push_back(edge);
  for (int r = 0; r < 2; ++r) {
    JointRobot rb;
    rb.name = "robot" + std::to_string(r + 1);
    rb.particles = 60;
    rb.deadline_s = 1.0;
    rb.own.name = rb.name;
    rb.own.time_s = 0.006;
    rb.own.cost = 0.01;
    rb.shared_cost = {0.01};
    m.robots.push_back(rb);
  }
  return m;
}

// Each robot alone sees the edge empty and splits 15 / 45 (0.09 s). Both alone splits
// together put 90 on the edge: 0.18 s for both robots. The joint decision balances the
// shared edge: 24 on each robot, 72 on the edge, 0.144 s, at the same cost.
TEST(JointSolverTest, ASharedEdgeIsLoadedByEveryRobot) {
  const JointModel m = TwoRobotsOneEdge();
  const SolveResult alone = Solve(RobotAloneModel(m, 0));
  ASSERT_EQ(alone.x, (std::vector<int64_t>{15, 45}));
  const JointSplit both_alone = {alone.x, alone.x};
  EXPECT_NEAR(JointMakespans(m, both_alone)[0], 0.18, 1e-12);
  const JointSolveResult joint = SolveJoint(m);
  ASSERT_EQ(joint.status, SolveStatus::kOptimal);
  EXPECT_EQ(joint.x, (JointSplit{{24, 36}, {24, 36}}));
  EXPECT_NEAR(joint.worst_makespan_s, 0.144, 1e-12);
  // A robot with a tight deadline: the edge holding its particles must finish in time.
  JointModel tight = m;
  tight.robots[1].deadline_s = 0.1;
  const JointSolveResult t = SolveJoint(tight);
  ASSERT_EQ(t.status, SolveStatus::kOptimal);
  EXPECT_LE(t.makespans_s[1], 0.1);
  EXPECT_TRUE(JointSplitFeasible(tight, t.x));
}

TEST(JointSolverTest, WorstRobotAndWeightedSumDiffer) {
  JointModel m = TwoRobotsOneEdge();
  m.robots[1].particles = 20;
  m.objective = JointObjective::kWeightedSum;
  m.robots[0].weight = 1.0;
  m.robots[1].weight = 5.0;
  const JointSolveResult weighted = SolveJoint(m);
  m.objective = JointObjective::kWorstRobot;
  const JointSolveResult worst = SolveJoint(m);
  ASSERT_EQ(weighted.status, SolveStatus::kOptimal);
  ASSERT_EQ(worst.status, SolveStatus::kOptimal);
  // The heavily weighted robot 2 is served faster under the weighted sum.
  EXPECT_LT(weighted.makespans_s[1], worst.makespans_s[1]);
}

TEST(JointSolverTest, DegradesToTheLargestFeasibleTotal) {
  JointModel m = TwoRobotsOneEdge();
  for (JointRobot& rb : m.robots) {
    rb.deadline_s = 0.06;  // robot: 10 particles; edge: 30 particles in all
    rb.min_particles = 10;
  }
  const JointSolveResult r = SolveJoint(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_TRUE(r.degraded);
  EXPECT_EQ(r.particles[0] + r.particles[1], 50);
  EXPECT_TRUE(JointSplitFeasible(m, r.x));
  for (JointRobot& rb : m.robots) rb.min_particles = 30;  // 60 > the 50 that fit
  EXPECT_EQ(SolveJoint(m).status, SolveStatus::kInfeasible);
}

TEST(JointSolverTest, RejectsBadInputByName) {
  JointModel m = TwoRobotsOneEdge();
  m.robots[1].shared_cost = {};
  EXPECT_THROW(
      {
        try {
          SolveJoint(m);
        } catch (const std::invalid_argument& e) {
          EXPECT_NE(std::string(e.what()).find("robots[1] (robot2).shared_cost"), std::string::npos)
              << e.what();
          throw;
        }
      },
      std::invalid_argument);
  m = TwoRobotsOneEdge();
  m.robots[0].weight = 0;
  EXPECT_NE(m.Validate().find("robots[0] (robot1).weight must be finite and > 0"), std::string::npos);
  m = TwoRobotsOneEdge();
  m.shared[0].serial_s = 0.001;
  EXPECT_NE(m.Validate().find("serial_s must be 0"), std::string::npos);
  m = TwoRobotsOneEdge();
  m.robots[0].min_particles = 61;
  EXPECT_NE(m.Validate().find("min_particles must be in [0, particles], got 61"), std::string::npos);
  m = TwoRobotsOneEdge();
  m.rho = -1;
  EXPECT_NE(m.Validate().find("joint.rho must be finite and >= 0, got -1"), std::string::npos);
}

TEST(JointSolverTest, ResultJson) {
  const JointSolveResult r = SolveJoint(TwoRobotsOneEdge());
  const std::string j = JointSolveResultToJson(r);
  EXPECT_EQ(j.rfind("{\"status\": \"optimal\", \"x\": [[", 0), 0u) << j;
  EXPECT_NE(j.find("\"particles\": [60, 60]"), std::string::npos) << j;
  JointSolveResult none;
  EXPECT_NE(JointSolveResultToJson(none).find("\"x\": null"), std::string::npos);
}

}  // namespace
}  // namespace fogslam_offload
