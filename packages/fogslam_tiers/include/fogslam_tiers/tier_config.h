#ifndef FOGSLAM_TIERS_TIER_CONFIG_H_
#define FOGSLAM_TIERS_TIER_CONFIG_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "fogslam_offload/broker_options.h"

namespace fogslam_tiers {

// One tier process's configuration (`fogslam tier --config FILE`): a plain text file of
// `key = value` lines ('#' starts a comment). Every key is listed below; unknown keys are
// errors. Keys marked (edge) or (robot) matter only for that role.
struct TierConfig {
  std::string role;              // role: robot | edge | cloud
  std::string worker_id;         // worker_id: unique on the bus, e.g. "cloud-1"
  std::string edge_id = "edge";  // edge_id: the coordinator's worker id
  std::string url;               // url: LCM URL of this tier's link (robot, edge:
                                 //   robot-edge; cloud: edge-cloud); udpm://... or tcpq://...
  std::string cloud_url;         // cloud_url: (edge) the edge-cloud link when it is not
                                 //   `url`; the edge bridges the two ("" = one bus)
  std::vector<std::string> cloud_workers;  // cloud_workers: (edge) ids on the cloud link
  std::string key_file;                    // key_file: the file holding the shared HMAC
                                           //   secret (key_file.h: mode 0600, own user)
  std::string key;                         // the secret, read from key_file; never written
  double heartbeat_period_s = 0.1;         // heartbeat_period_s
  double loss_timeout_s = 0.5;             // loss_timeout_s: silent this long -> lost
  double retransmit_after_s = 0.05;        // retransmit_after_s: reliable messages
  int max_attempts = 200;                  // max_attempts: resends before giving up (backoff 8x)
  double drop_probability = 0.0;           // drop_probability: injected receive loss (tests)
  int threads = 1;                         // threads: stepping this tier's particles
  std::string filter_config;               // filter_config: [slam] .ini ("" = defaults)
  int64_t seed = 1;                        // seed: run seed (every tier must agree)
  // (robot)
  std::string log;        // log: input log
  int64_t max_scans = 0;  // max_scans: stop after this many read (0 = all)
  bool realtime = false;  // realtime: send each scan at its recorded time
                          //   (false: as fast as the pipeline allows)
  // (edge)
  int64_t particles = 30;            // particles
  std::string policy = "ilp";        // policy: static_robot|static_edge|static_cloud|ilp
  std::string out_dir;               // out_dir: where the run's outputs go
  std::vector<std::string> workers;  // workers: ids expected, comma-separated
  double join_wait_s = 3.0;          // join_wait_s: wait at start for every worker
  double robot_edge_mbps = 100.0;    // robot_edge_mbps: link bandwidth for the broker
  double edge_cloud_mbps = 15.0;     // edge_cloud_mbps
  bool measure_full_map = true;      // measure_full_map: compute full_map_bytes_equivalent
  // edge_async_step: (edge) the edge's own worker steps on a thread of its own, so the
  // coordinator takes the other tiers' results in (and times them) meanwhile.
  bool edge_async_step = true;
  bool migrate_by_replay = true;  // migrate_by_replay: a migrating particle travels as
                                  //   the trajectory nodes the receiver lacks; the receiver
                                  //   rebuilds its map from its scans (else: tiles)
  // replay_recompute: the receiver recomputes each step (only the ids travel) instead of
  //   receiving the poses. Off by default: the poses cost a few bytes per step, and a
  //   recomputed step costs the receiver (the robot, after a resampling) a whole
  //   particle-step where an insertion costs 0.04-0.4 of one.
  bool replay_recompute = false;
  // (edge) The broker's keys (prior_*, robot_*, *_cost*, broker_*, scan_bytes, ...): one
  // row each in fogslam_offload::BrokerOptionFields(), documented in docs/offload.md.
  fogslam_offload::BrokerOptions broker;
  double exit_after_s = 0.0;  // exit_after_s: (tests) SIGKILL-like exit after this long
  // Several robots (docs/offload.md "Several robots"). Robot i's tiers talk on channels of
  // their own (RobotChannelPrefix(i)), so the robots share the buses and the edge's and the
  // clouds' processes without hearing each other.
  int robots = 1;       // robots: (edge, cloud) the robots this tier serves, 1..robots
                        //   (1: one robot, on the plain channels)
  int robot_index = 0;  // robot_index: (robot) which robot this is (0: the only one)
  // joint_decision: (edge, robots > 1) with policy ilp the robots' brokers decide together
  //   (the joint model); false: each robot's broker alone.
  bool joint_decision = true;
  // start_poses: (edge, robots > 1) each robot's pose at its first processed scan in a
  //   frame common to them, "x,y,theta" (m, m, rad) per robot in order, ';' between; the
  //   edge then writes out_dir/merged.pgm/.yaml/.bt/.png ("" = no merged map).
  std::string start_poses;

  // Empty when valid; otherwise one message per bad key, naming it.
  std::vector<std::string> Validate() const;
};

// The channel prefix of robot `robot_index`'s tiers: "" for 0 (the only robot),
// "ROBOT<i>_" otherwise.
std::string RobotChannelPrefix(int robot_index);

// Robot i's part (1 <= i <= config.robots) of an edge or cloud tier that serves several
// robots: one robot (robots = 1, robot_index = i) and, on the edge, its outputs in
// out_dir/robot-<i>.
TierConfig RobotPartConfig(const TierConfig& config, int robot_index);

// Parses start_poses ("x,y,theta;..."): "" when valid (the poses in *poses), else what is
// wrong with which one.
std::string ParseStartPoses(const std::string& text, std::vector<std::array<double, 3>>* poses);

// Reads config->key from config->key_file (ReadKeyFile) when key_file is set. Returns ""
// on success, else "key_file: FILE: what is wrong".
std::string LoadTierKey(TierConfig* config);

// Reads a config file and the key file it names. Throws std::runtime_error naming the
// file and line of every unknown key or bad value, and every Validate() failure.
TierConfig LoadTierConfig(const std::string& path);

// Writes `config` in the format LoadTierConfig reads (key_file, never the key).
std::string TierConfigToText(const TierConfig& config);

// Runs one tier until the run ends (edge: writes the outputs; robot: streams the log).
// An edge or cloud serving several robots runs one tier per robot in this process
// (robot_parts.h). Returns the process exit code.
int RunTier(const TierConfig& config);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_TIER_CONFIG_H_
