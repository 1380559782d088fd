// Broker: every rule around the solver on inline inputs, each against the same inputs with
// the rule off, and the options table that feeds every loader. Deterministic samples.
#include "fogslam_offload/broker.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace fogslam_offload {
namespace {

constexpr double kScanBytes = 1200;

BrokerSetup LinkSetup(int64_t particles) {
  BrokerSetup s;
  s.particles = particles;
  s.robot_edge_bytes_per_s = 100e6 / 8;
  s.edge_cloud_bytes_per_s = 15e6 / 8;
  return s;
}

Broker Make(const BrokerOptions& o, int64_t particles = 20, const std::string& policy = "ilp") {
  return Broker(o, LinkSetup(particles), CreatePolicy(policy));
}

BrokerTier Tier(const std::string& id, TierKind kind, int64_t held, int64_t natural = -1) {
  BrokerTier t;
  t.id = id;
  t.kind = kind;
  t.hub = id == "edge";
  t.held = held;
  t.natural = natural < 0 ? held : natural;
  return t;
}

// Robot, edge (the hub) and one cloud holding `r`, `e`, `c` particles.
DecisionRequest Request(Trigger trigger, int64_t step, int64_t r, int64_t e, int64_t c) {
  DecisionRequest q;
  q.trigger = trigger;
  q.step = step;
  q.migration_aware =
      trigger == Trigger::kResampling || trigger == Trigger::kDrift || trigger == Trigger::kBudget;
  q.resampled = trigger == Trigger::kResampling;
  q.tiers = {Tier("robot", TierKind::kRobot, r), Tier("edge", TierKind::kEdge, e),
             Tier("cloud-1", TierKind::kCloud, c)};
  for (auto& t : q.tiers) t.replay_units = 1.0;
  return q;
}

int64_t Count(const Decision& d, const std::string& id) {
  auto s = d.Split();
  auto it = s.find(id);
  return it == s.end() ? 0 : it->second;
}

int UsedTiers(const Decision& d) {
  int n = 0;
  for (const auto& s : d.split) n += s.particles > 0 ? 1 : 0;
  return n;
}

int64_t Total(const Decision& d) {
  int64_t n = 0;
  for (const auto& s : d.split) n += s.particles;
  return n;
}

// One step where every tier with particles reports `per_particle_s` x its prior.
TierStep Step(const std::string& id, TierKind kind, int64_t held, double per_particle_s,
              double link_s = 0.002) {
  TierStep t;
  t.id = id;
  t.kind = kind;
  t.hub = id == "edge";
  t.held = held;
  t.reported = held > 0;
  t.particles = held;
  t.compute_s = per_particle_s * static_cast<double>(held);
  t.link_s = link_s;
  t.result_bytes = 150.0 + 41.0 * static_cast<double>(held);
  return t;
}

std::vector<DriftedTier> Observe(Broker* b, int64_t step, const std::vector<TierStep>& tiers,
                                 bool after_plan = false) {
  StepObservation o;
  o.step = step;
  o.after_plan = after_plan;
  o.scan_bytes = kScanBytes;
  o.tiers = tiers;
  return b->ObserveStep(o);
}

TEST(BrokerTest, StartDecisionPlacesEveryParticleOnTheSolversSplit) {
  BrokerOptions o;
  Broker b = Make(o, 120);
  const Decision d = b.Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  EXPECT_EQ(d.trigger, Trigger::kStart);
  EXPECT_EQ(d.status, DecisionStatus::kOptimal);
  EXPECT_EQ(Total(d), 120);
  EXPECT_TRUE(d.rules.empty());
  // The priors (robot 4, edge 2, cloud 1 ms a particle) make a three-way split at 120.
  EXPECT_EQ(UsedTiers(d), 3);
  EXPECT_NEAR(d.objective, d.cost + o.rho * (d.makespan_s + d.migration_s), 1e-9);
  // The model's step of each used tier is at most the makespan.
  for (const auto& s : d.split) EXPECT_LE(s.step_s, d.makespan_s + 1e-12) << s.id;
  EXPECT_EQ(b.counters().decisions, 1);
}

TEST(BrokerTest, DeadlineNoSplitMeetsIsRelaxedAndReportedInfeasible) {
  BrokerOptions o;
  o.deadline_s = 0.001;  // no tier steps 20 particles in 1 ms
  Broker b = Make(o);
  const Decision d = b.Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  EXPECT_EQ(d.status, DecisionStatus::kInfeasible);
  EXPECT_TRUE(d.Has(Rule::kDeadlineRelaxed));
  EXPECT_EQ(Total(d), 20);
  EXPECT_EQ(b.counters().infeasible, 1);
  BrokerOptions loose;
  loose.deadline_s = 1.0;
  EXPECT_EQ(Make(loose).Decide(Request(Trigger::kStart, -1, 0, 0, 0)).status,
            DecisionStatus::kOptimal);
}

// The paper model (no per-step terms) at the default links and priors: robot 4 ms a
// particle, edge Te = 2 + 0.24 + 0.024 = 2.264 ms, cloud Tc = 1 + 0.24 + 1.6 + 0.024 +
// 0.16 = 3.024 ms. Under a 50 ms deadline the robot fits 12, the edge 22, the cloud 16.
BrokerOptions DegradingOptions(int min_particles) {
  BrokerOptions o;
  o.model = "paper";
  o.deadline_s = 0.05;
  o.min_particles = min_particles;
  return o;
}

TEST(BrokerDegradationTest, CountIsTheLargestThatMeetsTheDeadline) {
  Broker b = Make(DegradingOptions(10), 60);
  DecisionRequest all = Request(Trigger::kStart, 5, 20, 20, 20);
  DecisionRequest no_cloud = all;
  no_cloud.tiers.pop_back();
  EXPECT_EQ(b.Count(all), 12 + 22 + 16);
  EXPECT_EQ(b.Count(no_cloud), 12 + 22);
  // Placing the count meets the deadline; one more does not (relaxed, infeasible).
  for (const DecisionRequest& base : {all, no_cloud}) {
    DecisionRequest q = base;
    q.particles = b.Count(base);
    const Decision d = b.Decide(q);
    EXPECT_EQ(Total(d), q.particles);
    EXPECT_EQ(d.particles, q.particles);
    EXPECT_EQ(d.run_particles, 60);
    EXPECT_TRUE(d.Has(Rule::kDegraded));
    EXPECT_EQ(d.status, DecisionStatus::kOptimal);
    EXPECT_LE(d.makespan_s, 0.05);
    q.particles += 1;
    const Decision over = b.Decide(q);
    EXPECT_TRUE(over.Has(Rule::kDeadlineRelaxed));
    EXPECT_GT(over.makespan_s, 0.05);
  }
  EXPECT_EQ(b.counters().degraded_decisions, 4);
}

TEST(BrokerDegradationTest, CountKeepsTheRunsCountWhenItFitsOrWhenOff) {
  // Everything fits: the run's count, no rule.
  Broker fits = Make(DegradingOptions(10), 40);
  const DecisionRequest q = Request(Trigger::kStart, 5, 10, 20, 10);
  EXPECT_EQ(fits.Count(q), 40);
  EXPECT_FALSE(fits.Decide(q).Has(Rule::kDegraded));
  // min_particles 0: the count never changes, however late the steps are.
  Broker off = Make(DegradingOptions(0), 60);
  EXPECT_EQ(off.Count(q), 60);
  // Not even min_particles meets the deadline: min_particles, placed best without it.
  Broker floor = Make(DegradingOptions(40), 60);
  DecisionRequest no_cloud = q;
  no_cloud.tiers.pop_back();
  EXPECT_EQ(floor.Count(no_cloud), 40);
  no_cloud.particles = 40;
  const Decision d = floor.Decide(no_cloud);
  EXPECT_EQ(Total(d), 40);
  EXPECT_TRUE(d.Has(Rule::kDeadlineRelaxed));
  EXPECT_EQ(d.status, DecisionStatus::kInfeasible);
}

TEST(BrokerDegradationTest, ShedsAtOnceAndGrowsBackOnlyAtAResampling) {
  Broker b = Make(DegradingOptions(10), 60);
  DecisionRequest all = Request(Trigger::kStart, 5, 20, 20, 20);
  DecisionRequest no_cloud = all;
  no_cloud.tiers.pop_back();
  // The cloud is lost: 60 -> 34 at once, resampling or not.
  EXPECT_EQ(b.NextCount(no_cloud, 60, false), 34);
  EXPECT_EQ(b.NextCount(no_cloud, 60, true), 34);
  // Already at the count: nothing to do.
  EXPECT_EQ(b.NextCount(no_cloud, 34, true), 34);
  // The cloud is back: 50 fit, but only at a step that resamples anyway.
  EXPECT_EQ(b.NextCount(all, 34, false), 34);
  EXPECT_EQ(b.NextCount(all, 34, true), 50);
  // Degradation off: the present count, whatever the tiers.
  Broker off = Make(DegradingOptions(0), 60);
  EXPECT_EQ(off.NextCount(no_cloud, 60, true), 60);
}

TEST(BrokerDegradationTest, BadCountsAreRejected) {
  try {
    Make(DegradingOptions(61), 60);
    ADD_FAILURE() << "min_particles above the particles was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("min_particles"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("61"), std::string::npos) << e.what();
  }
  BrokerOptions negative = DegradingOptions(-1);
  ASSERT_FALSE(negative.Validate().empty());
  EXPECT_EQ(negative.Validate().front().rfind("min_particles:", 0), 0u)
      << negative.Validate().front();
  Broker b = Make(DegradingOptions(10), 60);
  DecisionRequest q = Request(Trigger::kStart, 5, 20, 20, 20);
  q.particles = 61;
  EXPECT_THROW(b.Decide(q), std::invalid_argument);
}

TEST(BrokerTest, FallbackToTheExactSolverWhenThePolicysTiersAreGone) {
  Broker b = Make(BrokerOptions{}, 20, "static_cloud");
  DecisionRequest q = Request(Trigger::kStart, -1, 0, 0, 0);
  q.tiers.pop_back();  // no cloud
  const Decision d = b.Decide(q);
  EXPECT_TRUE(d.Has(Rule::kFallback));
  EXPECT_EQ(d.policy, "static_cloud");
  EXPECT_EQ(Total(d), 20);
  EXPECT_EQ(Count(d, "cloud-1"), 0);
}

TEST(BrokerTest, DriftMovesForAClearGain) {
  BrokerOptions o;
  Broker b = Make(o);
  // Every particle on the robot (4 ms each): any split is far faster.
  const Decision d = b.Decide(Request(Trigger::kDrift, 100, 20, 0, 0));
  EXPECT_EQ(d.drift, DriftOutcome::kMoved);
  EXPECT_GT(d.from_makespan_s, 0.0);
  EXPECT_GT(d.drift_gain_s, 0.1 * d.from_makespan_s);
  EXPECT_LT(Count(d, "robot"), 20);
  EXPECT_EQ(b.counters().drift_moves, 1);
  EXPECT_EQ(b.counters().drift_decisions, 1);
}

// The start split at 120 particles, with one particle moved from the busiest tier to the
// robot: a gain of a few per cent.
DecisionRequest NearOptimal(Broker* b) {
  const Decision start = b->Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  std::map<std::string, int64_t> s = start.Split();
  std::string busiest = "edge";
  for (const auto& [id, n] : s)
    if (n > s[busiest]) busiest = id;
  --s[busiest];
  ++s["robot"];
  return Request(Trigger::kDrift, 100, s["robot"], s["edge"], s["cloud-1"]);
}

TEST(BrokerTest, ResultsTakenInWithTheHubsAreNotLinkSamples) {
  Broker b = Make(BrokerOptions{});
  TierStep near = Step("cloud-1", TierKind::kCloud, 20, 0.001);
  near.gap_to_hub_s = 0.001;
  Observe(&b, 1, {near});
  EXPECT_EQ(b.Samples("cloud-1"), 0);
  near.gap_to_hub_s = 0.01;
  Observe(&b, 2, {near});
  EXPECT_EQ(b.Samples("cloud-1"), 1);
  // Step 0 only inserts the first scan: not a sample either.
  Broker c = Make(BrokerOptions{});
  Observe(&c, 0, {Step("cloud-1", TierKind::kCloud, 20, 0.001)});
  EXPECT_EQ(c.Samples("cloud-1"), 0);
}

TEST(BrokerTest, ReplayScaleLearntFromTheStallAfterAPlan) {
  Broker b = Make(BrokerOptions{});
  for (int64_t s = 1; s <= 5; ++s) Observe(&b, s, {Step("cloud-1", TierKind::kCloud, 20, 0.001)});
  // 10 replayed particle steps at 1 ms: 10 ms expected.
  b.PlanReplay({{"cloud-1", 10.0}});
  const double usual = 0.002;  // the link time of its ordinary steps
  Observe(&b, 6, {Step("cloud-1", TierKind::kCloud, 20, 0.001, usual + 0.030)}, true);
  ASSERT_EQ(b.replay_scales().count("cloud-1"), 1u);
  const double first = b.replay_scales().at("cloud-1");
  EXPECT_GT(first, 2.0);
  EXPECT_LT(first, 4.0);  // ~30 ms measured against 10 expected
  // A huge stall is clamped at 20; the scale is a moving mean (half each time).
  b.PlanReplay({{"cloud-1", 10.0}});
  Observe(&b, 7, {Step("cloud-1", TierKind::kCloud, 20, 0.001, 100.0)}, true);
  EXPECT_NEAR(b.replay_scales().at("cloud-1"), 0.5 * first + 0.5 * 20.0, 1e-9);
  // A planned replay under 2 ms is not measured.
  Broker c = Make(BrokerOptions{});
  c.PlanReplay({{"cloud-1", 1.0}});
  Observe(&c, 1, {Step("cloud-1", TierKind::kCloud, 20, 0.001, 0.5)}, true);
  EXPECT_EQ(c.replay_scales().count("cloud-1"), 0u);
}

TEST(BrokerTest, DriftMovesOnlyWhenTheMovesPayForThemselvesInTheObjective) {
  // One particle off its best tier: a gain of a few per cent of the step. Moves that cost
  // little (step 100, one replayed step a particle, amortised) are worth it; the same
  // move charged a migration of 1 GB a particle is not, and the split is unchanged.
  Broker b = Make(BrokerOptions{}, 120);
  const Decision moved = b.Decide(NearOptimal(&b));
  EXPECT_EQ(moved.drift, DriftOutcome::kMoved);
  EXPECT_GT(moved.drift_gain_s, 0.0);
  BrokerOptions dear;
  dear.migration_bytes_prior = 1e9;
  Broker c = Make(dear, 120);
  const Decision kept = c.Decide(NearOptimal(&c));
  EXPECT_EQ(kept.drift, DriftOutcome::kUnchanged);
  EXPECT_EQ(c.counters().drift_moves, 0);
}

TEST(BrokerTest, InsertFractionIsTheMeasuredOne) {
  Broker b = Make(BrokerOptions{});
  EXPECT_DOUBLE_EQ(b.insert_fraction(), 0.0);  // not measured: replays charge steps only
  EXPECT_DOUBLE_EQ(b.NoteInsertCost(0.01, 0.1), 0.1);
  EXPECT_DOUBLE_EQ(b.NoteInsertCost(10.0, 1.0), 5.0);
  EXPECT_DOUBLE_EQ(b.insert_fraction(), 5.0);
}

TEST(BrokerTest, StaticPoliciesDoNotAdapt) {
  EXPECT_TRUE(Make(BrokerOptions{}).AdaptsToEstimates());
  for (const char* p : {"static_robot", "static_edge", "static_cloud"})
    EXPECT_FALSE(Make(BrokerOptions{}, 20, p).AdaptsToEstimates()) << p;
}

TEST(BrokerTest, InvalidOptionsAndPolicyAreRejected) {
  BrokerOptions o;
  o.drift_fraction = 0.0;
  EXPECT_THROW(Make(o), std::invalid_argument);
  EXPECT_THROW(Broker(BrokerOptions{}, LinkSetup(20), nullptr), std::invalid_argument);
}

TEST(BrokerEnergyTest, StepEnergyIsCpuRadioAndIdle) {
  BrokerOptions o;
  Broker b = Make(o);
  StepObservation s;
  s.scan_bytes = kScanBytes;
  s.step = 3;
  s.wall_s = 0.050;
  s.robot_tx_bytes = 2000;
  s.robot_rx_bytes = 500;
  TierStep robot = Step("robot", TierKind::kRobot, 5, 0.004);
  robot.cpu_s = 0.018;
  s.tiers = {robot, Step("edge", TierKind::kEdge, 15, 0.002)};
  b.ObserveStep(s);
  const RobotEnergy& e = b.last_robot_energy();
  EXPECT_NEAR(e.cpu_j, 22.0 * 0.018, 1e-12);
  EXPECT_NEAR(e.radio_j, 1.9e-6 * 2000 + 0.42e-6 * 500, 1e-12);
  EXPECT_NEAR(e.idle_j, 8.0 * 0.050, 1e-12);
  EXPECT_NEAR(b.counters().robot_energy_j, e.total_j(), 1e-12);
  // Without particles on the robot only the radio and idle terms remain.
  s.tiers = {Step("robot", TierKind::kRobot, 0, 0), Step("edge", TierKind::kEdge, 20, 0.002)};
  b.ObserveStep(s);
  EXPECT_EQ(b.last_robot_energy().cpu_j, 0.0);
}

// A robot twice as fast as the edge, so that unconstrained it takes many particles.
BrokerOptions FastRobot() {
  BrokerOptions o;
  o.prior_robot_particle_s = 0.0005;
  return o;
}

TEST(BrokerEnergyTest, BudgetCapsTheRobotsParticlesThroughTheModel) {
  // Without idle power the budget is x1 Er <= Ethr: Er = 22 W x 0.5 ms = 11 mJ a particle
  // until measured, so 50 mJ holds four.
  BrokerOptions o = FastRobot();
  o.robot_idle_power_w = 0.0;
  const Decision free = Make(o).Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  ASSERT_GT(Count(free, "robot"), 4);
  o.robot_energy_budget_j = 0.05;
  const Decision capped = Make(o).Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  EXPECT_EQ(Count(capped, "robot"), 4);
  EXPECT_EQ(Total(capped), 20);
  // A static split is the policy's alone: static_robot keeps every particle.
  EXPECT_EQ(
      Count(Make(o, 20, "static_robot").Decide(Request(Trigger::kStart, -1, 0, 0, 0)), "robot"),
      20);
}

TEST(BrokerEnergyTest, IdlePowerTiesTheBudgetToTheMakespan) {
  // E = x1 Er + idle power x the makespan: the unconstrained split's, and the budget at
  // 80 % of it. The broker finds the best split within it.
  BrokerOptions o = FastRobot();
  const double er = o.robot_active_power_w * o.prior_robot_particle_s;
  const Decision free = Make(o).Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  const double free_j = Count(free, "robot") * er + o.robot_idle_power_w * free.makespan_s;
  o.robot_energy_budget_j = 0.8 * free_j;
  const Decision d = Make(o).Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  ASSERT_TRUE(d.Has(Rule::kEnergyBudget));
  EXPECT_EQ(Total(d), 20);
  EXPECT_NEAR(d.energy_j, Count(d, "robot") * er + o.robot_idle_power_w * d.makespan_s, 1e-12);
  EXPECT_LE(d.energy_j, o.robot_energy_budget_j + 1e-12);
  EXPECT_EQ(d.energy_budget_j, o.robot_energy_budget_j);
  EXPECT_LT(Count(d, "robot"), Count(free, "robot"));
  // The steps measured twice as long as modelled: the idle term doubles.
  Broker b = Make(o);
  b.Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  StepObservation s;
  s.scan_bytes = kScanBytes;
  s.step = 1;
  s.wall_s = 2.0 * d.makespan_s;
  s.tiers = {Step("robot", TierKind::kRobot, 0, 0), Step("edge", TierKind::kEdge, 20, 0.002)};
  b.ObserveStep(s);
  const Decision longer = b.Decide(Request(Trigger::kStart, 1, 0, 20, 0));
  // The same budget that modelled-length steps keep is out of reach when they run twice as
  // long: no split keeps it (the least energy, reported infeasible).
  EXPECT_FALSE(longer.Has(Rule::kEnergyBudget));
  EXPECT_TRUE(longer.Has(Rule::kEnergyOver));
  EXPECT_EQ(longer.status, DecisionStatus::kInfeasible);
  EXPECT_EQ(Total(longer), 20);
  // A budget no split meets: the split of least modelled energy, reported infeasible.
  o.robot_energy_budget_j = 0.1 * free_j;
  const Decision none = Make(o).Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  EXPECT_EQ(none.status, DecisionStatus::kInfeasible);
  EXPECT_TRUE(none.Has(Rule::kEnergyOver));
  EXPECT_EQ(Total(none), 20);
  EXPECT_GT(none.energy_j, o.robot_energy_budget_j);
  EXPECT_LE(none.energy_j, free_j + 1e-12);
  EXPECT_NEAR(none.energy_j, Count(none, "robot") * er + o.robot_idle_power_w * none.makespan_s,
              1e-12);
}

TEST(BrokerEnergyTest, AStepOverTheBudgetReDecidesAndMovesWhateverTheGain) {
  BrokerOptions o = FastRobot();
  o.robot_energy_budget_j = 0.05;
  Broker b = Make(o);
  b.Decide(Request(Trigger::kStart, -1, 0, 0, 0));
  StepObservation s;
  s.scan_bytes = kScanBytes;
  s.step = 1;
  s.wall_s = 0.010;
  TierStep robot = Step("robot", TierKind::kRobot, 4, 0.0005);
  robot.cpu_s = 0.008;  // 176 mJ: four times the estimate
  s.tiers = {robot, Step("edge", TierKind::kEdge, 16, 0.002)};
  b.ObserveStep(s);
  EXPECT_TRUE(b.over_budget());
  EXPECT_EQ(b.counters().over_budget_steps, 1);
  const Decision d = b.Decide(Request(Trigger::kBudget, 1, 4, 16, 0));
  EXPECT_EQ(d.drift, DriftOutcome::kMoved);
  EXPECT_EQ(Count(d, "robot"), 0);
  EXPECT_EQ(b.counters().budget_decisions, 1);
  // Without particles on the robot a step over the budget asks for nothing.
  s.tiers = {Step("robot", TierKind::kRobot, 0, 0), Step("edge", TierKind::kEdge, 20, 0.002)};
  b.ObserveStep(s);
  EXPECT_FALSE(b.over_budget());
}

TEST(BrokerEnergyTest, ABudgetReDecisionMovesOnlyForLessEnergy) {
  // A robot that is fast but costly (500 W busy): the proposal puts particles on it, which
  // costs the robot more energy than the edge holding all of them (idle power over its
  // longer step): the split is kept.
  BrokerOptions o = FastRobot();
  o.robot_active_power_w = 500.0;
  o.robot_energy_budget_j = 10.0;
  Broker b = Make(o);
  const Decision d = b.Decide(Request(Trigger::kBudget, 100, 0, 20, 0));
  ASSERT_GT(Count(d, "robot"), 0);
  EXPECT_EQ(d.drift, DriftOutcome::kKeptSmallGain);
  EXPECT_EQ(b.counters().drift_moves, 0);
  EXPECT_EQ(b.counters().budget_decisions, 1);
  // At 22 W the same proposal spends less than the edge alone: it moves.
  o.robot_active_power_w = 22.0;
  Broker c = Make(o);
  const Decision m = c.Decide(Request(Trigger::kBudget, 100, 0, 20, 0));
  ASSERT_GT(Count(m, "robot"), 0);
  EXPECT_EQ(m.drift, DriftOutcome::kMoved);
}

TEST(BrokerEnergyTest, BatteryIsPacedOverTheStepsLeft) {
  BrokerOptions o;
  o.robot_battery_j = 10.0;
  Broker b = Make(o);
  EXPECT_DOUBLE_EQ(b.StepBudgetJ(0, 11), 1.0);  // 10 J over steps 1..10
  StepObservation s;
  s.scan_bytes = kScanBytes;
  s.step = 0;
  s.wall_s = 0.5;  // 4 J idle
  s.tiers = {Step("edge", TierKind::kEdge, 20, 0.002)};
  b.ObserveStep(s);
  EXPECT_NEAR(b.StepBudgetJ(0, 11), 0.6, 1e-12);  // 6 J left
  EXPECT_NEAR(b.StepBudgetJ(0, 0), 6.0, 1e-12);   // run length unknown: what is left
  o.robot_energy_budget_j = 0.1;
  EXPECT_DOUBLE_EQ(Make(o).StepBudgetJ(0, 11), 0.1);  // the tighter of the two
}

// The robot and one cloud: the cloud's price against the value of the time it saves.
DecisionRequest RobotAndCloud() {
  DecisionRequest q;
  q.trigger = Trigger::kStart;
  q.tiers = {Tier("robot", TierKind::kRobot, 0), Tier("cloud-1", TierKind::kCloud, 0)};
  return q;
}

BrokerOptions Priced(double cloud_usd_per_cpu_s, double rho_usd_per_s) {
  BrokerOptions o;
  o.robot_usd_per_j = 0.0;  // the robot's particles cost nothing in dollars
  o.cloud_usd_per_cpu_s = cloud_usd_per_cpu_s;
  o.rho = rho_usd_per_s;
  return o;
}

TEST(BrokerPriceTest, ATierIsUsedOnlyWhenTheTimeItSavesIsWorthItsPrice) {
  // 10 particles, robot 4 ms and cloud 1 ms a particle (the priors; a cloud particle costs
  // 1 ms of CPU until measured). All on the robot the step takes about 40 ms; the cloud
  // saves at most that, 0.04 s a step.
  const int64_t n = 10;
  // At $1 per second of makespan the saving is worth up to $0.04 a step. At $100 per
  // CPU-second a cloud particle costs $0.1: more than all the time it could save.
  const Decision dear = Make(Priced(100.0, 1.0), n).Decide(RobotAndCloud());
  EXPECT_EQ(Count(dear, "cloud-1"), 0);
  EXPECT_EQ(Count(dear, "robot"), n);
  EXPECT_EQ(dear.cost, 0.0);
  // At $0.001 per CPU-second a cloud particle costs $1e-6 and saves about 4 ms = $0.004.
  const Decision cheap = Make(Priced(0.001, 1.0), n).Decide(RobotAndCloud());
  EXPECT_GT(Count(cheap, "cloud-1"), 0);
  EXPECT_LT(cheap.makespan_s, dear.makespan_s);
  EXPECT_NEAR(cheap.cost, 0.001 * 0.001 * static_cast<double>(Count(cheap, "cloud-1")), 1e-15);
  // Every term in dollars: price x CPU-seconds + (USD/s) x s.
  EXPECT_NEAR(cheap.objective, cheap.cost + 1.0 * cheap.makespan_s, 1e-12);
  // The same price against a second worth less: the saving no longer pays for it.
  const Decision slow = Make(Priced(0.001, 1e-6), n).Decide(RobotAndCloud());
  EXPECT_EQ(Count(slow, "cloud-1"), 0);
}

TEST(BrokerPriceTest, MoreValueOnTimeNeverUsesTheCloudLess) {
  int64_t last = -1;
  for (double rho : {1e-9, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-1, 10.0}) {
    const Decision d = Make(Priced(0.085 / 2 / 3600, rho), 60).Decide(RobotAndCloud());
    EXPECT_GE(Count(d, "cloud-1"), last) << rho;
    last = Count(d, "cloud-1");
  }
  EXPECT_GT(last, 0);
}

TEST(BrokerPriceTest, TheRobotsEnergyIsPricedPerJoule) {
  // Er = 22 W x 4 ms = 0.088 J a particle until measured. At $10 per J a robot particle
  // costs $0.88, above the $0.04 the whole step could be worth at $1/s: none stays on it.
  BrokerOptions o = Priced(0.001, 1.0);
  o.robot_usd_per_j = 10.0;
  const Decision d = Make(o, 10).Decide(RobotAndCloud());
  EXPECT_EQ(Count(d, "robot"), 0);
  EXPECT_EQ(Count(d, "cloud-1"), 10);
}

TEST(BrokerPriceTest, AStepsPriceIsTheWorkersCpuAndTheRobotsEnergy) {
  BrokerOptions o;
  o.edge_usd_per_cpu_s = 2e-5;
  o.cloud_usd_per_cpu_s = 1e-5;
  o.robot_usd_per_j = 5e-8;
  Broker b = Make(o);
  StepObservation s;
  s.step = 3;
  s.scan_bytes = kScanBytes;
  s.wall_s = 0.05;
  TierStep robot = Step("robot", TierKind::kRobot, 5, 0.004);
  robot.cpu_s = 0.018;
  TierStep edge = Step("edge", TierKind::kEdge, 5, 0.002);
  edge.cpu_s = 0.011;
  TierStep cloud = Step("cloud-1", TierKind::kCloud, 10, 0.001);
  cloud.cpu_s = 0.02;
  s.tiers = {robot, edge, cloud};
  b.ObserveStep(s);
  const double want = 2e-5 * 0.011 + 1e-5 * 0.02 + 5e-8 * b.last_robot_energy().total_j();
  EXPECT_NEAR(b.last_price_usd(), want, 1e-15);
  EXPECT_NEAR(b.counters().price_usd, want, 1e-15);
}

TEST(BrokerOptionsTest, OneRowPerKeyDrivesValidationTextAndReference) {
  std::set<std::string> keys;
  const BrokerOptions defaults;
  EXPECT_TRUE(defaults.Validate().empty());
  const std::string reference = BrokerOptionsReference();
  for (const OptionField& f : BrokerOptionFields()) {
    EXPECT_TRUE(keys.insert(f.key).second) << f.key;
    EXPECT_EQ(FindBrokerOption(f.key), &f);
    EXPECT_NE(reference.find(std::string("`") + f.key + "`"), std::string::npos) << f.key;
    // The text form reads back to the same value.
    BrokerOptions copy;
    EXPECT_EQ(SetBrokerOption(f, BrokerOptionText(f, defaults), &copy), "") << f.key;
    EXPECT_EQ(BrokerOptionText(f, copy), BrokerOptionText(f, defaults)) << f.key;
  }
  EXPECT_EQ(FindBrokerOption("no_such_key"), nullptr);
}

TEST(BrokerOptionsTest, BadValuesNameTheKeyAndTheRule) {
  const OptionField* drift = FindBrokerOption("broker_drift_fraction");
  const OptionField* count = FindBrokerOption("min_particles");
  const OptionField* model = FindBrokerOption("broker_model");
  ASSERT_TRUE(drift && count && model);
  BrokerOptions o;
  EXPECT_EQ(SetBrokerOption(*drift, "fast", &o), "not a number: 'fast'");
  EXPECT_EQ(SetBrokerOption(*count, "2.5", &o), "not an integer: '2.5'");
  EXPECT_EQ(SetBrokerOption(*drift, "0", &o), "");
  EXPECT_EQ(SetBrokerOption(*model, "exact", &o), "");
  const auto e = o.Validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0], "broker_model: must be per_step or paper, got 'exact'");
  EXPECT_EQ(e[1].rfind("broker_drift_fraction: must be in (0, 1000000), got 0", 0), 0u) << e[1];
  EXPECT_EQ(BrokerOptionRule(*count), "must be in [0, 100000]");
  EXPECT_EQ(BrokerOptionRule(*FindBrokerOption("broker_rho")), "must be >= 0");
}

}  // namespace
}  // namespace fogslam_offload
