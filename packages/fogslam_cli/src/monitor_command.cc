// fogslam monitor: a live, headless table of what the tiers report over LCM.
#include <unistd.h>

#include <chrono>
#include <iostream>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_tiers/key_file.h"
#include "fogslam_tiers/monitor.h"
#include "fogslam_tiers/secure_lcm.h"

namespace fogslam_cli {
namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

int RunMonitor(int argc, char** argv, int first) {
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string key_file;
  double duration_s = 0.0;
  double interval_s = 1.0;
  FlagParser flags("fogslam monitor",
                   "Prints a live table of the tiers (particles, ms per step, link rates) and the "
                   "broker's last decision, from their LCM statistics. Messages that fail "
                   "authentication are ignored.");
  flags.AddString("lcm-url", &url, "LCM URL the tiers publish their statistics on");
  flags.AddString("key-file", &key_file,
                  "file whose first line is the run's HMAC key (mode 0600, yours; `fogslam run` "
                  "writes OUT/tiers/key)");
  flags.AddDouble("duration", &duration_s, "stop after this many seconds (0: run until killed)");
  flags.AddDouble("interval", &interval_s, "seconds between tables");
  if (auto code = ParseOrExit(flags, argc, argv, first)) return *code;
  if (key_file.empty()) {
    std::cerr << "fogslam monitor: --key-file is required (the tiers sign every message)\n";
    return 2;
  }
  std::string key;
  try {
    key = fogslam_tiers::ReadKeyFile(key_file);
  } catch (const std::exception& e) {
    std::cerr << "fogslam monitor: error: " << e.what() << "\n";
    return 1;
  }
  if (duration_s < 0.0 || interval_s <= 0.0) {
    std::cerr << "fogslam monitor: --duration must be >= 0 and --interval > 0\n";
    return 2;
  }

  fogslam_tiers::SecureLcmOptions options;
  options.url = url;
  options.sender = "monitor-" + std::to_string(getpid());
  options.key = key;
  fogslam_tiers::SecureLcm lcm(options);
  fogslam_tiers::MonitorTable table;
  lcm.Subscribe<fogslam::heartbeat_t>(
      "FOGSLAM_HEARTBEAT", [&](const fogslam::heartbeat_t& m) { table.OnHeartbeat(m, Now()); });
  lcm.Subscribe<fogslam::tier_stats_t>(
      "FOGSLAM_TIER_STATS", [&](const fogslam::tier_stats_t& m) { table.OnTierStats(m, Now()); });
  lcm.Subscribe<fogslam::link_stats_t>(
      "FOGSLAM_LINK_STATS", [&](const fogslam::link_stats_t& m) { table.OnLinkStats(m, Now()); });
  lcm.Subscribe<fogslam::broker_decision_t>(
      "FOGSLAM_DECISION", [&](const fogslam::broker_decision_t& m) { table.OnDecision(m); });

  const bool tty = isatty(STDOUT_FILENO);
  const double start = Now();
  double next_print = start + interval_s;
  for (;;) {
    if (lcm.Handle(50) < 0) {
      std::cerr << "fogslam monitor: LCM error on " << url << "\n";
      return 1;
    }
    const double now = Now();
    const bool done = duration_s > 0.0 && now - start >= duration_s;
    if (now >= next_print || done) {
      if (tty) std::cout << "\033[H\033[2J";
      std::cout << "fogslam monitor  " << url << "  t=" << static_cast<int>(now - start)
                << " s  rejected messages: " << lcm.rejected().Total() << "\n"
                << table.Render(now) << std::endl;
      next_print = now + interval_s;
    }
    if (done) return 0;
  }
}

}  // namespace fogslam_cli
