#ifndef FOGSLAM_TIERS_SCAN_HISTORY_H_
#define FOGSLAM_TIERS_SCAN_HISTORY_H_

#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>

#include "fogslam/control_t.hpp"
#include "fogslam_tiers/secure_lcm.h"
#include "worker.h"

namespace fogslam_tiers {

// Resends scans a worker never saw (its kScanRequestChannel request) from the edge's
// cache, at half the worker's link rate, so the resend does not crowd out the step traffic.
class ScanHistory {
 public:
  ScanHistory(std::string edge_id, SecureLcm* lcm, const Worker* cache)
      : edge_id_(std::move(edge_id)), lcm_(lcm), cache_(cache) {}

  // Queues the steps of `request` from `sender` (pairs of first, last step); malformed
  // ranges are reported on stderr and ignored.
  void OnRequest(const fogslam::control_t& request);
  // Sends what each alive worker's budget allows now. `link_mbps` gives a worker's link
  // rate, or < 0 when the worker is unknown or not alive (its queue is dropped).
  void Send(double now_s, const std::function<double(const std::string&)>& link_mbps);

  int64_t sent() const { return sent_; }
  int64_t bytes() const { return bytes_; }
  int64_t unavailable() const { return unavailable_; }

 private:
  std::string edge_id_;
  SecureLcm* lcm_;
  const Worker* cache_;
  // Scans to resend, by worker, and each one's send budget (bytes; a token bucket).
  std::map<std::string, std::set<int64_t>> queue_;
  std::map<std::string, double> tokens_;
  double last_s_ = 0.0;
  int64_t sent_ = 0, bytes_ = 0, unavailable_ = 0;
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_SCAN_HISTORY_H_
