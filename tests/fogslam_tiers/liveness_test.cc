#include "fogslam_tiers/liveness.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace fogslam_tiers {
namespace {

TEST(LivenessTracker, LossIsReportedOnceAfterTheTimeout) {
  LivenessTracker t(1.0);
  EXPECT_TRUE(t.Heard("cloud", 10.0));   // first contact counts as a return
  EXPECT_FALSE(t.Heard("cloud", 10.5));
  EXPECT_TRUE(t.Heard("edge", 11.0));
  EXPECT_TRUE(t.NewlyLost(11.4).empty());  // 0.9 s of silence
  EXPECT_EQ(t.NewlyLost(11.6), std::vector<std::string>{"cloud"});  // 1.1 s
  EXPECT_TRUE(t.NewlyLost(11.7).empty());  // reported once
  EXPECT_FALSE(t.IsAlive("cloud"));
  EXPECT_TRUE(t.IsAlive("edge"));
  EXPECT_EQ(t.Alive(), std::vector<std::string>{"edge"});
}

TEST(LivenessTracker, ALostWorkerReturns) {
  LivenessTracker t(0.5);
  t.Heard("cloud", 0.0);
  ASSERT_EQ(t.NewlyLost(1.0).size(), 1u);
  EXPECT_TRUE(t.Heard("cloud", 2.0));
  EXPECT_TRUE(t.IsAlive("cloud"));
  EXPECT_FALSE(t.Heard("cloud", 2.1));
}

TEST(LivenessTracker, OutOfOrderTimesDoNotRewindTheClock) {
  LivenessTracker t(1.0);
  t.Heard("robot", 5.0);
  t.Heard("robot", 4.0);
  EXPECT_TRUE(t.NewlyLost(5.9).empty());
  EXPECT_EQ(t.NewlyLost(6.1).size(), 1u);
}

TEST(LivenessTracker, UnknownWorkerIsNotAlive) {
  LivenessTracker t(1.0);
  EXPECT_FALSE(t.IsAlive("nobody"));
  EXPECT_THROW(LivenessTracker(0.0), std::invalid_argument);
  EXPECT_THROW(LivenessTracker(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace fogslam_tiers
