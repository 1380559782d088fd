#include "fogslam_tiers/liveness.h"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "fogslam/heartbeat_t.hpp"

namespace fogslam_tiers {
namespace {

// The watcher only listens (heartbeats): it takes no acks, so forged ones cost it nothing.
SecureLcmOptions WithoutAcks(SecureLcmOptions options) {
  options.receive = ReceiveMode::kSubscriptionsOnly;
  return options;
}

}  // namespace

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

double LivenessTracker::SilentFor(const std::string& worker, double now_s) const {
  const auto it = workers_.find(worker);
  return it == workers_.end() ? 0.0 : now_s - it->second.last_heard_s;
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

LivenessWatcher::LivenessWatcher(const SecureLcmOptions& options, double timeout_s,
                                 std::function<void(const Event&)> on_lost)
    : lcm_(WithoutAcks(options)), on_lost_(std::move(on_lost)), tracker_(timeout_s) {
  // kHeartbeatChannel (worker.h).
  lcm_.Subscribe<fogslam::heartbeat_t>("FOGSLAM_HEARTBEAT", [this](const fogslam::heartbeat_t& m) {
    const double now = Now();
    std::lock_guard<std::mutex> lock(mutex_);
    roles_[m.sender] = m.role;
    if (tracker_.Heard(m.sender, now)) events_.push_back(Event{m.sender, m.role, false, 0.0, now});
  });
  thread_ = std::thread([this] { Loop(); });
}

LivenessWatcher::~LivenessWatcher() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

double LivenessWatcher::Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::vector<LivenessWatcher::Event> LivenessWatcher::TakeEvents() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<Event> out;
  out.swap(events_);
  return out;
}

void LivenessWatcher::Heard(const std::string& worker) {
  const double now = Now();
  std::lock_guard<std::mutex> lock(mutex_);
  if (tracker_.Heard(worker, now))
    events_.push_back(Event{worker, roles_[worker], false, 0.0, now});
}

void LivenessWatcher::Loop() {
  while (!stop_.load()) {
    if (lcm_.Handle(10) < 0) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const double now = Now();
    std::vector<Event> lost;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const auto& w : tracker_.NewlyLost(now)) {
        Event e{w, roles_[w], true, tracker_.SilentFor(w, now), now};
        events_.push_back(e);
        lost.push_back(std::move(e));
      }
    }
    for (const auto& e : lost)
      if (on_lost_) on_lost_(e);
  }
}

}  // namespace fogslam_tiers
