#ifndef FOGSLAM_TIERS_LIVENESS_H_
#define FOGSLAM_TIERS_LIVENESS_H_

#include <map>
#include <string>
#include <vector>

namespace fogslam_tiers {

// Tracks which workers are alive from the times their messages arrive. A worker is lost
// once it has been silent for longer than the timeout, and returns when heard again.
// Time is passed in (seconds on any monotonic clock), so the logic is testable.
class LivenessTracker {
 public:
  // Throws std::invalid_argument unless timeout_s > 0.
  explicit LivenessTracker(double timeout_s);

  // Records that `worker` was heard at `now_s`. Returns true when this is a return:
  // the worker was known and lost, or had never been heard before.
  bool Heard(const std::string& worker, double now_s);

  // Workers that have crossed the timeout since the last call, in name order. Each loss
  // is reported once.
  std::vector<std::string> NewlyLost(double now_s);

  bool IsAlive(const std::string& worker) const;
  std::vector<std::string> Alive() const;  // name order
  double timeout_s() const { return timeout_s_; }

 private:
  struct State {
    double last_heard_s = 0.0;
    bool alive = false;
  };
  double timeout_s_;
  std::map<std::string, State> workers_;
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_LIVENESS_H_
