#include "run_report.h"

#include "fogslam_io/file_util.h"
#include "fogslam_io/stats_writer.h"
#include "step_report.h"

namespace fogslam_tiers {

void WriteRunReport(const TierConfig& config, const RunReport& r,
                    const fogslam_offload::Broker& broker, const SecureLcm& lcm) {
  const fogslam_offload::BrokerCounters& bc = broker.counters();
  const int64_t processed = r.processed_scans;
  fogslam_io::JsonObject stats;
  stats.Add("wall_s", r.wall_s)
      .Add("processed_scans", processed)
      .Add("ms_per_scan", processed > 0 ? 1000.0 * r.wall_s / processed : 0.0)
      .Add("resamplings", bc.resamplings)
      .Add("final_neff", r.final_neff)
      .Add("particles", config.particles)
      .Add("seed", config.seed)
      .Add("config",
           config.filter_config.empty() ? std::string("(defaults)") : config.filter_config);
  fogslam_io::WriteFileAtomically(config.out_dir + "/stats.json", stats.str() + "\n");
  fogslam_io::JsonObject summary, split;
  for (const auto& [w, n] : r.final_split) split.Add(w, n);
  std::string events;
  for (const auto& e : r.events) events += (events.empty() ? "" : "; ") + e;
  const MigrationTotals& m = r.moved;
  summary.Add("policy", config.policy)
      .Add("particles", config.particles)
      .Add("seed", config.seed)
      .Add("processed_scans", processed)
      .Add("final_split", split)
      .Add("migrations", m.migrations)
      .Add("migrated_bytes", m.migrated_bytes)
      .Add("full_map_bytes_equivalent", m.full_map_bytes)
      .Add("full_map_to_migrated_ratio",
           m.migrated_bytes > 0 ? static_cast<double>(m.full_map_bytes) / m.migrated_bytes : 0.0)
      .Add("migrations_rebuilt", m.rebuilt)
      .Add("migrations_fallback", m.fallbacks)
      .Add("history_scans_resent", r.history_scans_resent)
      .Add("history_bytes_resent", r.history_bytes_resent)
      .Add("history_scans_unavailable", r.history_scans_unavailable)
      .Add("deadline_misses", r.deadline_misses)
      .Add("run_steps_announced", r.run_steps_announced)
      .Add("tiers_lost", r.tiers_lost)
      .Add("final_neff", r.final_neff)
      .Add("wall_s", r.wall_s)
      .Add("events", events);
  AddBrokerSummary(broker, &summary);
  AddTransportSummary(lcm, &summary);
  fogslam_io::WriteFileAtomically(config.out_dir + "/summary.json", summary.str() + "\n");
}

}  // namespace fogslam_tiers
