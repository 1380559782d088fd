// Publishes, signed with the key in KEY_FILE (a key file as `fogslam run` writes one; a
// built-in key without it), one message of several fogslam types every 100 ms for the
// given seconds, so the lcm-spy, lcm-logger and monitor tests have live traffic.
// usage: lcm_publish_sample URL SECONDS [KEY_FILE]
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "fogslam/broker_decision_t.hpp"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/link_stats_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"
#include "fogslam/tier_stats_t.hpp"
#include "fogslam_tiers/key_file.h"
#include "fogslam_tiers/secure_lcm.h"

int main(int argc, char** argv) {
  if (argc != 3 && argc != 4) {
    std::cerr << "usage: lcm_publish_sample URL SECONDS [KEY_FILE]\n";
    return 2;
  }
  fogslam_tiers::SecureLcmOptions options;
  options.url = argv[1];
  options.sender = "edge";
  options.key = argc == 4 ? fogslam_tiers::ReadKeyFile(argv[3]) : "fogslam-sample";
  fogslam_tiers::SecureLcm lcm(options);
  const double seconds = std::atof(argv[2]);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int64_t step = 0;
  int64_t sent = 0;
  while (std::chrono::steady_clock::now() < end) {
    fogslam::scan_t scan{};
    scan.step = step;
    scan.num_ranges = 180;
    scan.ranges.assign(180, 2.5f);
    scan.valid.assign(180, 1);
    lcm.Publish("FOGSLAM_SCAN", &scan);
    fogslam::heartbeat_t hb{};
    hb.role = "edge";
    hb.cores = 2;
    hb.num_particles = 20;
    lcm.Publish("FOGSLAM_HEARTBEAT", &hb);
    fogslam::step_result_t res{};
    res.step = step;
    lcm.Publish("FOGSLAM_STEP_RESULT", &res);
    fogslam::tier_stats_t ts{};
    ts.role = "edge";
    ts.step = step;
    ts.num_particles = 20;
    ts.step_ms = 12.5;
    ts.per_particle_ms = 0.625;
    lcm.Publish("FOGSLAM_TIER_STATS", &ts);
    fogslam::link_stats_t ls{};
    ls.link = "edge-cloud";
    sent += 150000;
    ls.bytes_sent = sent;
    ls.bandwidth_mbps = 15.0;
    lcm.Publish("FOGSLAM_LINK_STATS", &ls);
    fogslam::broker_decision_t d{};
    d.step = step;
    d.policy = "ilp";
    d.status = "optimal";
    d.reason = "start";
    d.workers = {"robot", "edge", "cloud"};
    d.particles = {5, 20, 95};
    d.num_workers = 3;
    lcm.Publish("FOGSLAM_DECISION", &d);
    ++step;
    lcm.Handle(0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return 0;
}
