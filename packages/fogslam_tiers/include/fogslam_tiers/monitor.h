#ifndef FOGSLAM_TIERS_MONITOR_H_
#define FOGSLAM_TIERS_MONITOR_H_

#include <map>
#include <optional>
#include <string>

#include "fogslam/broker_decision_t.hpp"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/link_stats_t.hpp"
#include "fogslam/tier_stats_t.hpp"

namespace fogslam_tiers {

// What `fogslam monitor` shows: the latest statistics of every tier and link and the
// last broker decision, rendered as a plain-text table. Times are seconds on a
// monotonic clock, passed in.
class MonitorTable {
 public:
  void OnHeartbeat(const fogslam::heartbeat_t& m, double now_s);
  void OnTierStats(const fogslam::tier_stats_t& m, double now_s);
  void OnLinkStats(const fogslam::link_stats_t& m, double now_s);
  void OnDecision(const fogslam::broker_decision_t& m);

  // The table; a tier silent for more than stale_after_s is shown as "silent".
  std::string Render(double now_s, double stale_after_s = 1.0) const;

  size_t tiers() const { return tiers_.size(); }
  size_t links() const { return links_.size(); }

 private:
  struct Tier {
    std::string role;
    double last_heard_s = 0.0;
    std::optional<fogslam::tier_stats_t> stats;
    int32_t particles_from_heartbeat = 0;
  };
  struct Link {
    fogslam::link_stats_t last;
    double last_s = 0.0;
    double rate_mbps = 0.0;  // from the change of bytes_sent between the last two reports
  };
  std::map<std::string, Tier> tiers_;
  std::map<std::string, Link> links_;  // key: sender + " " + link
  std::optional<fogslam::broker_decision_t> decision_;
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_MONITOR_H_
