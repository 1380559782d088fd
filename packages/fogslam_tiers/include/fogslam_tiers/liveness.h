#ifndef FOGSLAM_TIERS_LIVENESS_H_
#define FOGSLAM_TIERS_LIVENESS_H_

#include <atomic>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "fogslam_tiers/secure_lcm.h"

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
  // Seconds since `worker` was last heard (0 when never).
  double SilentFor(const std::string& worker, double now_s) const;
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

// Liveness on a thread of its own: hears the heartbeats on an LCM instance of its own
// and declares a worker lost as soon as it has been silent past the timeout, however
// busy the tier's loop is (a long resampling, plan or migration). The loop takes the
// losses and returns, in the order they happened, with TakeEvents() and reacts.
class LivenessWatcher {
 public:
  struct Event {
    std::string worker;
    std::string role;     // from its heartbeats
    bool lost = false;    // lost (silent past the timeout), else heard (first, or again)
    double silent_s = 0;  // (lost) how long it had been silent when declared lost
    double at_s = 0;      // when, on the steady clock
  };
  // Opens its own LCM with `options` (sender is only its name there) and starts its
  // thread. on_lost runs on that thread when a worker is declared lost (may be empty).
  // Throws as SecureLcm does, std::invalid_argument unless timeout_s > 0.
  LivenessWatcher(const SecureLcmOptions& options, double timeout_s,
                  std::function<void(const Event&)> on_lost);
  ~LivenessWatcher();  // stops and joins its thread
  LivenessWatcher(const LivenessWatcher&) = delete;
  LivenessWatcher& operator=(const LivenessWatcher&) = delete;

  std::vector<Event> TakeEvents();
  // Treats `worker` as heard now (the tier itself, heard late only if its own
  // heartbeat thread stalls).
  void Heard(const std::string& worker);

 private:
  void Loop();
  static double Now();

  SecureLcm lcm_;
  std::function<void(const Event&)> on_lost_;
  std::mutex mutex_;  // guards everything below
  LivenessTracker tracker_;
  std::map<std::string, std::string> roles_;
  std::vector<Event> events_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_LIVENESS_H_
