#ifndef FOGSLAM_TIERS_TIER_CONFIG_H_
#define FOGSLAM_TIERS_TIER_CONFIG_H_

#include <cstdint>
#include <string>
#include <vector>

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
  double deadline_s = 1.0;           // deadline_s: Tres, a step slower than this is a miss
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
  // (edge) The broker's model (DESIGN.md 5). The per-particle step times are priors:
  // each tier's measured time (an EWMA of its reports) replaces its prior after its
  // first step, and the measured bytes per migration replace migration_bytes_prior.
  double prior_robot_particle_s = 0.004;   // prior_robot_particle_s: Pr, s per particle
  double prior_edge_particle_s = 0.002;    // prior_edge_particle_s: Pe, s per particle
  double prior_cloud_particle_s = 0.001;   // prior_cloud_particle_s: Pc, s per particle
  double robot_particle_power_w = 2.0;     // robot_particle_power_w: Er = this * Pr, W
  double robot_comm_energy_j = 1e-4;       // robot_comm_energy_j: Eo, J per particle
  double robot_energy_factor = 0.0;        // robot_energy_factor: omega, J per particle
  double robot_energy_budget_j = 1e9;      // robot_energy_budget_j: Ethr, J
  double edge_cost = 0.001;                // edge_cost: Ce, cost units per particle
  double cloud_cost = 0.0005;              // cloud_cost: Cc, cost units per particle
  double edge_cost_weight = 1.0;           // edge_cost_weight: alpha (dimensionless)
  double cloud_cost_weight = 1.0;          // cloud_cost_weight: beta (dimensionless)
  double broker_rho = 1000.0;              // broker_rho: rho, cost units per s of makespan
  double broker_deadline_s = 1e6;          // broker_deadline_s: Tres, x*T <= this on every
                                           //   tier, s (1e6: no limit)
  double scan_bytes = 3000.0;              // scan_bytes: one observation on the wire, bytes
  double update_bytes = 300.0;             // update_bytes: one location update, bytes
  double migration_bytes_prior = 20000.0;  // migration_bytes_prior: one migration, bytes
  // (edge) The per-step extension (docs/offload.md "Per-step terms"). broker_model:
  // per_step (default): each tier used is charged its scan transfer, result return and
  // step overhead once per step, measured online, plus broker_serial_s; a particle adds
  // its process time and its result bytes. paper: DESIGN.md 5 as written (every particle
  // charged scan_bytes and update_bytes, nothing measured but the process times).
  std::string broker_model = "per_step";  // broker_model: per_step | paper
  double prior_robot_step_s = 0.002;      // prior_robot_step_s: a tier's step overhead
  double prior_edge_step_s = 0.0005;      // prior_edge_step_s:   besides the transfers,
  double prior_cloud_step_s = 0.0005;     // prior_cloud_step_s:  until measured, s
  double broker_serial_s = 0.001;         // broker_serial_s: H, serial s per tier used
  double broker_edge_serial_s = 0.001;    // broker_edge_serial_s: H of the edge's own
                                          //   worker (3 ms before it stepped on a thread
                                          //   of its own; docs/offload.md)
  double broker_idle_decay = 0.05;        // broker_idle_decay: per step, towards the prior
  // broker_work_scale_max: a tier holding no particles is priced at its prior times how
  // much heavier the busy tiers' steps are than their priors, clamped to [1/max, max];
  // 1: at its prior (docs/offload.md, "Idle tiers").
  double broker_work_scale_max = 2.0;
  double broker_drift_fraction = 0.2;     // broker_drift_fraction: re-decide on this drift
  // broker_drift_min_gain: a drift re-decision moves particles only when the modelled
  // makespan falls by at least this fraction, the moves' amortised cost included.
  double broker_drift_min_gain = 0.1;
  // broker_drift_min_gain_s: and by at least this many seconds (also for
  // broker_drift_repeat's moves): at 10 particles every move modelled to gain 0.8-1.3 ms
  // of a ~9 ms step ran slower than one tier (docs/offload.md).
  double broker_drift_min_gain_s = 0.0015;
  // broker_drift_min_samples: nor before every tier holding particles has been measured
  // on this many steps (its first ones are averaged: one odd early scan moved particles
  // off a tier that was not slow; at 5, mit-killian's slow first steps still did:
  // docs/offload.md).
  int broker_drift_min_samples = 10;
  // broker_drift_repeat: but a gain of at least half broker_drift_min_gain found on this
  // many drift re-decisions in a row moves them (0: never): a split that is off stays
  // off otherwise (docs/offload.md).
  int broker_drift_repeat = 3;
  // broker_drift_repeat_gain: the gain (fraction of the present split's modelled makespan)
  // that counts towards broker_drift_repeat (a gain of broker_drift_min_gain moves at
  // once); half the default broker_drift_min_gain.
  double broker_drift_repeat_gain = 0.05;
  // broker_drift_horizon_steps: a drift move's cost is spread over at least this many
  // steps (else over the mean interval between placements so far, which early in a run
  // is the few steps run: docs/offload.md); 0 or 1: no floor.
  int broker_drift_horizon_steps = 30;
  // broker_end_horizon: when the robot knows where the run ends (a log replay counts its
  // steps when it starts), a placement's moves are paid over at most the steps left, so
  // a move a few steps before the end, which cannot pay for itself, is not made.
  bool broker_end_horizon = true;
  // broker_decision_smoothing: the per-particle process time the broker decides on is a
  // moving mean with this weight per step (0: the one drift is measured on, weight 0.2,
  // which fires at its highs and lows).
  double broker_decision_smoothing = 0.0;
  // broker_split_min_gain: the dynamic policy spreads particles over several tiers only
  // when that beats the best one-tier split's modelled time (moves included) by at least
  // this fraction. A split waits every step for the slowest of its tiers, whose step
  // times jitter independently, and coordinates them; one tier does neither, and the
  // model prices neither.
  double broker_split_min_gain = 0.05;
  // broker_replay_insert_fraction: inserting one scan into a map, as a fraction of one
  // particle step (the broker's charge for a migration rebuilt by replay; the filter's
  // profile has insertion at 13-15 % of a step).
  double broker_replay_insert_fraction = 0.15;
  double exit_after_s = 0.0;  // exit_after_s: (tests) SIGKILL-like exit after this long

  // Empty when valid; otherwise one message per bad key, naming it.
  std::vector<std::string> Validate() const;
};

// Reads config->key from config->key_file (ReadKeyFile) when key_file is set. Returns ""
// on success, else "key_file: FILE: what is wrong".
std::string LoadTierKey(TierConfig* config);

// Reads a config file and the key file it names. Throws std::runtime_error naming the
// file and line of every unknown key or bad value, and every Validate() failure.
TierConfig LoadTierConfig(const std::string& path);

// Writes `config` in the format LoadTierConfig reads (key_file, never the key).
std::string TierConfigToText(const TierConfig& config);

// Runs one tier until the run ends (edge: writes the outputs; robot: streams the log).
// Returns the process exit code.
int RunTier(const TierConfig& config);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_TIER_CONFIG_H_
