#include "fogslam_tiers/monitor.h"

#include <gtest/gtest.h>

namespace fogslam_tiers {
namespace {

TEST(MonitorTable, ShowsTiersLinksAndTheDecision) {
  MonitorTable table;
  fogslam::tier_stats_t s{};
  s.sender = "cloud-1";
  s.role = "cloud";
  s.num_particles = 95;
  s.step_ms = 40.5;
  s.per_particle_ms = 0.426;
  table.OnTierStats(s, 10.0);
  fogslam::heartbeat_t hb{};
  hb.sender = "robot";
  hb.role = "robot";
  hb.num_particles = 5;
  table.OnHeartbeat(hb, 10.0);
  fogslam::link_stats_t l{};
  l.sender = "edge";
  l.link = "edge-cloud";
  l.bytes_sent = 1000000;
  table.OnLinkStats(l, 10.0);
  l.bytes_sent = 2000000;  // 1 MB in 0.5 s = 16 Mbit/s
  table.OnLinkStats(l, 10.5);
  fogslam::broker_decision_t d{};
  d.step = 12;
  d.policy = "ilp";
  d.status = "optimal";
  d.reason = "resampling";
  d.workers = {"robot", "edge", "cloud-1"};
  d.particles = {5, 20, 95};
  d.num_workers = 3;
  d.makespan_s = 0.0405;
  table.OnDecision(d);

  const std::string text = table.Render(10.6);
  EXPECT_EQ(table.tiers(), 2u);
  EXPECT_NE(text.find("cloud-1      cloud  alive          95     40.50      0.426"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("robot        robot  alive           5"), std::string::npos) << text;
  EXPECT_NE(text.find("16.000"), std::string::npos) << text;
  EXPECT_NE(text.find("robot=5 edge=20 cloud-1=95"), std::string::npos) << text;
  EXPECT_NE(text.find("makespan 40.50 ms"), std::string::npos) << text;

  const std::string later = table.Render(12.0);
  EXPECT_NE(later.find("cloud-1      cloud  silent"), std::string::npos) << later;
}

TEST(MonitorTable, EmptyTableSaysSo) {
  MonitorTable table;
  EXPECT_NE(table.Render(0.0).find("last decision: none yet"), std::string::npos);
}

}  // namespace
}  // namespace fogslam_tiers
