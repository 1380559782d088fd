#include "scan_history.h"

#include <algorithm>
#include <cstdio>

namespace fogslam_tiers {

void ScanHistory::OnRequest(const fogslam::control_t& m) {
  if (m.num_ids % 2 != 0) {
    std::fprintf(stderr, "edge: scan request from %s with %d step bounds (not pairs); ignored\n",
                 m.sender.c_str(), m.num_ids);
    return;
  }
  std::set<int64_t>& queue = queue_[m.sender];
  int64_t unavailable = 0;
  for (int32_t i = 0; i + 1 < m.num_ids; i += 2) {
    const int64_t first = m.particle_ids[i], last = m.particle_ids[i + 1];
    if (first < 0 || last < first || last - first > 1000000) {
      std::fprintf(stderr, "edge: scan request from %s for steps %lld-%lld; ignored\n",
                   m.sender.c_str(), static_cast<long long>(first), static_cast<long long>(last));
      continue;
    }
    for (int64_t s = first; s <= last; ++s) {
      if (cache_->CachedScan(s) != nullptr)
        queue.insert(s);
      else
        ++unavailable;  // the worker falls back to the whole state
    }
  }
  unavailable_ += unavailable;
  std::fprintf(stderr, "edge: %s asked for %zu scans it never saw; resending%s\n", m.sender.c_str(),
               queue.size(),
               unavailable > 0 ? (" (" + std::to_string(unavailable) + " not here)").c_str() : "");
}

void ScanHistory::Send(double now, const std::function<double(const std::string&)>& link_mbps) {
  const double dt = last_s_ > 0.0 ? now - last_s_ : 0.0;
  last_s_ = now;
  for (auto it = queue_.begin(); it != queue_.end();) {
    const std::string& w = it->first;
    const double mbps = link_mbps(w);
    if (it->second.empty() || mbps < 0.0) {
      tokens_.erase(w);
      it = queue_.erase(it);
      continue;
    }
    // Half the link's rate, in bursts below tbf's (the testbed's) 10 ms of the link.
    const double rate = 0.5 * mbps * 1e6 / 8.0, cap = std::max(3000.0, 0.005 * rate);
    double& tokens = tokens_.emplace(w, cap).first->second;
    tokens = std::min(cap, tokens + dt * rate);
    while (!it->second.empty() && tokens > 0.0) {
      const int64_t step = *it->second.begin();
      it->second.erase(it->second.begin());
      const fogslam::scan_t* cached = cache_->CachedScan(step);
      if (cached == nullptr) continue;
      fogslam::scan_t copy = *cached;
      copy.plan_step = kHistoryPlanStep;
      const int64_t bytes = lcm_->PublishReliable(For(kWorkPrefix, w), &copy, w,
                                                  LogGiveUp(edge_id_, For(kWorkPrefix, w)));
      tokens -= static_cast<double>(bytes);
      ++sent_;
      bytes_ += bytes;
    }
    ++it;
  }
}

}  // namespace fogslam_tiers
