// The branch-and-bound solver against exhaustive enumeration on random instances (fixed
// seeds), plus hand-checked cases: ties, zero times, an unavailable cloud, X_min
// degradation, migration-aware re-decision, K > 3.
#include "fogslam_offload/solver.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"

namespace fogslam_offload {
namespace {

// Independent feasibility of one tier's count, straight from the model's constraints.
bool TierCountOk(const Model& m, int k, int64_t n) {
  const Tier& t = m.tiers[k];
  if (n == 0) return true;
  if (!t.available) return false;
  if (static_cast<double>(n) * t.time_s > m.deadline_s) return false;
  for (const Budget& b : t.budgets) {
    if (static_cast<double>(n) * b.per_particle > b.budget) return false;
  }
  return true;
}

struct Enumerated {
  bool feasible = false;
  int64_t particles = 0;
  double objective = 0.0;
  int64_t splits = 0;  // feasible splits of the chosen N
  // Second pass (when tie_window is set): the smallest makespan among the splits whose
  // objective is within the window of the optimum.
  double tie_window = -1.0;
  double tie_makespan = 0.0;
  bool tie_found = false;
};

// Tier i's migration time with x_i particles: joining ones at migrate_s, leaving ones at
// migrate_out_s (migrate_s when empty).
double MoveTime(const Model& m, const Migration& mig, int i, int64_t x) {
  const int64_t cur = m.tiers[i].available ? mig.current[i] : 0;
  const double out = mig.migrate_out_s.empty() ? mig.migrate_s[i] : mig.migrate_out_s[i];
  return x > cur ? static_cast<double>(x - cur) * mig.migrate_s[i]
                 : static_cast<double>(cur - x) * out;
}

// Every split of `n` over the tiers, recursively; returns the minimum objective.
void Enumerate(const Model& m, const Migration* mig, int64_t n, int k, std::vector<int64_t>* x,
               std::vector<int64_t>* max_count, Enumerated* best) {
  const int tiers = static_cast<int>(m.tiers.size());
  if (k == tiers - 1) {
    if (n > (*max_count)[k]) return;
    (*x)[k] = n;
    double cost = 0, time = 0, move = 0;
    for (int i = 0; i < tiers; ++i) {
      cost += m.tiers[i].cost * static_cast<double>((*x)[i]);
      time = std::max(time, static_cast<double>((*x)[i]) * m.tiers[i].time_s);
      if (mig != nullptr) move = std::max(move, MoveTime(m, *mig, i, (*x)[i]));
    }
    const double obj = cost + m.rho * time + m.rho * move;
    if (best->tie_window >= 0) {
      if (obj <= best->objective + best->tie_window &&
          (!best->tie_found || time < best->tie_makespan)) {
        best->tie_makespan = time;
        best->tie_found = true;
      }
      return;
    }
    if (!best->feasible || obj < best->objective) best->objective = obj;
    best->feasible = true;
    ++best->splits;
    return;
  }
  const int64_t top = std::min(n, (*max_count)[k]);
  for (int64_t v = 0; v <= top; ++v) {
    (*x)[k] = v;
    Enumerate(m, mig, n - v, k + 1, x, max_count, best);
  }
}

// The enumerated optimum, with the degradation rule applied by trying N = X, X-1, ...
// With `with_ties`, also finds the smallest makespan among the optimal splits.
Enumerated BruteForce(const Model& m, const Migration* mig = nullptr, bool with_ties = false) {
  const int tiers = static_cast<int>(m.tiers.size());
  std::vector<int64_t> max_count(tiers);
  for (int k = 0; k < tiers; ++k) {
    int64_t c = 0;
    while (c < m.particles && TierCountOk(m, k, c + 1)) ++c;
    max_count[k] = c;
  }
  const int64_t lowest = m.min_particles ? *m.min_particles : m.particles;
  for (int64_t n = m.particles; n >= lowest; --n) {
    Enumerated best;
    std::vector<int64_t> x(tiers, 0);
    Enumerate(m, mig, n, 0, &x, &max_count, &best);
    if (best.feasible) {
      best.particles = n;
      if (with_ties) {
        best.tie_window = 1e-12 * std::fabs(best.objective);
        std::vector<int64_t> y(tiers, 0);
        Enumerate(m, mig, n, 0, &y, &max_count, &best);
      }
      return best;
    }
  }
  return {};
}

// Checks a solver result against enumeration; returns "" or what differs.
std::string Compare(const Model& m, const SolveResult& r, const Enumerated& e,
                    const Migration* mig = nullptr) {
  if (!e.feasible) {
    return r.status == SolveStatus::kInfeasible ? "" : "solver found a split, enumeration none";
  }
  if (r.status != SolveStatus::kOptimal) {
    return std::string("status ") + SolveStatusName(r.status) + ", enumeration feasible";
  }
  if (r.particles != e.particles) {
    return "particles " + std::to_string(r.particles) + " vs " + std::to_string(e.particles);
  }
  int64_t sum = 0;
  for (size_t k = 0; k < r.x.size(); ++k) {
    sum += r.x[k];
    if (r.x[k] < 0 || !TierCountOk(m, static_cast<int>(k), r.x[k])) {
      return "tier " + std::to_string(k) + " count " + std::to_string(r.x[k]) + " infeasible";
    }
  }
  if (sum != r.particles) return "split does not sum to particles";
  // The reported objective is the split's own.
  double move = 0;
  if (mig != nullptr) {
    for (size_t k = 0; k < r.x.size(); ++k)
      move = std::max(move, MoveTime(m, *mig, static_cast<int>(k), r.x[k]));
  }
  const double own = SplitCost(m, r.x) + m.rho * SplitMakespan(m, r.x) + m.rho * move;
  if (std::fabs(own - r.objective) > 1e-12 * std::fabs(own)) return "objective is not the split's";
  if (std::fabs(r.objective - e.objective) > 1e-9 * std::fabs(e.objective) + 1e-300) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "objective %.17g vs enumerated %.17g", r.objective,
                  e.objective);
    return buf;
  }
  return "";
}

std::string Describe(const Model& m) {
  std::string s = "X=" + std::to_string(m.particles) +
                  " X_min=" + (m.min_particles ? std::to_string(*m.min_particles) : "none") +
                  " rho=" + std::to_string(m.rho) + " Tres=" + std::to_string(m.deadline_s);
  for (const Tier& t : m.tiers) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), " [%s T=%.17g W=%.17g%s cap=%lld]", t.name.c_str(), t.time_s,
                  t.cost, t.available ? "" : " down",
                  static_cast<long long>(TierCapacity(m, static_cast<int>(&t - &m.tiers[0]))));
    s += buf;
  }
  return s;
}

// Random values: sometimes zero, sometimes from a coarse grid (ties), else continuous.
class Draw {
 public:
  explicit Draw(uint64_t seed) : rng_(seed) {}
  double Value(double scale) {
    const double u = Uniform();
    if (u < 0.1) return 0.0;
    if (u < 0.4) return scale * static_cast<double>(Int(1, 4)) / 4.0;
    return scale * Uniform();
  }
  double Uniform() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  int64_t Int(int64_t lo, int64_t hi) {
    return std::uniform_int_distribution<int64_t>(lo, hi)(rng_);
  }
  bool Chance(double p) { return Uniform() < p; }

 private:
  std::mt19937_64 rng_;
};

PaperInputs RandomPaperInputs(Draw* d, int64_t x) {
  PaperInputs in;
  in.particles = x;
  if (d->Chance(0.3)) in.min_particles = d->Int(0, x);
  in.rho = d->Chance(0.1) ? 0.0 : std::pow(10.0, d->Uniform() * 4 - 2);
  in.robot_process_s = d->Value(0.05);
  in.edge_process_s = d->Value(0.01);
  in.cloud_process_s = d->Value(0.005);
  in.robot_to_edge_s = d->Value(0.002);
  in.edge_to_cloud_s = d->Value(0.01);
  in.edge_to_robot_s = d->Value(0.001);
  in.cloud_to_edge_s = d->Value(0.005);
  in.robot_energy_j = d->Value(1.0);
  in.comm_energy_j = d->Value(0.2);
  in.energy_factor = d->Value(1.0);
  in.energy_budget_j = d->Value(static_cast<double>(x));
  in.edge_cost = d->Value(1.0);
  in.cloud_cost = d->Value(1.0);
  in.edge_cost_weight = d->Value(1.0);
  in.cloud_cost_weight = d->Value(1.0);
  // Deadlines from "everything fits easily" down to "nothing fits".
  in.deadline_s = d->Chance(0.05) ? 0.0 : static_cast<double>(x) * 0.03 * d->Uniform();
  in.cloud_available = !d->Chance(0.2);
  if (d->Chance(0.15)) {  // ties: the cloud is a copy of the edge
    in.cloud_process_s = in.edge_process_s;
    in.edge_to_cloud_s = 0;
    in.cloud_to_edge_s = 0;
    in.cloud_cost = in.edge_cost;
    in.cloud_cost_weight = in.edge_cost_weight;
  }
  return in;
}

Model RandomKTierModel(Draw* d, int workers, int64_t x) {
  OffloadInputs in = ToOffloadInputs(RandomPaperInputs(d, x));
  in.workers.clear();
  for (int w = 0; w < workers; ++w) {
    WorkerInputs wi;
    wi.name = "w" + std::to_string(w);
    wi.kind = d->Chance(0.5) ? TierKind::kEdge : TierKind::kCloud;
    wi.process_s = d->Value(0.02);
    wi.send_s = d->Value(0.005);
    wi.return_s = d->Value(0.005);
    wi.cost = d->Value(1.0);
    wi.cost_weight = d->Value(1.0);
    wi.available = !d->Chance(0.15);
    in.workers.push_back(wi);
  }
  return BuildModel(in);
}

TEST(SolverTest, MatchesEnumerationOnRandomThreeTierInstances) {
  Draw d(20261213);
  int checked = 0, infeasible = 0, degraded = 0, choices = 0;
  for (int i = 0; i < 9000; ++i) {
    const int64_t x = i < 3000 ? d.Int(0, 12) : (i < 8000 ? d.Int(13, 200) : d.Int(201, 1200));
    const Model m = BuildModel(ToOffloadInputs(RandomPaperInputs(&d, x)));
    const SolveResult r = Solve(m);
    const Enumerated e = BruteForce(m, nullptr, /*with_ties=*/true);
    const std::string diff = Compare(m, r, e);
    ASSERT_EQ(diff, "") << "instance " << i << ": " << Describe(m);
    // The documented tie rule: among optimal splits, the smallest makespan.
    if (e.feasible) {
      ASSERT_TRUE(e.tie_found);
      ASSERT_EQ(r.makespan_s, e.tie_makespan) << "instance " << i << ": " << Describe(m);
    }
    ++checked;
    infeasible += !e.feasible;
    degraded += r.degraded;
    choices += e.splits > 1;
  }
  EXPECT_EQ(checked, 9000);
  EXPECT_GT(choices, 5000) << "too few instances with a real choice";
  // The generator must cover both verdicts and degradation, or the test proves little.
  EXPECT_GT(infeasible, 300);
  EXPECT_GT(degraded, 100);
}

TEST(SolverTest, MatchesEnumerationAtLargeX) {
  Draw d(77);
  int feasible = 0;
  int64_t max_splits = 0;
  for (int i = 0; i < 12; ++i) {
    const int64_t x = i < 6 ? 10000 : d.Int(3000, 10000);
    PaperInputs in = RandomPaperInputs(&d, x);
    in.min_particles.reset();
    in.deadline_s = static_cast<double>(x) * 0.01 * (0.2 + d.Uniform());
    const Model m = BuildModel(ToOffloadInputs(in));
    const SolveResult r = Solve(m);
    const Enumerated e = BruteForce(m);
    ASSERT_EQ(Compare(m, r, e), "") << "instance " << i << ": " << Describe(m);
    feasible += e.feasible;
    max_splits = std::max(max_splits, e.splits);
  }
  EXPECT_GE(feasible, 6);
  EXPECT_GT(max_splits, 1000000) << "the large instances must have many splits to choose from";
}

TEST(SolverTest, MatchesEnumerationWithMoreTiers) {
  Draw d(4242);
  int choices = 0;
  for (int i = 0; i < 1500; ++i) {
    const int workers = static_cast<int>(d.Int(3, 7));  // K = 4 .. 8
    const int64_t max_x = workers <= 3 ? 60 : (workers <= 4 ? 30 : (workers <= 5 ? 18 : 11));
    const Model m = RandomKTierModel(&d, workers, d.Int(0, max_x));
    const SolveResult r = Solve(m);
    const Enumerated e = BruteForce(m, nullptr, /*with_ties=*/true);
    ASSERT_EQ(Compare(m, r, e), "") << "instance " << i << ": " << Describe(m);
    if (e.feasible)
      ASSERT_EQ(r.makespan_s, e.tie_makespan) << "instance " << i << ": " << Describe(m);
    choices += e.splits > 1;
  }
  EXPECT_GT(choices, 800) << "too few instances with a real choice";
}

TEST(SolverTest, MigrationAwareMatchesEnumeration) {
  Draw d(99);
  int choices = 0;
  for (int i = 0; i < 1500; ++i) {
    const bool k3 = i < 1000;
    const int64_t x = k3 ? d.Int(0, 80) : d.Int(0, 12);
    Model m = k3 ? BuildModel(ToOffloadInputs(RandomPaperInputs(&d, x)))
                 : RandomKTierModel(&d, static_cast<int>(d.Int(3, 4)), x);
    Migration mig;
    // A current split of X particles over the tiers (any tier, also an unavailable one).
    mig.current.assign(m.tiers.size(), 0);
    for (int64_t p = 0; p < x; ++p)
      ++mig.current[d.Int(0, static_cast<int64_t>(m.tiers.size()) - 1)];
    for (size_t k = 0; k < m.tiers.size(); ++k) {
      mig.migrate_s.push_back(k == 1 ? 0.0 : d.Value(0.05));  // tier 1 is the hub
    }
    const SolveResult r = Solve(m, {}, &mig);
    const Enumerated e = BruteForce(m, &mig);
    ASSERT_EQ(Compare(m, r, e, &mig), "") << "instance " << i << ": " << Describe(m);
    choices += e.splits > 1;
  }
  EXPECT_GT(choices, 800) << "too few instances with a real choice";
}

TEST(SolverTest, AsymmetricMigrationMatchesEnumeration) {
  // Joining a tier costs the receiver's replay, leaving it only the link: separate costs.
  Draw d(123);
  int choices = 0, differs = 0;
  for (int i = 0; i < 1500; ++i) {
    const bool k3 = i < 1000;
    const int64_t x = k3 ? d.Int(0, 80) : d.Int(0, 12);
    Model m = k3 ? BuildModel(ToOffloadInputs(RandomPaperInputs(&d, x)))
                 : RandomKTierModel(&d, static_cast<int>(d.Int(3, 4)), x);
    Migration mig;
    mig.current.assign(m.tiers.size(), 0);
    for (int64_t p = 0; p < x; ++p)
      ++mig.current[d.Int(0, static_cast<int64_t>(m.tiers.size()) - 1)];
    for (size_t k = 0; k < m.tiers.size(); ++k) {
      mig.migrate_s.push_back(d.Value(0.05));
      mig.migrate_out_s.push_back(k == 1 ? 0.0 : d.Value(0.01));
    }
    const SolveResult r = Solve(m, {}, &mig);
    const Enumerated e = BruteForce(m, &mig);
    ASSERT_EQ(Compare(m, r, e, &mig), "") << "instance " << i << ": " << Describe(m);
    choices += e.splits > 1;
    // The same instance with symmetric costs (migrate_out_s = migrate_s) is another problem.
    Migration sym = mig;
    sym.migrate_out_s.clear();
    const SolveResult rs = Solve(m, {}, &sym);
    differs += rs.x != r.x;
  }
  EXPECT_GT(choices, 800) << "too few instances with a real choice";
  EXPECT_GT(differs, 50) << "leaving costs never changed a decision";
}

PaperInputs Basic() {
  PaperInputs in;
  in.particles = 30;
  in.rho = 1.0;
  in.robot_process_s = 0.05;
  in.edge_process_s = 0.01;
  in.cloud_process_s = 0.005;
  in.robot_to_edge_s = 0.001;
  in.edge_to_cloud_s = 0.004;
  in.edge_to_robot_s = 0.001;
  in.cloud_to_edge_s = 0.004;
  in.robot_energy_j = 0.5;
  in.comm_energy_j = 0.1;
  in.energy_factor = 0.5;
  in.energy_budget_j = 100.0;
  in.edge_cost = 0.2;
  in.cloud_cost = 0.1;
  in.edge_cost_weight = 1.0;
  in.cloud_cost_weight = 1.0;
  in.deadline_s = 10.0;
  return in;
}

TEST(SolverTest, CheapLeavingMovesParticlesOffASlowReceiver) {
  // Robot overloaded: with symmetric costs, leaving the robot is charged its expensive
  // replay-in cost and nothing moves; charged only the link, particles leave it.
  PaperInputs in = Basic();
  in.particles = 20;
  in.robot_energy_j = 0.0;  // time only, as in the paper's experiment
  in.comm_energy_j = 0.0;
  in.edge_cost = 0.0;
  in.cloud_cost = 0.0;
  in.robot_to_edge_s = in.edge_to_cloud_s = in.edge_to_robot_s = in.cloud_to_edge_s = 0.0;
  in.robot_process_s = 0.004;
  in.edge_process_s = 0.002;
  in.cloud_process_s = 0.001;
  const Model m = BuildModel(ToOffloadInputs(in));
  Migration mig;
  mig.current = {10, 0, 10};
  mig.migrate_s = {0.02, 0.0, 0.0005};
  const SolveResult sym = Solve(m, {}, &mig);
  ASSERT_EQ(sym.x.size(), 3u);
  EXPECT_EQ(sym.x[0], 10) << SolveResultToJson(sym);
  mig.migrate_out_s = {0.0001, 0.0, 0.0001};
  const SolveResult asym = Solve(m, {}, &mig);
  ASSERT_EQ(asym.x.size(), 3u);
  EXPECT_LT(asym.x[0], 10) << SolveResultToJson(asym);
  EXPECT_LT(asym.objective, sym.objective);
  mig.migrate_out_s = {0.0001, -1.0, 0.0001};
  EXPECT_THROW(Solve(m, {}, &mig), std::invalid_argument);
  mig.migrate_out_s = {0.0001};
  EXPECT_THROW(Solve(m, {}, &mig), std::invalid_argument);
}

TEST(SolverTest, PureMakespanBalancesTiers) {
  // Costs zero, rho = 1: min max(0.05 x1, 0.012 x2, 0.015 x3) with x1+x2+x3 = 30.
  PaperInputs in = Basic();
  in.robot_energy_j = 0;
  in.comm_energy_j = 0;
  in.edge_cost = in.cloud_cost = 0;
  const Model m = BuildModel(ToOffloadInputs(in));
  EXPECT_DOUBLE_EQ(m.tiers[1].time_s, 0.01 + 0.001 + 0.001);
  EXPECT_DOUBLE_EQ(m.tiers[2].time_s, 0.005 + 0.001 + 0.004 + 0.004 + 0.001);
  const SolveResult r = Solve(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  // Enumerated by hand: (4, 14, 12) has makespan max(0.2, 0.168, 0.18) = 0.2, and no split
  // reaches below 0.2: x1 <= 3 leaves 27 for edge+cloud, whose best is 0.216 (18, 9) ...
  EXPECT_NEAR(r.makespan_s, BruteForce(m).objective, 1e-12);
  EXPECT_EQ(r.x[0] + r.x[1] + r.x[2], 30);
}

TEST(SolverTest, TiesAreBrokenDeterministically) {
  // Edge and cloud identical: an odd count splits with the extra particle on the edge.
  PaperInputs in = Basic();
  in.particles = 31;
  in.energy_budget_j = 0;  // the robot holds nothing
  in.cloud_process_s = in.edge_process_s;
  in.edge_to_cloud_s = in.cloud_to_edge_s = 0;
  in.cloud_cost = in.edge_cost;
  const Model m = BuildModel(ToOffloadInputs(in));
  const SolveResult a = Solve(m);
  const SolveResult b = Solve(m);
  ASSERT_EQ(a.status, SolveStatus::kOptimal);
  EXPECT_EQ(a.x, (std::vector<int64_t>{0, 16, 15}));
  EXPECT_EQ(a.x, b.x);
  // rho = 0 and equal costs: every split ties on the objective; the smallest makespan wins.
  PaperInputs flat = in;
  flat.rho = 0;
  const SolveResult c = Solve(BuildModel(ToOffloadInputs(flat)));
  EXPECT_EQ(c.x, (std::vector<int64_t>{0, 16, 15}));
}

TEST(SolverTest, ZeroTimesAndZeroCosts) {
  PaperInputs in = Basic();
  in.robot_process_s = in.edge_process_s = in.cloud_process_s = 0;
  in.robot_to_edge_s = in.edge_to_cloud_s = in.edge_to_robot_s = in.cloud_to_edge_s = 0;
  in.deadline_s = 0;  // met by a zero makespan
  const Model m = BuildModel(ToOffloadInputs(in));
  const SolveResult r = Solve(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_EQ(r.makespan_s, 0.0);
  // Cheapest per particle: cloud (0.1 + 0.1) < edge (0.1 + 0.2) < robot (0.5).
  EXPECT_EQ(r.x, (std::vector<int64_t>{0, 0, 30}));
  EXPECT_NEAR(r.objective, 30 * 0.2, 1e-12);
}

TEST(SolverTest, UnavailableCloudGetsNothing) {
  PaperInputs in = Basic();
  in.cloud_available = false;
  const Model m = BuildModel(ToOffloadInputs(in));
  const SolveResult r = Solve(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_EQ(r.x[2], 0);
  EXPECT_EQ(Compare(m, r, BruteForce(m)), "");
}

TEST(SolverTest, InfeasibleWithoutMinimumAndDegradedWithIt) {
  PaperInputs in = Basic();
  in.particles = 100;
  in.deadline_s = 0.1;  // robot <= 2, edge <= 8, cloud <= 6 particles
  in.cloud_available = true;
  Model m = BuildModel(ToOffloadInputs(in));
  EXPECT_EQ(TierCapacity(m, 0), 2);
  EXPECT_EQ(TierCapacity(m, 1), 8);
  EXPECT_EQ(TierCapacity(m, 2), 6);
  SolveResult r = Solve(m);
  EXPECT_EQ(r.status, SolveStatus::kInfeasible);
  EXPECT_TRUE(r.x.empty());
  m.min_particles = 10;
  r = Solve(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_TRUE(r.degraded);
  EXPECT_EQ(r.particles, 16);
  EXPECT_EQ(r.x, (std::vector<int64_t>{2, 8, 6}));
  m.min_particles = 17;
  EXPECT_EQ(Solve(m).status, SolveStatus::kInfeasible);
}

TEST(SolverTest, RobotEnergyBudgetCapsTheRobot) {
  PaperInputs in = Basic();
  in.robot_energy_j = 0.0;  // the robot is free...
  in.energy_factor = 2.5;   // ...but x1 * 2.5 <= 10 J
  in.energy_budget_j = 10.0;
  in.rho = 0.0;
  const Model m = BuildModel(ToOffloadInputs(in));
  EXPECT_EQ(TierCapacity(m, 0), 4);
  const SolveResult r = Solve(m);
  EXPECT_EQ(r.x[0], 4);
}

TEST(SolverTest, MigrationKeepsParticlesWhereTheyAre) {
  // Without migration cost the cloud is best; a slow cloud link keeps the current split.
  PaperInputs in = Basic();
  in.rho = 1.0;
  const Model m = BuildModel(ToOffloadInputs(in));
  const SolveResult fresh = Solve(m);
  Migration mig;
  mig.current = {0, 30, 0};
  mig.migrate_s = {0.5, 0.0, 0.5};
  const SolveResult stay = Solve(m, {}, &mig);
  ASSERT_EQ(stay.status, SolveStatus::kOptimal);
  EXPECT_NE(fresh.x, stay.x);
  EXPECT_EQ(stay.x, (std::vector<int64_t>{0, 30, 0}));
  EXPECT_EQ(stay.migration_s, 0.0);
  EXPECT_EQ(Compare(m, stay, BruteForce(m, &mig), &mig), "");
}

TEST(SolverTest, NodeLimitReportsBestFound) {
  PaperInputs in = Basic();
  in.particles = 5000;
  in.deadline_s = 1000;
  in.energy_budget_j = 1e9;
  const Model m = BuildModel(ToOffloadInputs(in));
  SolveOptions opt;
  opt.node_limit = 1;
  const SolveResult r = Solve(m, opt);
  EXPECT_EQ(r.status, SolveStatus::kLimit);
  EXPECT_EQ(r.x[0] + r.x[1] + r.x[2], 5000);
  const SolveResult full = Solve(m);
  ASSERT_EQ(full.status, SolveStatus::kOptimal);
  EXPECT_GT(full.nodes, 1);
  EXPECT_LE(full.objective, r.objective);
}

TEST(SolverTest, RejectsBadOptionsAndMigration) {
  const Model m = BuildModel(ToOffloadInputs(Basic()));
  SolveOptions opt;
  opt.node_limit = 0;
  EXPECT_THROW(Solve(m, opt), std::invalid_argument);
  Migration mig;
  mig.current = {1, 2};
  mig.migrate_s = {0, 0, 0};
  try {
    Solve(m, {}, &mig);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("migration.current"), std::string::npos) << e.what();
  }
  mig.current = {10, 10, 10};
  mig.migrate_s = {0, -1, 0};
  EXPECT_THROW(Solve(m, {}, &mig), std::invalid_argument);
  // A hand-built model is checked too.
  Model bad = m;
  bad.tiers[2].time_s = -0.5;
  try {
    Solve(bad);
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("model.tiers[2] (cloud).time_s must be >= 0"),
              std::string::npos)
        << e.what();
  }
  bad = m;
  bad.tiers[0].budgets[0].budget = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Solve(bad), std::invalid_argument);
}

TEST(SolverTest, ResultJsonHasTheIssueKeys) {
  const Model m = BuildModel(ToOffloadInputs(Basic()));
  const std::string j = SolveResultToJson(Solve(m));
  for (const char* key : {"\"status\": \"optimal\"", "\"x\": [", "\"particles\": 30",
                          "\"objective\": ", "\"makespan_s\": ", "\"nodes\": ", "\"solve_us\": "}) {
    EXPECT_NE(j.find(key), std::string::npos) << key << " in " << j;
  }
  PaperInputs in = Basic();
  in.deadline_s = 0;
  const std::string inf = SolveResultToJson(Solve(BuildModel(ToOffloadInputs(in))));
  EXPECT_NE(inf.find("\"status\": \"infeasible\", \"x\": null"), std::string::npos) << inf;
}

}  // namespace
}  // namespace fogslam_offload
