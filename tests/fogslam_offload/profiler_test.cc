// The online profiler's moving estimates and the re-decision triggers.
#include "fogslam_offload/profiler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace fogslam_offload {
namespace {

ProfilerOptions Options() {
  ProfilerOptions o;
  o.smoothing = 0.25;
  o.drift_fraction = 0.2;
  o.latency_floor_s = 0.001;
  return o;
}

TEST(ProfilerTest, ProcessingTimeIsAnExponentialMovingMean) {
  OnlineProfiler p(Options(), 3, 0);
  EXPECT_FALSE(p.ProcessingTime(0).has_value());
  p.AddComputeSample(0, 0.4, 100);  // 4 ms per particle: the first sample is taken as is
  EXPECT_DOUBLE_EQ(*p.ProcessingTime(0), 0.004);
  p.AddComputeSample(0, 0.8, 100);  // 8 ms: 0.75 * 4 + 0.25 * 8 = 5 ms
  EXPECT_DOUBLE_EQ(*p.ProcessingTime(0), 0.005);
  p.AddComputeSample(0, 0.0, 10);  // 0.75 * 5 = 3.75 ms
  EXPECT_DOUBLE_EQ(*p.ProcessingTime(0), 0.00375);
  EXPECT_FALSE(p.ProcessingTime(1).has_value());
  // Converges to a new steady value.
  for (int i = 0; i < 100; ++i) p.AddComputeSample(1, 0.02, 10);
  EXPECT_NEAR(*p.ProcessingTime(1), 0.002, 1e-15);
}

TEST(ProfilerTest, MeanFirstSamplesAveragesUntilTheSmoothingTakesOver) {
  ProfilerOptions o = Options();  // smoothing 0.25: the first four samples are averaged
  o.mean_first_samples = true;
  OnlineProfiler p(o, 1, 1);
  p.AddComputeSample(0, 0.4, 100);  // 4 ms
  EXPECT_DOUBLE_EQ(*p.ProcessingTime(0), 0.004);
  p.AddComputeSample(0, 0.8, 100);  // (4 + 8) / 2 = 6 ms (the default: 5 ms)
  EXPECT_DOUBLE_EQ(*p.ProcessingTime(0), 0.006);
  p.AddComputeSample(0, 0.0, 10);  // (4 + 8 + 0) / 3 = 4 ms
  EXPECT_NEAR(*p.ProcessingTime(0), 0.004, 1e-15);
  p.AddComputeSample(0, 0.8, 100);  // (4 + 8 + 0 + 8) / 4 = 5 ms: weight 1/4 = smoothing
  EXPECT_NEAR(*p.ProcessingTime(0), 0.005, 1e-15);
  p.AddComputeSample(0, 0.0, 10);  // from here on 0.25 a sample: 0.75 * 5 = 3.75 ms
  EXPECT_NEAR(*p.ProcessingTime(0), 0.00375, 1e-15);
  // The link's moments likewise: one size, so the predicted time is the mean time.
  p.AddTransferSample(0, 5000, 0.002);
  p.AddTransferSample(0, 5000, 0.004);
  EXPECT_NEAR(*p.TransferTime(0, 5000), 0.003, 1e-12);  // the default: 0.0025
  OnlineProfiler d(Options(), 0, 1);
  d.AddTransferSample(0, 5000, 0.002);
  d.AddTransferSample(0, 5000, 0.004);
  EXPECT_NEAR(*d.TransferTime(0, 5000), 0.0025, 1e-12);
}

TEST(ProfilerTest, LinkFitRecoversBandwidthAndLatency) {
  OnlineProfiler p(Options(), 0, 1);
  // 15 Mb/s = 1.875e6 B/s and 20 ms latency, message sizes 1-60 kB.
  const double bw = 1.875e6, lat = 0.020;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> size(1000, 60000);
  for (int i = 0; i < 200; ++i) {
    const double b = size(rng);
    p.AddTransferSample(0, b, lat + b / bw);
  }
  const auto e = p.Link(0);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->samples, 200);
  EXPECT_NEAR(e->bandwidth_bytes_per_s, bw, bw * 1e-6);
  EXPECT_NEAR(e->latency_s, lat, 1e-9);
  EXPECT_NEAR(*p.TransferTime(0, 4096), lat + 4096 / bw, 1e-9);
}

TEST(ProfilerTest, LinkFitFollowsAChangeAndToleratesNoise) {
  OnlineProfiler p(Options(), 0, 1);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> size(1000, 60000);
  std::normal_distribution<double> noise(0.0, 0.0005);
  for (int i = 0; i < 200; ++i) {
    const double b = size(rng);
    p.AddTransferSample(0, b, 0.001 + b / 12.5e6 + noise(rng));  // 100 Mb/s, 1 ms
  }
  for (int i = 0; i < 200; ++i) {
    const double b = size(rng);
    p.AddTransferSample(0, b, 0.030 + b / 1.875e6 + noise(rng));  // 15 Mb/s, 30 ms
  }
  const auto e = p.Link(0);
  EXPECT_NEAR(e->bandwidth_bytes_per_s, 1.875e6, 0.1 * 1.875e6);
  EXPECT_NEAR(e->latency_s, 0.030, 0.003);
}

TEST(ProfilerTest, ConstantSizeFallsBackToZeroLatency) {
  OnlineProfiler p(Options(), 0, 1);
  for (int i = 0; i < 10; ++i) p.AddTransferSample(0, 5000, 0.002);
  const auto e = p.Link(0);
  EXPECT_EQ(e->latency_s, 0.0);
  EXPECT_NEAR(e->bandwidth_bytes_per_s, 2.5e6, 1e-6);
  EXPECT_NEAR(*p.TransferTime(0, 5000), 0.002, 1e-15);
}

TEST(ProfilerTest, RejectsBadSamplesAndOptions) {
  OnlineProfiler p(Options(), 2, 1);
  EXPECT_THROW(p.AddComputeSample(2, 0.1, 1), std::invalid_argument);
  EXPECT_THROW(p.AddComputeSample(0, -0.1, 1), std::invalid_argument);
  EXPECT_THROW(p.AddComputeSample(0, NAN, 1), std::invalid_argument);
  EXPECT_THROW(p.AddComputeSample(0, 0.1, 0), std::invalid_argument);
  EXPECT_THROW(p.AddTransferSample(1, 10, 0.1), std::invalid_argument);
  EXPECT_THROW(p.AddTransferSample(0, 0, 0.1), std::invalid_argument);
  EXPECT_THROW(p.AddTransferSample(0, 10, INFINITY), std::invalid_argument);
  ProfilerOptions bad = Options();
  bad.smoothing = 0;
  EXPECT_NE(bad.Validate().find("smoothing must be in (0, 1]"), std::string::npos);
  EXPECT_THROW(OnlineProfiler(bad, 1, 1), std::invalid_argument);
  bad = Options();
  bad.drift_fraction = -0.1;
  EXPECT_NE(bad.Validate().find("drift_fraction"), std::string::npos);
}

TEST(TriggerTest, StartThenNothingUntilAnEvent) {
  OnlineProfiler p(Options(), 3, 2);
  RedecideTrigger t(Options(), 3, 2);
  EXPECT_EQ(t.Check(p), RedecideReason::kStart);
  t.MarkDecided(p);
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  t.OnResampled();
  EXPECT_EQ(t.Check(p), RedecideReason::kResampled);
  t.MarkDecided(p);
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
}

TEST(TriggerTest, TierLostAndReturned) {
  OnlineProfiler p(Options(), 3, 2);
  RedecideTrigger t(Options(), 3, 2);
  t.MarkDecided(p);
  t.SetTierAvailable(2, true);  // no change: no event
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  t.SetTierAvailable(2, false);
  EXPECT_FALSE(t.TierAvailable(2));
  t.OnResampled();
  EXPECT_EQ(t.Check(p), RedecideReason::kTierLost);  // outranks resampling
  t.MarkDecided(p);
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  t.SetTierAvailable(2, true);
  EXPECT_EQ(t.Check(p), RedecideReason::kTierReturned);
  t.MarkDecided(p);
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  EXPECT_THROW(t.SetTierAvailable(3, true), std::invalid_argument);
}

TEST(TriggerTest, DriftAboveTwentyPercent) {
  ProfilerOptions o = Options();
  o.smoothing = 1.0;  // estimates follow the last sample, so the thresholds are exact
  OnlineProfiler p(o, 2, 1);
  RedecideTrigger t(o, 2, 1);
  p.AddComputeSample(0, 1.0, 100);  // 10 ms
  t.MarkDecided(p);
  p.AddComputeSample(0, 1.19, 100);  // +19 %
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  p.AddComputeSample(0, 0.81, 100);  // -19 %
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  p.AddComputeSample(0, 1.21, 100);  // +21 %
  EXPECT_EQ(t.Check(p), RedecideReason::kDrift);
  t.MarkDecided(p);
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  p.AddComputeSample(0, 1.21 * 0.79, 100);  // -21 % from the new reference
  EXPECT_EQ(t.Check(p), RedecideReason::kDrift);
  t.MarkDecided(p);
  // A tier measured for the first time after the decision is new information.
  p.AddComputeSample(1, 0.5, 10);
  EXPECT_EQ(t.Check(p), RedecideReason::kDrift);
  t.MarkDecided(p);
  // Link bandwidth (constant sizes: bandwidth = bytes / seconds).
  p.AddTransferSample(0, 10000, 0.010);
  EXPECT_EQ(t.Check(p), RedecideReason::kDrift);
  t.MarkDecided(p);
  p.AddTransferSample(0, 10000, 0.0118);  // bandwidth -15 %
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  p.AddTransferSample(0, 10000, 0.0130);  // bandwidth -23 %
  EXPECT_EQ(t.Check(p), RedecideReason::kDrift);
}

// Feeds alternating 1 kB / 50 kB messages at 10 MB/s with the given latency.
void FeedLink(OnlineProfiler* p, double latency_s) {
  for (int i = 0; i < 60; ++i) {
    const double bytes = i % 2 ? 1000 : 50000;
    p->AddTransferSample(0, bytes, latency_s + bytes / 1e7);
  }
}

TEST(TriggerTest, LatencyDriftHasAFloor) {
  ProfilerOptions o = Options();
  o.smoothing = 0.5;
  OnlineProfiler p(o, 0, 1);
  RedecideTrigger t(o, 0, 1);
  FeedLink(&p, 1e-5);
  t.MarkDecided(p);
  ASSERT_NEAR(p.Link(0)->latency_s, 1e-5, 1e-9);
  // Latency is compared against max(10 us, 1 ms floor): +140 us stays under 20 % of it...
  FeedLink(&p, 1.5e-4);
  EXPECT_EQ(t.Check(p), RedecideReason::kNone);
  // ...+490 us does not.
  FeedLink(&p, 5e-4);
  EXPECT_EQ(t.Check(p), RedecideReason::kDrift);
}

TEST(TriggerTest, ApplyEstimatesFillsThePaperInputs) {
  OnlineProfiler p(Options(), 3, 4);
  RedecideTrigger t(Options(), 3, 4);
  PaperIds ids;
  p.AddComputeSample(ids.robot, 0.6, 100);
  p.AddComputeSample(ids.cloud, 0.05, 50);
  for (int i = 0; i < 4; ++i) p.AddTransferSample(ids.robot_to_edge, 4000, 0.0004);
  for (int i = 0; i < 4; ++i) p.AddTransferSample(ids.cloud_to_edge, 200, 0.002);
  t.SetTierAvailable(ids.cloud, false);
  PaperInputs in;
  in.edge_process_s = 0.123;  // no estimate: kept
  in.edge_to_cloud_s = 0.5;
  ApplyEstimates(p, ids, 8000, 200, &in, &t);
  EXPECT_DOUBLE_EQ(in.robot_process_s, 0.006);
  EXPECT_DOUBLE_EQ(in.edge_process_s, 0.123);
  EXPECT_DOUBLE_EQ(in.cloud_process_s, 0.001);
  EXPECT_NEAR(in.robot_to_edge_s, 0.0008, 1e-15);  // 8000 B at 1e7 B/s
  EXPECT_DOUBLE_EQ(in.edge_to_cloud_s, 0.5);
  EXPECT_NEAR(in.cloud_to_edge_s, 0.002, 1e-15);
  EXPECT_FALSE(in.cloud_available);
}

}  // namespace
}  // namespace fogslam_offload
