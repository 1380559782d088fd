#include "fogslam_tiers/monitor.h"

#include <cstdio>
#include <sstream>

namespace fogslam_tiers {
namespace {

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

}  // namespace

void MonitorTable::OnHeartbeat(const fogslam::heartbeat_t& m, double now_s) {
  Tier& t = tiers_[m.sender];
  t.role = m.role;
  t.last_heard_s = now_s;
  t.particles_from_heartbeat = m.num_particles;
}

void MonitorTable::OnTierStats(const fogslam::tier_stats_t& m, double now_s) {
  Tier& t = tiers_[m.sender];
  t.role = m.role;
  t.last_heard_s = now_s;
  t.stats = m;
}

void MonitorTable::OnLinkStats(const fogslam::link_stats_t& m, double now_s) {
  Link& l = links_[m.sender + " " + m.link];
  if (l.last_s > 0.0 && now_s > l.last_s && m.bytes_sent >= l.last.bytes_sent) {
    l.rate_mbps = 8e-6 * static_cast<double>(m.bytes_sent - l.last.bytes_sent) / (now_s - l.last_s);
  }
  l.last = m;
  l.last_s = now_s;
}

void MonitorTable::OnDecision(const fogslam::broker_decision_t& m) { decision_ = m; }

std::string MonitorTable::Render(double now_s, double stale_after_s) const {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-12s %-6s %-7s %9s %9s %10s %8s %8s %9s\n", "tier", "role",
                "state", "particles", "step_ms", "ms/part", "rss_mb", "tiles", "rejected");
  out << line;
  for (const auto& [name, t] : tiers_) {
    const bool silent = now_s - t.last_heard_s > stale_after_s;
    const int particles = t.stats ? t.stats->num_particles : t.particles_from_heartbeat;
    std::snprintf(line, sizeof(line), "%-12s %-6s %-7s %9d %9s %10s %8s %8s %9s\n", name.c_str(),
                  t.role.c_str(), silent ? "silent" : "alive", particles,
                  t.stats ? Format("%.2f", t.stats->step_ms).c_str() : "-",
                  t.stats ? Format("%.3f", t.stats->per_particle_ms).c_str() : "-",
                  t.stats ? Format("%.1f", t.stats->rss_mb).c_str() : "-",
                  t.stats ? std::to_string(t.stats->tiles_held).c_str() : "-",
                  t.stats ? std::to_string(t.stats->rejected_messages).c_str() : "-");
    out << line;
  }
  if (!links_.empty()) {
    std::snprintf(line, sizeof(line), "\n%-24s %10s %10s %10s %10s %11s %8s\n", "link (reporter)",
                  "sent_mb", "recv_mb", "rate_mbps", "est_mbps", "latency_ms", "resends");
    out << line;
    for (const auto& [key, l] : links_) {
      const std::string label = l.last.link + " (" + l.last.sender + ")";
      std::snprintf(line, sizeof(line), "%-24s %10.3f %10.3f %10.3f %10.3f %11.2f %8lld\n",
                    label.c_str(), 1e-6 * l.last.bytes_sent, 1e-6 * l.last.bytes_received,
                    l.rate_mbps, l.last.bandwidth_mbps, 1e3 * l.last.latency_s,
                    static_cast<long long>(l.last.retransmissions));
      out << line;
    }
  }
  out << "\nlast decision: ";
  if (!decision_) {
    out << "none yet\n";
  } else {
    const auto& d = *decision_;
    out << "step " << d.step << ", policy " << d.policy << ", " << d.status << " (" << d.reason
        << "):";
    for (int i = 0; i < d.num_workers; ++i) out << " " << d.workers[i] << "=" << d.particles[i];
    out << Format(", makespan %.2f ms", 1e3 * d.makespan_s)
        << Format(", objective %.4g", d.objective) << Format(", solved in %.1f us", d.solve_us)
        << "\n";
  }
  return out.str();
}

}  // namespace fogslam_tiers
