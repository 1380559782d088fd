#include "fogslam_rbpf/random.h"

#include <gtest/gtest.h>

#include <cmath>

namespace fogslam_rbpf {
namespace {

TEST(CounterRngTest, StreamIsAFunctionOfItsKeyOnly) {
  CounterRng a(7, 3, 11, kRngProposal), b(7, 3, 11, kRngProposal);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.NextU64(), b.NextU64());
  // Any part of the key changes the stream.
  const uint64_t first = CounterRng(7, 3, 11, kRngProposal).NextU64();
  EXPECT_NE(CounterRng(8, 3, 11, kRngProposal).NextU64(), first);
  EXPECT_NE(CounterRng(7, 4, 11, kRngProposal).NextU64(), first);
  EXPECT_NE(CounterRng(7, 3, 12, kRngProposal).NextU64(), first);
  EXPECT_NE(CounterRng(7, 3, 11, kRngMotion).NextU64(), first);
}

TEST(CounterRngTest, UniformAndGaussianMoments) {
  CounterRng r(1, 2, 3);
  const int n = 200000;
  double su = 0, sg = 0, sg2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = r.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double g = r.Gaussian();
    sg += g;
    sg2 += g * g;
  }
  EXPECT_NEAR(su / n, 0.5, 0.005);
  EXPECT_NEAR(sg / n, 0.0, 0.01);
  EXPECT_NEAR(sg2 / n, 1.0, 0.015);
}

}  // namespace
}  // namespace fogslam_rbpf
