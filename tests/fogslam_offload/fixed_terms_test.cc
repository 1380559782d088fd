// The per-step extension of the model (docs/offload.md "Per-step terms"): a fixed time
// F_k (overlapping, in the max) and a serial time H_k (added) charged once per step when
// tier k holds particles. The solver against exhaustive
// enumeration on random instances with fixed terms (fixed seeds), the bound of every
// subset search is valid, the paper's instance (all F_k = 0) is unchanged, and the fixed
// terms make one tier win at a small particle count while a split wins at a large one.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "fogslam_offload/model.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {
namespace {

// Independent of the solver: straight from the model's definition.
bool CountOk(const Model& m, int k, int64_t n) {
  const Tier& t = m.tiers[k];
  if (n == 0) return true;
  if (!t.available) return false;
  if (t.fixed_s + static_cast<double>(n) * t.time_s > m.deadline_s) return false;
  for (const Budget& b : t.budgets)
    if (static_cast<double>(n) * b.per_particle > b.budget) return false;
  return true;
}

double Time(const Model& m, const std::vector<int64_t>& x) {
  double t = 0, serial = 0;
  int used = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    if (x[k] <= 0) continue;
    t = std::max(t, m.tiers[k].fixed_s + static_cast<double>(x[k]) * m.tiers[k].time_s);
    serial += m.tiers[k].serial_s;
    ++used;
  }
  return used >= 2 ? t + serial : t;  // H_k only in a split over two or more tiers
}

double Move(const Model& m, const Migration* mig, const std::vector<int64_t>& x) {
  if (mig == nullptr) return 0;
  double t = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    const int64_t cur = m.tiers[k].available ? mig->current[k] : 0;
    t = std::max(t, static_cast<double>(std::llabs(x[k] - cur)) * mig->migrate_s[k]);
  }
  return t;
}

struct Best {
  bool feasible = false;
  int64_t particles = 0;
  double objective = 0;
};

void Walk(const Model& m, const Migration* mig, int64_t n, size_t k, std::vector<int64_t>* x,
          Best* best) {
  if (k + 1 == m.tiers.size()) {
    if (!CountOk(m, static_cast<int>(k), n)) return;
    (*x)[k] = n;
    double cost = 0;
    for (size_t i = 0; i < x->size(); ++i) cost += m.tiers[i].cost * static_cast<double>((*x)[i]);
    const double obj = cost + m.rho * Time(m, *x) + m.rho * Move(m, mig, *x);
    if (!best->feasible || obj < best->objective) best->objective = obj;
    best->feasible = true;
    return;
  }
  for (int64_t v = 0; v <= n; ++v) {
    if (!CountOk(m, static_cast<int>(k), v)) break;  // feasibility is monotone in v
    (*x)[k] = v;
    Walk(m, mig, n - v, k + 1, x, best);
  }
}

Best Enumerate(const Model& m, const Migration* mig = nullptr) {
  const int64_t lowest = m.min_particles ? *m.min_particles : m.particles;
  for (int64_t n = m.particles; n >= lowest; --n) {
    Best b;
    std::vector<int64_t> x(m.tiers.size(), 0);
    Walk(m, mig, n, 0, &x, &b);
    if (b.feasible) {
      b.particles = n;
      return b;
    }
  }
  return {};
}

class Draw {
 public:
  explicit Draw(uint64_t seed) : rng_(seed) {}
  double U() { return std::uniform_real_distribution<double>(0.0, 1.0)(rng_); }
  int64_t Int(int64_t lo, int64_t hi) {
    return std::uniform_int_distribution<int64_t>(lo, hi)(rng_);
  }
  // Sometimes 0, sometimes on a coarse grid (ties), else continuous.
  double Value(double scale) {
    const double u = U();
    if (u < 0.15) return 0.0;
    if (u < 0.4) return scale * static_cast<double>(Int(1, 4)) / 4.0;
    return scale * U();
  }

 private:
  std::mt19937_64 rng_;
};

OffloadInputs RandomInputs(Draw* d, int workers, int64_t x) {
  OffloadInputs in;
  in.particles = x;
  if (d->U() < 0.3) in.min_particles = d->Int(0, x);
  in.rho = d->U() < 0.1 ? 0.0 : std::pow(10.0, d->U() * 4 - 1);
  in.deadline_s = d->U() < 0.05 ? 0.0 : 0.02 + static_cast<double>(x) * 0.01 * d->U();
  in.robot.process_s = d->Value(0.01);
  in.robot.energy_per_particle_j = d->Value(0.01);
  in.robot.energy_budget_j = d->U() < 0.7 ? 1e9 : d->Value(0.01 * static_cast<double>(x));
  in.robot.step_overhead_s = d->Value(0.01);
  in.robot.step_send_s = d->Value(0.002);
  in.robot.step_serial_s = d->Value(0.004);
  in.robot.available = d->U() > 0.1;
  for (int w = 0; w < workers; ++w) {
    WorkerInputs wi;
    wi.name = "w" + std::to_string(w);
    wi.kind = d->U() < 0.5 ? TierKind::kEdge : TierKind::kCloud;
    wi.process_s = d->Value(0.005);
    wi.return_s = d->Value(0.0005);
    wi.step_send_s = d->Value(0.01);
    wi.step_return_s = d->Value(0.002);
    wi.step_overhead_s = d->Value(0.01);
    wi.step_serial_s = d->Value(0.004);
    wi.cost = d->Value(0.01);
    wi.cost_weight = 1.0;
    wi.available = d->U() > 0.15;
    in.workers.push_back(wi);
  }
  return in;
}

TEST(FixedTermsTest, MatchesEnumerationOnRandomInstances) {
  Draw d(20261214);
  int checked = 0, infeasible = 0, one_tier = 0, split = 0, with_fixed = 0;
  for (int i = 0; i < 4000; ++i) {
    const int workers = i < 3000 ? 2 : 3;
    const int64_t x = i < 1500 ? d.Int(0, 10) : d.Int(11, workers == 2 ? 60 : 25);
    const Model m = BuildModel(RandomInputs(&d, workers, x));
    with_fixed += HasFixedTerms(m);
    const SolveResult r = Solve(m);
    const Best e = Enumerate(m);
    if (!e.feasible) {
      ASSERT_EQ(r.status, SolveStatus::kInfeasible) << "instance " << i;
      ++infeasible;
      continue;
    }
    ASSERT_EQ(r.status, SolveStatus::kOptimal) << "instance " << i;
    ASSERT_EQ(r.particles, e.particles) << "instance " << i;
    int64_t sum = 0, used = 0;
    for (size_t k = 0; k < r.x.size(); ++k) {
      ASSERT_TRUE(CountOk(m, static_cast<int>(k), r.x[k])) << "instance " << i << " tier " << k;
      sum += r.x[k];
      used += r.x[k] > 0;
    }
    ASSERT_EQ(sum, r.particles) << "instance " << i;
    // The reported terms are the split's own, and the objective is the enumerated optimum.
    ASSERT_DOUBLE_EQ(r.makespan_s, Time(m, r.x)) << "instance " << i;
    ASSERT_NEAR(r.objective, SplitCost(m, r.x) + m.rho * Time(m, r.x),
                1e-12 * std::fabs(r.objective))
        << "instance " << i;
    ASSERT_NEAR(r.objective, e.objective, 1e-9 * std::fabs(e.objective) + 1e-300)
        << "instance " << i;
    ++checked;
    one_tier += used == 1;
    split += used > 1;
  }
  EXPECT_GT(with_fixed, 3500);
  EXPECT_GT(infeasible, 100);
  EXPECT_GT(one_tier, 500);
  EXPECT_GT(split, 500);
  EXPECT_GT(checked, 3000);
}

TEST(FixedTermsTest, MigrationAwareMatchesEnumeration) {
  Draw d(77);
  int checked = 0, stayed = 0;
  for (int i = 0; i < 1500; ++i) {
    const int64_t x = d.Int(1, 40);
    const Model m = BuildModel(RandomInputs(&d, 2, x));
    Migration mig;
    int64_t left = x;
    for (size_t k = 0; k < m.tiers.size(); ++k) {
      const int64_t c = k + 1 == m.tiers.size() ? left : d.Int(0, left);
      mig.current.push_back(c);
      left -= c;
      mig.migrate_s.push_back(k == 1 ? 0.0 : d.Value(0.02));
    }
    const SolveResult r = Solve(m, {}, &mig);
    const Best e = Enumerate(m, &mig);
    if (!e.feasible) {
      ASSERT_EQ(r.status, SolveStatus::kInfeasible) << "instance " << i;
      continue;
    }
    ASSERT_EQ(r.status, SolveStatus::kOptimal) << "instance " << i;
    ASSERT_NEAR(r.objective, e.objective, 1e-9 * std::fabs(e.objective) + 1e-300)
        << "instance " << i;
    ASSERT_NEAR(r.objective, SplitCost(m, r.x) + m.rho * Time(m, r.x) + m.rho * Move(m, &mig, r.x),
                1e-12 * std::fabs(r.objective))
        << "instance " << i;
    stayed += r.x == mig.current;
    ++checked;
  }
  EXPECT_GT(checked, 1200);
  EXPECT_GT(stayed, 50);  // migration charged: staying put must win sometimes
}

// The bound the search prunes with: for limits (t, m), the cheapest split with makespan
// <= t and migration <= m costs at least G(t, m), so every split x has
// objective(x) >= G(makespan(x), migration(x)) + rho * (makespan(x) + migration(x)).
// With fixed terms a subset's makespan is at least the largest F_k of its tiers plus their
// H_k: no split is cheaper than the solver's optimum, checked on every split of small
// instances.
TEST(FixedTermsTest, NoSplitBeatsTheSolversObjective) {
  Draw d(5);
  for (int i = 0; i < 300; ++i) {
    const Model m = BuildModel(RandomInputs(&d, 2, d.Int(1, 30)));
    const SolveResult r = Solve(m);
    if (r.status != SolveStatus::kOptimal || r.degraded) continue;
    for (int64_t a = 0; a <= m.particles; ++a) {
      for (int64_t b = 0; a + b <= m.particles; ++b) {
        const std::vector<int64_t> x = {a, b, m.particles - a - b};
        bool ok = true;
        for (int k = 0; k < 3; ++k) ok = ok && CountOk(m, k, x[k]);
        if (!ok) continue;
        const double obj = SplitCost(m, x) + m.rho * SplitMakespan(m, x);
        ASSERT_GE(obj, r.objective - 1e-12 * std::fabs(r.objective))
            << "instance " << i << " split " << a << "/" << b;
        // SplitMakespan charges F_k only where x_k > 0, and H_k only there and only when
        // two or more tiers are used.
        ASSERT_DOUBLE_EQ(SplitMakespan(m, x), Time(m, x));
      }
    }
  }
}

// The paper's instance: the fixed terms at 0 (absent keys) give the same answer as the
// model without them, node for node.
TEST(FixedTermsTest, PaperInstanceUnchanged) {
  const std::string json =
      "{\"X\": 120, \"X_min\": null, \"rho\": 1000, \"Pr\": 0.00262, \"Pe\": 0.00138,"
      " \"Pc\": 0.00084, \"Ore\": 0.00024, \"Oec\": 0.0016, \"Ler\": 0.000024,"
      " \"Lce\": 0.00016, \"Er\": 0, \"Eo\": 0, \"omega\": 0, \"Ethr\": 1e9, \"Ce\": 0,"
      " \"Cc\": 0, \"alpha\": 0, \"beta\": 0, \"Tres\": 0.1, \"cloud_available\": true}";
  const PaperInputs in = ParsePaperInputs(json);
  EXPECT_EQ(in.robot_step_s, 0.0);
  EXPECT_EQ(in.cloud_step_s, 0.0);
  EXPECT_EQ(PaperInputsToJson(in).find("Fc"), std::string::npos);
  const Model m = BuildModel(ToOffloadInputs(in));
  EXPECT_FALSE(HasFixedTerms(m));
  const SolveResult r = Solve(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  // Explicit zeros are the same instance.
  PaperInputs zeros =
      ParsePaperInputs(json.substr(0, json.size() - 1) + ", \"Fr\": 0, \"Fe\": 0, \"Fc\": 0}");
  const SolveResult z = Solve(BuildModel(ToOffloadInputs(zeros)));
  EXPECT_EQ(z.x, r.x);
  EXPECT_EQ(z.nodes, r.nodes);
  EXPECT_EQ(z.objective, r.objective);
}

TEST(FixedTermsTest, OptionalKeysParseAndRoundTrip) {
  const std::string base =
      "{\"X\": 10, \"X_min\": null, \"rho\": 1, \"Pr\": 0.003, \"Pe\": 0.001, \"Pc\": 0.0007,"
      " \"Ore\": 0, \"Oec\": 0, \"Ler\": 0, \"Lce\": 0, \"Er\": 0, \"Eo\": 0, \"omega\": 0,"
      " \"Ethr\": 1e9, \"Ce\": 0, \"Cc\": 0, \"alpha\": 0, \"beta\": 0, \"Tres\": 0.1,"
      " \"cloud_available\": true";
  const PaperInputs in = ParsePaperInputs(base + ", \"Fe\": 0.001, \"Fc\": 0.0025, \"Hc\": 0.002}");
  EXPECT_EQ(in.edge_step_s, 0.001);
  EXPECT_EQ(in.cloud_step_s, 0.0025);
  EXPECT_EQ(in.cloud_serial_s, 0.002);
  EXPECT_EQ(in.robot_step_s, 0.0);
  const PaperInputs back = ParsePaperInputs(PaperInputsToJson(in));
  EXPECT_EQ(back.cloud_step_s, in.cloud_step_s);
  EXPECT_EQ(back.edge_step_s, in.edge_step_s);
  EXPECT_EQ(back.cloud_serial_s, in.cloud_serial_s);
  const Model m = BuildModel(ToOffloadInputs(in));
  EXPECT_EQ(m.tiers[2].fixed_s, 0.0025);
  EXPECT_EQ(m.tiers[2].serial_s, 0.002);
  EXPECT_THROW(ParsePaperInputs(base + ", \"Fx\": 1}"), std::invalid_argument);
  try {
    ParsePaperInputs(base + ", \"Fc\": -1}");
    FAIL() << "negative Fc accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"Fc\""), std::string::npos) << e.what();
  }
  try {
    ParsePaperInputs(base + ", \"Fr\": \"x\"}");
    FAIL() << "string Fr accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("\"Fr\""), std::string::npos) << e.what();
  }
}

// Measured-like numbers (intel, docs/results.md): Pr 2.6, Pe 1.4, Pc 0.84 ms per particle;
// a tier's step costs about 1 ms alone and a few ms more per tier when several are used
// (the serial term, charged only to a split over two or more tiers).
// At 10 particles the paper's model splits (every tier gets a few), with the per-step
// terms one tier takes all; at 120 a split still wins.
TEST(FixedTermsTest, FixedTermsMakeOneTierWinAtSmallCounts) {
  OffloadInputs in;
  in.rho = 1000;
  in.deadline_s = 0.1;
  in.robot.process_s = 0.0026;
  in.robot.energy_budget_j = 1e9;
  WorkerInputs edge, cloud;
  edge.name = "edge";
  edge.kind = TierKind::kEdge;
  edge.process_s = 0.0014;
  cloud.name = "cloud";
  cloud.kind = TierKind::kCloud;
  cloud.process_s = 0.00084;
  cloud.return_s = 0.00002;  // 40 result bytes per particle at 15 Mbit/s
  in.workers = {edge, cloud};
  in.particles = 10;
  const SolveResult paper = Solve(BuildModel(in));
  ASSERT_EQ(paper.status, SolveStatus::kOptimal);
  int used = 0;
  for (int64_t v : paper.x) used += v > 0;
  EXPECT_GE(used, 2) << "without per-step terms 10 particles are split";

  in.robot.step_overhead_s = 0.004;  // the robot's throttled wake-up
  in.robot.step_serial_s = 0.0035;
  in.workers[0].step_overhead_s = 0.001;
  in.workers[0].step_serial_s = 0.0035;
  in.workers[1].step_send_s = 0.0006;  // a 1.1 kB scan at 15 Mbit/s
  in.workers[1].step_overhead_s = 0.0004;
  in.workers[1].step_serial_s = 0.0035;
  const SolveResult fixed = Solve(BuildModel(in));
  ASSERT_EQ(fixed.status, SolveStatus::kOptimal);
  EXPECT_EQ(fixed.x, (std::vector<int64_t>{0, 0, 10}));
  // One tier is not charged its serial term: its block is its own finish.
  EXPECT_NEAR(fixed.makespan_s, 0.001 + 10 * 0.00086, 1e-12);

  in.particles = 120;
  const SolveResult large = Solve(BuildModel(in));
  ASSERT_EQ(large.status, SolveStatus::kOptimal);
  used = 0;
  for (int64_t v : large.x) used += v > 0;
  EXPECT_EQ(used, 3) << "at 120 every tier is used";
  EXPECT_LT(large.makespan_s, 0.001 + 120 * 0.00086);
}

// A fixed term larger than the deadline rules the tier out, however few its particles.
TEST(FixedTermsTest, FixedTermBeyondTheDeadlineExcludesTheTier) {
  OffloadInputs in;
  in.particles = 5;
  in.rho = 1;
  in.deadline_s = 0.01;
  in.robot.process_s = 0.001;
  in.robot.energy_budget_j = 1e9;
  WorkerInputs cloud;
  cloud.name = "cloud";
  cloud.kind = TierKind::kCloud;
  cloud.process_s = 0.0001;
  cloud.step_send_s = 0.02;
  in.workers = {cloud};
  const Model m = BuildModel(in);
  EXPECT_EQ(TierCapacity(m, 1), 0);
  const SolveResult r = Solve(m);
  ASSERT_EQ(r.status, SolveStatus::kOptimal);
  EXPECT_EQ(r.x, (std::vector<int64_t>{5, 0}));
  EXPECT_EQ(LargestAffineCount(0.02, 0.001, 0.01, 100), 0);
  EXPECT_EQ(LargestAffineCount(0.0, 0.1, 0.3, 100), LargestCount(0.1, 0.3, 100));
  EXPECT_EQ(LargestAffineCount(0.005, 0.001, 0.01, 100), 5);
}

}  // namespace
}  // namespace fogslam_offload
