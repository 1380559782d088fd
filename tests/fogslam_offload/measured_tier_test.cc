// MeasuredTier: the per-step model's inputs measured online (what the coordinator feeds it
// from each step's compute and link times), the decisions they lead to, drift on a slower
// link, and decay of an idle tier's estimates towards its prior. Deterministic samples.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

#include "fogslam_offload/model.h"
#include "fogslam_offload/profiler.h"
#include "fogslam_offload/solver.h"

namespace fogslam_offload {
namespace {

constexpr double kScanBytes = 1200;  // an intel scan_t on the wire
constexpr double kHeader = 150;      // a step_result_t without its particles
constexpr double kPerParticle = 41;  // one particle_result_t

double ResultBytes(int64_t n) { return kHeader + kPerParticle * static_cast<double>(n); }

ProfilerOptions Options() {
  ProfilerOptions o;
  o.drift_fraction = 0.2;
  o.min_transfer_change_s = 0.001;
  return o;
}

TierPrior Prior(double process_s, double mbit, double overhead_s, double serial_s) {
  TierPrior p;
  p.process_s = process_s;
  p.bandwidth_bytes_per_s = mbit * 1e6 / 8;
  p.step_overhead_s = overhead_s;
  p.serial_s = serial_s;
  return p;
}

// The link time of one step over `mbit` with `overhead_s` of the tier's own, plus a small
// deterministic wobble.
double LinkTime(int64_t n, double mbit, double overhead_s, int step) {
  const double bytes = kScanBytes + ResultBytes(n);
  return overhead_s + bytes / (mbit * 1e6 / 8) + 1e-5 * ((step * 7) % 5);
}

OffloadInputs Inputs(int64_t particles, const MeasuredTier& robot, const MeasuredTier& edge,
                     const MeasuredTier& cloud) {
  OffloadInputs in;
  in.particles = particles;
  in.rho = 1000;
  in.deadline_s = 0.1;
  in.robot.energy_budget_j = 1e9;
  FillFromMeasured(robot, &in.robot);
  WorkerInputs e, c;
  e.name = "edge";
  e.kind = TierKind::kEdge;
  c.name = "cloud";
  c.kind = TierKind::kCloud;
  FillFromMeasured(edge, &e);
  FillFromMeasured(cloud, &c);
  in.workers = {e, c};
  return in;
}

TEST(MeasuredTierTest, PriorsUntilMeasuredThenTheMeasurements) {
  MeasuredTier cloud(Options(), Prior(0.001, 15, 0.0005, 0.001));
  EXPECT_EQ(cloud.samples(), 0);
  EXPECT_DOUBLE_EQ(cloud.ProcessS(), 0.001);
  EXPECT_DOUBLE_EQ(cloud.bandwidth_bytes_per_s(), 15e6 / 8);
  for (int s = 0; s < 40; ++s)
    cloud.AddStep(10, 10 * 0.00064, LinkTime(10, 15, 0.0005, s), kScanBytes, ResultBytes(10));
  EXPECT_NEAR(cloud.ProcessS(), 0.00064, 1e-12);
  // The step's link time is predicted (sizes constant: the overhead is the prior's).
  EXPECT_NEAR(cloud.StepSendS() + cloud.StepReturnS() + cloud.StepOverheadS() +
                  10 * cloud.ReturnPerParticleS(),
              LinkTime(10, 15, 0.0005, 0), 5e-5);
  EXPECT_NEAR(cloud.bandwidth_bytes_per_s(), 15e6 / 8, 0.05 * 15e6 / 8);
  EXPECT_NEAR(cloud.PredictStepS(10), 10 * 0.00064 + LinkTime(10, 15, 0.0005, 0), 5e-5);
  EXPECT_THROW(cloud.AddStep(0, 0.001, 0.001, kScanBytes, ResultBytes(0)), std::invalid_argument);
  EXPECT_THROW(cloud.AddStep(5, 0.001, -1, kScanBytes, ResultBytes(5)), std::invalid_argument);
  EXPECT_THROW(MeasuredTier(Options(), Prior(0.001, 0, 0, 0)), std::invalid_argument);
}

// At 10 particles, on inputs measured as in docs/results.md (cloud 0.64, edge 1.0, robot
// 2.3 ms per particle; a step's link and overhead ~0.5-2 ms; a tier used costs the
// coordinator ~3 ms serially), the broker keeps every particle on the cloud; the paper's
// model on the same process times splits them. At 120 the per-step model splits too.
TEST(MeasuredTierTest, SingleTierAtSmallCountsOnMeasuredInputs) {
  MeasuredTier robot(Options(), Prior(0.0023, 100, 0.002, 0.003));
  MeasuredTier edge(Options(), Prior(0.001, 1000, 0.0003, 0.003));
  MeasuredTier cloud(Options(), Prior(0.00064, 15, 0.0005, 0.003));
  for (int s = 0; s < 30; ++s) {
    robot.AddStep(3, 3 * 0.0023, LinkTime(3, 100, 0.002, s), kScanBytes, ResultBytes(3));
    edge.AddStep(4, 4 * 0.001, LinkTime(4, 1000, 0.0003, s), kScanBytes, ResultBytes(4));
    cloud.AddStep(3, 3 * 0.00064, LinkTime(3, 15, 0.0005, s), kScanBytes, ResultBytes(3));
  }
  const SolveResult small = Solve(BuildModel(Inputs(10, robot, edge, cloud)));
  ASSERT_EQ(small.status, SolveStatus::kOptimal);
  EXPECT_EQ(small.x, (std::vector<int64_t>{0, 0, 10}));

  // The paper's model, the same process times, no per-step terms: a split.
  OffloadInputs paper = Inputs(10, robot, edge, cloud);
  for (auto* t : {&paper.robot.step_send_s, &paper.robot.step_return_s,
                  &paper.robot.step_overhead_s, &paper.robot.step_serial_s})
    *t = 0;
  for (WorkerInputs& w : paper.workers)
    w.step_send_s = w.step_return_s = w.step_overhead_s = w.step_serial_s = 0;
  const SolveResult split = Solve(BuildModel(paper));
  int used = 0;
  for (int64_t v : split.x) used += v > 0;
  EXPECT_GE(used, 2);

  const SolveResult large = Solve(BuildModel(Inputs(120, robot, edge, cloud)));
  used = 0;
  for (int64_t v : large.x) used += v > 0;
  EXPECT_EQ(used, 3);
}

// The cloud's link drops from 15 to 1 Mbit/s: the first slow step is drift, the re-decision
// takes particles off the cloud, and wobble on the fast link is not drift.
TEST(MeasuredTierTest, SlowerLinkIsDriftAndMovesParticles) {
  MeasuredTier robot(Options(), Prior(0.0023, 100, 0.002, 0.001));
  MeasuredTier edge(Options(), Prior(0.0011, 1000, 0.0003, 0.001));
  MeasuredTier cloud(Options(), Prior(0.0007, 15, 0.0005, 0.001));
  const int64_t n = 60;
  for (int s = 0; s < 30; ++s) {
    robot.AddStep(10, 10 * 0.0023, LinkTime(10, 100, 0.002, s), kScanBytes, ResultBytes(10));
    edge.AddStep(25, 25 * 0.0011, LinkTime(25, 1000, 0.0003, s), kScanBytes, ResultBytes(25));
    cloud.AddStep(25, 25 * 0.0007, LinkTime(25, 15, 0.0005, s), kScanBytes, ResultBytes(25));
  }
  const SolveResult before = Solve(BuildModel(Inputs(n, robot, edge, cloud)));
  ASSERT_EQ(before.status, SolveStatus::kOptimal);
  ASSERT_GT(before.x[2], 20);
  for (MeasuredTier* t : {&robot, &edge, &cloud}) t->MarkDecided();
  for (int s = 30; s < 60; ++s) {
    cloud.AddStep(25, 25 * 0.0007, LinkTime(25, 15, 0.0005, s), kScanBytes, ResultBytes(25));
    ASSERT_FALSE(cloud.Drifted()) << "wobble taken for drift at step " << s;
  }
  cloud.AddStep(25, 25 * 0.0007, LinkTime(25, 1, 0.0005, 60), kScanBytes, ResultBytes(25));
  EXPECT_TRUE(cloud.Drifted());
  EXPECT_FALSE(edge.Drifted());
  for (int s = 61; s < 70; ++s)
    cloud.AddStep(25, 25 * 0.0007, LinkTime(25, 1, 0.0005, s), kScanBytes, ResultBytes(25));
  const SolveResult after = Solve(BuildModel(Inputs(n, robot, edge, cloud)));
  ASSERT_EQ(after.status, SolveStatus::kOptimal);
  EXPECT_LT(after.x[2], before.x[2] - 5) << "the slow cloud keeps its particles";
  EXPECT_GT(after.makespan_s, before.makespan_s);
}

}  // namespace
}  // namespace fogslam_offload
