#include "fogslam_tiers/liveness.h"

#include <cmath>
#include <stdexcept>

namespace fogslam_tiers {

LivenessTracker::LivenessTracker(double timeout_s) : timeout_s_(timeout_s) {
  if (!(timeout_s > 0.0) || !std::isfinite(timeout_s))
    throw std::invalid_argument("liveness timeout_s must be > 0, got " + std::to_string(timeout_s));
}

bool LivenessTracker::Heard(const std::string& worker, double now_s) {
  State& s = workers_[worker];
  const bool returned = !s.alive;
  s.alive = true;
  if (now_s > s.last_heard_s) s.last_heard_s = now_s;
  return returned;
}

std::vector<std::string> LivenessTracker::NewlyLost(double now_s) {
  std::vector<std::string> lost;
  for (auto& [name, s] : workers_) {
    if (s.alive && now_s - s.last_heard_s > timeout_s_) {
      s.alive = false;
      lost.push_back(name);
    }
  }
  return lost;
}

bool LivenessTracker::IsAlive(const std::string& worker) const {
  const auto it = workers_.find(worker);
  return it != workers_.end() && it->second.alive;
}

std::vector<std::string> LivenessTracker::Alive() const {
  std::vector<std::string> alive;
  for (const auto& [name, s] : workers_)
    if (s.alive) alive.push_back(name);
  return alive;
}

}  // namespace fogslam_tiers
