// Publishes one message of every fogslam type every 100 ms for the given seconds, so
// lcm-spy and lcm-logger tests have live traffic. usage: lcm_publish_sample URL SECONDS
#include <lcm/lcm-cpp.hpp>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "fogslam/broker_decision_t.hpp"
#include "fogslam/heartbeat_t.hpp"
#include "fogslam/scan_t.hpp"
#include "fogslam/step_result_t.hpp"
#include "fogslam/tier_stats_t.hpp"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: lcm_publish_sample URL SECONDS\n";
    return 2;
  }
  lcm::LCM lcm(argv[1]);
  if (!lcm.good()) {
    std::cerr << "lcm_publish_sample: cannot open " << argv[1] << "\n";
    return 1;
  }
  const double seconds = std::atof(argv[2]);
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  int64_t seq = 0;
  while (std::chrono::steady_clock::now() < end) {
    const int64_t now = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
    fogslam::scan_t scan{};
    scan.utime = now;
    scan.sender = "robot";
    scan.seq = seq;
    scan.step = seq;
    scan.num_ranges = 180;
    scan.ranges.assign(180, 2.5f);
    scan.valid.assign(180, 1);
    lcm.publish("FOGSLAM_SCAN", &scan);
    fogslam::heartbeat_t hb{};
    hb.utime = now;
    hb.sender = "edge";
    hb.seq = seq;
    hb.role = "edge";
    hb.cores = 2;
    lcm.publish("FOGSLAM_HEARTBEAT", &hb);
    fogslam::step_result_t res{};
    res.utime = now;
    res.sender = "cloud";
    res.seq = seq;
    res.step = seq;
    lcm.publish("FOGSLAM_STEP_RESULT", &res);
    fogslam::tier_stats_t ts{};
    ts.utime = now;
    ts.sender = "edge";
    ts.role = "edge";
    ts.seq = seq;
    lcm.publish("FOGSLAM_TIER_STATS", &ts);
    fogslam::broker_decision_t d{};
    d.utime = now;
    d.sender = "edge";
    d.seq = seq;
    d.policy = "ilp";
    d.status = "optimal";
    lcm.publish("FOGSLAM_DECISION", &d);
    ++seq;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return 0;
}
