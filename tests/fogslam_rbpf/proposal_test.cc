#include <gtest/gtest.h>

#include <cmath>

#include "fogslam_io/geometry.h"
#include "fogslam_rbpf/particle.h"
#include "test_world.h"

namespace fogslam_rbpf {
namespace {

using fogslam_rbpf_test::CastScan;
using fogslam_rbpf_test::RoomWorld;

struct Fixture {
  FilterOptions o;
  TiledGrid map{0.05};
  PreparedScan scan;
  Pose2D from{0.0, 0.0, 0.0};
  Pose2D u{0.5, 0.05, 0.2};
  Pose2D match;
  Fixture() {
    const auto world = RoomWorld();
    map = fogslam_rbpf_test::ExactMap(o.resolution_m);
    const Pose2D truth = fogslam_io::Compose(from, u);
    scan = PrepareScan(CastScan(world, truth), o);
    match = MatchScan(map, scan, {truth.x + 0.03, truth.y - 0.02, truth.theta + 0.01}, o, nullptr);
  }
  double LogTau(const Pose2D& p) const {
    return EvaluateScan(map, scan, p, o).log_likelihood + MotionLogDensity(from, u, p, o);
  }
};

// Brute force over the same K poses, written independently (two passes, plain sums).
TEST(ProposalTest, MeanAndCovarianceMatchBruteForceOverTheKPoses) {
  Fixture f;
  const int h = f.o.proposal_half_steps;
  const Proposal p = ComputeProposal(f.map, f.scan, f.from, f.u, f.match, f.o);
  std::vector<std::array<double, 3>> xs;
  std::vector<double> lt;
  for (int i = -h; i <= h; ++i)
    for (int j = -h; j <= h; ++j)
      for (int k = -h; k <= h; ++k) {
        Pose2D q{f.match.x + i * f.o.proposal_linear_step_m, f.match.y + j * f.o.proposal_linear_step_m,
                 f.match.theta + k * f.o.proposal_angular_step_rad};
        xs.push_back({q.x, q.y, q.theta});
        lt.push_back(f.LogTau(q));
      }
  double mx = -1e300;
  for (double v : lt) mx = std::max(mx, v);
  double eta = 0, m[3] = {0, 0, 0};
  for (size_t q = 0; q < xs.size(); ++q) {
    const double t = std::exp(lt[q] - mx);
    eta += t;
    for (int d = 0; d < 3; ++d) m[d] += t * xs[q][d];
  }
  for (double& v : m) v /= eta;
  double c[3][3] = {};
  for (size_t q = 0; q < xs.size(); ++q) {
    const double t = std::exp(lt[q] - mx) / eta;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) c[a][b] += t * (xs[q][a] - m[a]) * (xs[q][b] - m[b]);
  }
  EXPECT_NEAR(p.log_eta, mx + std::log(eta), 1e-9);
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(p.mean(a), m[a], 1e-9) << a;
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(p.cov(a, b), c[a][b], 1e-12) << a << "," << b;
  }
}

// With more K poses, the proposal approaches the integral of tau over the window,
// evaluated by brute force on a grid four times finer.
TEST(ProposalTest, ConvergesToTheDenseIntegral) {
  Fixture f;
  f.o.proposal_half_steps = 3;
  f.o.proposal_linear_step_m = 0.01;
  f.o.proposal_angular_step_rad = 0.005;
  const Proposal p = ComputeProposal(f.map, f.scan, f.from, f.u, f.match, f.o);
  const int n = 12;  // 25 points per axis over the same +-3 steps
  double mx = -1e300;
  std::vector<std::array<double, 4>> pts;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        Pose2D q{f.match.x + i * 0.0025, f.match.y + j * 0.0025, f.match.theta + k * 0.00125};
        const double v = f.LogTau(q);
        pts.push_back({q.x, q.y, q.theta, v});
        mx = std::max(mx, v);
      }
  double eta = 0, m[3] = {0, 0, 0};
  for (const auto& q : pts) {
    const double t = std::exp(q[3] - mx);
    eta += t;
    for (int d = 0; d < 3; ++d) m[d] += t * q[d];
  }
  for (double& v : m) v /= eta;
  double var[3] = {0, 0, 0};
  for (const auto& q : pts) {
    const double t = std::exp(q[3] - mx) / eta;
    for (int d = 0; d < 3; ++d) var[d] += t * (q[d] - m[d]) * (q[d] - m[d]);
  }
  // Within half of the K-pose spacing.
  EXPECT_NEAR(p.mean(0), m[0], 0.005);
  EXPECT_NEAR(p.mean(1), m[1], 0.005);
  EXPECT_NEAR(p.mean(2), m[2], 0.0025);
  for (int d = 0; d < 3; ++d) {
    EXPECT_GT(p.cov(d, d), 0.0);
    EXPECT_NEAR(std::sqrt(p.cov(d, d)), std::sqrt(var[d]), 0.5 * std::sqrt(var[d]) + 1e-4) << d;
  }
  // And the proposal's mean is close to the true pose.
  const Pose2D truth = fogslam_io::Compose(f.from, f.u);
  EXPECT_NEAR(p.mean(0), truth.x, 0.03);
  EXPECT_NEAR(p.mean(1), truth.y, 0.03);
  EXPECT_NEAR(p.mean(2), truth.theta, 0.015);
}

TEST(ProposalTest, MotionDensityPeaksAtTheOdometry) {
  FilterOptions o;
  const Pose2D from{1, 2, 0.5}, u{1.0, 0.0, 0.1};
  const Pose2D at = fogslam_io::Compose(from, u);
  const double peak = MotionLogDensity(from, u, at, o);
  EXPECT_GT(peak, MotionLogDensity(from, u, {at.x + 0.05, at.y, at.theta}, o));
  EXPECT_GT(peak, MotionLogDensity(from, u, {at.x, at.y, at.theta + 0.05}, o));
  // Samples from the model centre on the odometry.
  double sx = 0, sy = 0;
  const int n = 20000;
  for (int i = 0; i < n; ++i) {
    CounterRng rng(1, i, 0, kRngMotion);
    const Pose2D s = SampleMotion(from, u, o, &rng);
    sx += s.x;
    sy += s.y;
  }
  EXPECT_NEAR(sx / n, at.x, 0.005);
  EXPECT_NEAR(sy / n, at.y, 0.005);
}

}  // namespace
}  // namespace fogslam_rbpf
