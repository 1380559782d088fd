#ifndef FOGSLAM_TIERS_STEP_REPORT_H_
#define FOGSLAM_TIERS_STEP_REPORT_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "fogslam/broker_decision_t.hpp"
#include "fogslam/location_update_t.hpp"
#include "fogslam/particle_result_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam_io/stats_writer.h"
#include "fogslam_offload/broker.h"
#include "fogslam_tiers/secure_lcm.h"

namespace fogslam_tiers {

// The text of a split, "id=n id=n" in id order.
std::string SplitText(const std::map<std::string, int64_t>& split);

// Why the broker decided: "start", "resampling", ..., "drift: id step 12.3 ms at 40, ...".
std::string DecisionReason(const fogslam_offload::Decision& d);

// The decision's line in summary.json's events: "step S: decision (why, policy): split
// [model ...]" and a note per rule that shaped it.
std::string DecisionEvent(const fogslam_offload::Decision& d,
                          const fogslam_offload::BrokerOptions& options);
// A drift re-decision's outcome ("split kept (...)", "particles moved (...)"); "" when
// there is none to report.
std::string DriftEvent(const fogslam_offload::Decision& d,
                       const fogslam_offload::BrokerOptions& options);

// Bytes per link per step for steps.jsonl ("robot-edge", "edge-<id>"): what each worker
// reported it sent plus what this tier sent on the channels addressed to it.
class LinkMeter {
 public:
  struct Worker {
    std::string id;
    bool robot = false;
    int64_t reported_sent = 0;  // the worker's own total, as last reported
  };
  // This step's bytes per link, from the running totals (`sent`: this tier's, by channel).
  fogslam_io::JsonObject Step(const std::vector<Worker>& workers,
                              const std::map<std::string, int64_t>& sent);
  // What this tier has sent on the channels addressed to `id` (and, to the robot, the pose
  // channel).
  static int64_t SentTo(const std::map<std::string, int64_t>& sent, const std::string& id,
                        bool robot);

 private:
  std::map<std::string, int64_t> last_;
};

// The decision as one line of decisions.jsonl: step, trigger, status, policy, split, the
// objective's terms, and each rule that shaped it with its numbers ("rules":
// {"energy_budget": {"energy_j": .., "budget_j": ..}, "degraded": {"particles": ..}, ...}),
// and a drift outcome.
std::string DecisionJson(const fogslam_offload::Decision& d);

// The decision as published on the decision channel (lcm-spy, the monitor).
fogslam::broker_decision_t DecisionMessage(const fogslam_offload::Decision& d);

// The broker's part of summary.json: its model, counters, energy and learnt factors.
void AddBrokerSummary(const fogslam_offload::Broker& broker, fogslam_io::JsonObject* summary);
// The transport's part: retransmissions, local deliveries, rejected messages.
void AddTransportSummary(const SecureLcm& lcm, fogslam_io::JsonObject* summary);

// The location update of step `scan`: the best particle's pose, the weighted covariance
// of the particles about their mean (the heading's spread on the circle) and map -> odom.
// `log_weights[i]` belongs to `results[i]` (null: lost, weight -inf).
fogslam::location_update_t LocationUpdate(
    const fogslam::scan_t& scan, const fogslam::particle_result_t& best,
    const std::vector<double>& log_weights,
    const std::vector<const fogslam::particle_result_t*>& results, double neff);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_STEP_REPORT_H_
