#include "fogslam_ros/params.h"

#include <ros/names.h>

#include "fogslam_tiers/tier.h"
#include "param_table.h"

namespace fogslam_ros {
namespace {

std::string Join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& p : v) s += (s.empty() ? "" : "; ") + p;
  return s;
}

ParamTable NodeTable(NodeOptions* o) {
  ParamTable t;
  t.AddString("map_frame", &o->map_frame, "",
              "the map frame (REP-105) of `pose` and the published map");
  t.AddString("odom_frame", &o->odom_frame, "",
              "the odometry frame; the node broadcasts map -> odom");
  t.AddString("base_frame", &o->base_frame, "", "the robot's base frame; odometry is odom -> this");
  t.AddChoice(
      "odom_source", {"tf", "topic"}, [o](const std::string& s) { o->odom_source = s; },
      [o] { return o->odom_source; },
      "tf: odometry is odom_frame -> base_frame at each scan's stamp; topic: nav_msgs/Odometry on "
      "`odom`, interpolated");
  t.AddDouble("tf_wait_s", &o->tf_wait_s, "s",
              "how long to wait for odom -> base at a scan's stamp");
  t.AddDouble("map_publish_period_s", &o->map_publish_period_s, "s",
              "`map` and `map_metadata` (latched) at most this often");
  t.AddDouble("transform_publish_period_s", &o->transform_publish_period_s, "s",
              "map -> odom rebroadcast period (0: on each update only)");
  t.AddDouble("transform_tolerance_s", &o->transform_tolerance_s, "s",
              "map -> odom is stamped this far ahead of its scan");
  t.AddString("save_map_stem", &o->save_map_stem, "",
              "`~save_map` writes STEM.pgm, STEM.yaml and STEM.bt (relative: to the node's working "
              "directory)");
  t.AddString("policy", &o->policy, "",
              "(edge) the broker policy plugin, by pluginlib lookup name");
  t.AddBool("publish_tf", &o->publish_tf, "", "broadcast map -> odom (false: only `pose`)");
  t.AddDouble("end_after_idle_s", &o->end_after_idle_s, "s",
              "(robot, scans from `scan`) end the run once no scan came for this long after the "
              "first (0: never)");
  t.AddInt("max_queued_scans", &o->max_queued_scans, "scans",
           "(robot) scans received and not yet taken, at most; the oldest beyond are dropped");
  t.AddNamespace("filter");
  t.AddNamespace("tier");
  // The policy's own namespace is "<package>/<Name>": its first component.
  const std::string::size_type slash = o->policy.find('/');
  if (slash != std::string::npos && slash > 0) t.AddNamespace(o->policy.substr(0, slash));
  return t;
}

ParamTable FilterTable(fogslam_rbpf::FilterOptions* o) {
  ParamTable t;
  t.AddDouble("resolution_m", &o->resolution_m, "m", "grid cell size");
  t.AddDouble("usable_range_m", &o->usable_range_m, "m",
              "beams are cut here and beyond it only clear cells");
  t.AddBool("no_return_clears", &o->no_return_clears, "",
            "\"no return\" beams clear cells along the usable range (false: skipped)");
  t.AddDouble("score_sigma_m2", &o->score_sigma_m2, "m^2",
              "scan matcher's score variance (GMapping sigma)");
  t.AddDouble("likelihood_sigma_m2", &o->likelihood_sigma_m2, "m^2",
              "likelihood variance for the proposal and the weights (GMapping lsigma)");
  t.AddDouble("null_likelihood", &o->null_likelihood, "",
              "log-likelihood of an unmatched beam, before division by likelihood_sigma_m2");
  t.AddInt("kernel_size", &o->kernel_size, "cells",
           "search (2k+1)^2 cells around each endpoint (GMapping kernelSize)");
  t.AddDouble("occupancy_threshold", &o->occupancy_threshold, "",
              "a cell counts as occupied above this probability");
  t.AddBool("free_cell_check", &o->free_cell_check, "",
            "also require the cell one step back along the beam to be free");
  t.AddDouble("match_linear_step_m", &o->match_linear_step_m, "m",
              "hill climbing's first translation step (GMapping lstep)");
  t.AddDouble("match_angular_step_rad", &o->match_angular_step_rad, "rad",
              "hill climbing's first rotation step (GMapping astep)");
  t.AddInt("match_refinements", &o->match_refinements, "",
           "times hill climbing halves its steps (GMapping iterations)");
  t.AddInt("match_max_iterations", &o->match_max_iterations, "",
           "hill climbing moves at most, over all refinements (a guard)");
  t.AddInt("beam_skip", &o->beam_skip, "beams",
           "hill climbing scores every (n+1)-th hit (GMapping lskip)");
  t.AddInt("likelihood_beam_skip", &o->likelihood_beam_skip, "beams",
           "the likelihood (proposal, weights) uses every (n+1)-th hit");
  t.AddDouble("min_score", &o->min_score, "",
              "a match scoring at most this failed: the motion model is used (GMapping "
              "minimumScore)");
  t.AddDouble(
      "wide_match_score_fraction", &o->wide_match_score_fraction, "",
      "wide search when the match scores below this fraction of the matching beams (0: off)");
  t.AddDouble("wide_match_linear_m", &o->wide_match_linear_m, "m",
              "wide search: translation offset of its starts");
  t.AddDouble("wide_match_angular_rad", &o->wide_match_angular_rad, "rad",
              "wide search: heading step of its starts");
  t.AddInt("wide_match_angular_steps", &o->wide_match_angular_steps, "",
           "wide search: heading steps each side");
  t.AddInt("wide_match_climbs", &o->wide_match_climbs, "",
           "wide search: hill climbs from the best starts");
  t.AddDouble("loop_search_linear_m", &o->loop_search_linear_m, "m",
              "loop-closure search: translation window each side of the match (0: off)");
  t.AddDouble("loop_search_angular_rad", &o->loop_search_angular_rad, "rad",
              "loop-closure search: heading window each side");
  t.AddDouble("loop_search_coarse_m", &o->loop_search_coarse_m, "m",
              "loop-closure search: coarse grid cell");
  t.AddDouble("loop_search_max_range_m", &o->loop_search_max_range_m, "m",
              "loop-closure search: hits used within this range");
  t.AddInt("loop_search_candidates", &o->loop_search_candidates, "",
           "loop-closure search: climbs from this many best poses");
  t.AddDouble("loop_search_score_margin", &o->loop_search_score_margin, "",
              "loop-closure search: a closure must beat the local match by this fraction");
  t.AddDouble("loop_search_radius_m", &o->loop_search_radius_m, "m",
              "loop-closure search: runs when the match is this near an old node of the particle's "
              "trajectory");
  t.AddInt("loop_search_min_age_steps", &o->loop_search_min_age_steps, "steps",
           "loop-closure search: how old that node must be");
  t.AddInt("loop_search_window_steps", &o->loop_search_window_steps, "steps",
           "loop-closure search: recent nodes that must have been away from it");
  t.AddChoice(
      "proposal", {"paper", "gmapping"},
      [o](const std::string& s) {
        o->proposal = s == "paper" ? fogslam_rbpf::ProposalMode::kPaper
                                   : fogslam_rbpf::ProposalMode::kGmapping;
      },
      [o] {
        return std::string(o->proposal == fogslam_rbpf::ProposalMode::kPaper ? "paper"
                                                                             : "gmapping");
      },
      "paper: Grisetti et al. 2007's proposal; gmapping: the published GMapping code's shortcut");
  t.AddDouble("gmapping_motion_scale", &o->gmapping_motion_scale, "",
              "gmapping proposal: motion-model sigmas times this, once per processed scan");
  t.AddBool("match_from_motion_sample", &o->match_from_motion_sample, "",
            "paper proposal: hill climbing starts from a motion-model sample, not the odometry "
            "prediction");
  t.AddInt("proposal_half_steps", &o->proposal_half_steps, "steps",
           "K = (2h+1)^3 poses evaluated around the match");
  t.AddDouble("proposal_linear_step_m", &o->proposal_linear_step_m, "m",
              "spacing of the proposal's poses in x and y");
  t.AddDouble("proposal_angular_step_rad", &o->proposal_angular_step_rad, "rad",
              "spacing of the proposal's poses in heading");
  t.AddDouble("proposal_min_sigma_m", &o->proposal_min_sigma_m, "m",
              "floor on the drawn Gaussian's std in x and y");
  t.AddDouble("proposal_min_sigma_rad", &o->proposal_min_sigma_rad, "rad",
              "floor on the drawn Gaussian's std in heading");
  t.AddDouble("motion_srr", &o->motion_srr, "m/m",
              "odometry noise: translation per translation (GMapping srr)");
  t.AddDouble("motion_srt", &o->motion_srt, "rad/m",
              "odometry noise: rotation per translation (GMapping srt)");
  t.AddDouble("motion_str", &o->motion_str, "m/rad",
              "odometry noise: translation per rotation (GMapping str)");
  t.AddDouble("motion_stt", &o->motion_stt, "rad/rad",
              "odometry noise: rotation per rotation (GMapping stt)");
  t.AddBool("scan_odometry", &o->scan_odometry, "",
            "process a scan early when the laser's heading change differs from the wheels'");
  t.AddDouble("scan_odometry_min_matched", &o->scan_odometry_min_matched, "",
              "scan odometry is used when this fraction of the matching beams find a mapped cell");
  t.AddDouble("scan_odometry_keyframe_m", &o->scan_odometry_keyframe_m, "m",
              "a new keyframe scan after this translation");
  t.AddDouble("scan_odometry_keyframe_rad", &o->scan_odometry_keyframe_rad, "rad",
              "a new keyframe scan after this rotation");
  t.AddDouble("scan_odometry_trigger_rad", &o->scan_odometry_trigger_rad, "rad",
              "heading difference between laser and wheels that processes a scan early");
  t.AddDouble("linear_update_m", &o->linear_update_m, "m",
              "process a scan once the robot moved this far (GMapping linearUpdate)");
  t.AddDouble("angular_update_rad", &o->angular_update_rad, "rad",
              "or turned this much (GMapping angularUpdate)");
  t.AddDouble("resample_threshold", &o->resample_threshold, "", "resample when N_eff < this x N");
  t.AddDouble("obs_gain", &o->obs_gain, "",
              "weights are normalised as exp((lw - max) / (obs_gain x N)) (GMapping ogain)");
  return t;
}

ParamTable SolveTable(fogslam_offload::SolveOptions* o) {
  ParamTable t;
  t.AddInt64("node_limit", &o->node_limit, "nodes",
             "branch-and-bound nodes at most; then the best split found (status limit)");
  t.AddDouble("relative_tolerance", &o->relative_tolerance, "",
              "a node is pruned when its bound is >= incumbent - this x |incumbent|");
  return t;
}

// The [reader] section of a filter .ini (fogslam_rbpf::LoadReaderOptions reads it; no ROS
// parameter sets it): facts of the sensor and the log.
ParamTable ReaderTable(fogslam_io::ReaderOptions* o) {
  ParamTable t;
  t.AddDouble("max_range_m", &o->max_range_m, "m",
              "beams at or beyond this range are \"no return\" (0: the log's own maximum range)");
  t.AddDouble("odometry_lead_s", &o->odometry_lead_s, "s",
              "(CARMEN) the odometry written with a scan is the pose this long after the scan "
              "was taken; in [0, 10]");
  return t;
}

ParamTable TierTable(fogslam_tiers::TierConfig* c) {
  ParamTable t;
  t.AddString("role", &c->role, "", "robot, edge or cloud");
  t.AddString("worker_id", &c->worker_id, "",
              "unique on the bus, e.g. cloud-1 (letters, digits, - and _)");
  t.AddString("edge_id", &c->edge_id, "", "the coordinator's worker id");
  t.AddString("url", &c->url, "",
              "LCM URL of this tier's link (robot, edge: robot-edge; cloud: edge-cloud)");
  t.AddString("cloud_url", &c->cloud_url, "",
              "(edge) the edge-cloud link when it is not `url` (empty: one bus)");
  t.AddStringList("cloud_workers", &c->cloud_workers, "", "(edge) worker ids on the cloud link");
  t.AddString("key_file", &c->key_file, "",
              "file holding the run's HMAC key (mode 0600, owned by the user)");
  t.AddDouble("heartbeat_period_s", &c->heartbeat_period_s, "s", "heartbeat period");
  t.AddDouble("loss_timeout_s", &c->loss_timeout_s, "s", "a tier silent this long is lost");
  t.AddDouble("retransmit_after_s", &c->retransmit_after_s, "s",
              "first resend of an unacknowledged message");
  t.AddInt("max_attempts", &c->max_attempts, "", "resends before giving up (backoff up to 8x)");
  t.AddDouble("drop_probability", &c->drop_probability, "", "injected receive loss, for tests");
  t.AddInt("threads", &c->threads, "", "threads stepping this tier's particles");
  t.AddString("filter_config", &c->filter_config, "",
              "filter .ini ([slam], [reader]; empty: the defaults)");
  t.AddInt64("seed", &c->seed, "", "run seed; every tier must agree");
  t.AddString("log", &c->log, "", "(robot) the log to stream");
  t.AddInt64("max_scans", &c->max_scans, "scans",
             "(robot) stop after this many scans read (0: all)");
  t.AddBool("realtime", &c->realtime, "",
            "(robot) send each scan at its recorded time (false: as fast as the pipeline allows)");
  t.AddInt64("particles", &c->particles, "", "(edge) particles in the filter");
  t.AddString("policy", &c->policy, "", "(edge) static_robot, static_edge, static_cloud or ilp");
  t.AddString("out_dir", &c->out_dir, "", "(edge) where the run's outputs go");
  t.AddStringList("workers", &c->workers, "", "(edge) worker ids expected");
  t.AddDouble("join_wait_s", &c->join_wait_s, "s", "(edge) wait at start for every worker");
  t.AddDouble("robot_edge_mbps", &c->robot_edge_mbps, "Mbit/s",
              "(edge) robot-edge bandwidth prior for the broker");
  t.AddDouble("edge_cloud_mbps", &c->edge_cloud_mbps, "Mbit/s",
              "(edge) edge-cloud bandwidth prior for the broker");
  t.AddBool("measure_full_map", &c->measure_full_map, "",
            "(edge) compute full_map_bytes_equivalent in summary.json");
  t.AddBool("edge_async_step", &c->edge_async_step, "",
            "(edge) the edge's own worker steps on a thread of its own");
  t.AddBool("migrate_by_replay", &c->migrate_by_replay, "",
            "a migrating particle travels as the trajectory nodes the receiver lacks, rebuilt from "
            "scans (false: tiles)");
  t.AddBool("replay_recompute", &c->replay_recompute, "",
            "the receiver recomputes migrated steps, only ids travel (false: the poses travel)");
  // The broker's keys, from its one table.
  for (const auto& f : fogslam_offload::BrokerOptionFields()) {
    switch (f.type) {
      case fogslam_offload::OptionType::kDouble:
        t.AddDouble(f.key, &(c->broker.*f.dbl), f.unit, f.help);
        break;
      case fogslam_offload::OptionType::kInt:
        t.AddInt(f.key, &(c->broker.*f.i32), f.unit, f.help);
        break;
      case fogslam_offload::OptionType::kBool:
        t.AddBool(f.key, &(c->broker.*f.flag), f.unit, f.help);
        break;
      case fogslam_offload::OptionType::kChoice:
        t.AddString(f.key, &(c->broker.*f.str), f.unit, f.help);
        break;
    }
  }
  t.AddDouble("exit_after_s", &c->exit_after_s, "s",
              "(tests) exit abruptly after this long (0: never)");
  t.AddInt("robots", &c->robots, "",
           "(edge, cloud) robots this tier serves, each on channels of its own (1: one robot, "
           "on the plain channels)");
  t.AddInt("robot_index", &c->robot_index, "",
           "(robot) which robot of several this is, 1..robots (0: the only one)");
  t.AddBool("joint_decision", &c->joint_decision, "",
            "(edge, robots > 1) with policy ilp the robots' brokers decide together (the joint "
            "model; false: each alone)");
  t.AddString("start_poses", &c->start_poses, "",
              "(edge, robots > 1) each robot's first pose in a common frame, x,y,theta per "
              "robot, ';' between: the edge writes merged.pgm/.yaml/.bt/.png (empty: none)");
  return t;
}

// Loads through `table`, then validates; "field message" problems get `where`/ in front.
template <typename Validator>
void LoadAndValidate(const ParamTable& table, const XmlRpc::XmlRpcValue& tree,
                     const std::string& where, Validator validate) {
  std::vector<std::string> problems;
  table.Load(tree, where, &problems);
  if (problems.empty()) {
    for (const std::string& p : validate()) problems.push_back(where + "/" + p);
  }
  if (!problems.empty()) throw ParamError(problems);
}

bool ValidFrame(const std::string& f) {
  return !f.empty() && f[0] != '/' && f.find_first_of(" \t\n") == std::string::npos;
}

}  // namespace

ParamError::ParamError(const std::vector<std::string>& problems)
    : std::runtime_error("bad parameter: " + Join(problems)), problems_(problems) {}

std::vector<std::string> NodeOptions::Validate() const {
  std::vector<std::string> e;
  for (const auto& [name, value] :
       {std::pair<const char*, const std::string*>{"map_frame", &map_frame},
        {"odom_frame", &odom_frame},
        {"base_frame", &base_frame}}) {
    if (!ValidFrame(*value)) {
      e.push_back(std::string(name) +
                  " must be a frame name without a leading '/' or spaces, got '" + *value + "'");
    }
  }
  if (map_frame == odom_frame || odom_frame == base_frame || map_frame == base_frame) {
    e.push_back("map_frame must differ from odom_frame and base_frame, odom_frame from base_frame");
  }
  if (odom_source != "tf" && odom_source != "topic") {
    e.push_back("odom_source must be tf or topic, got '" + odom_source + "'");
  }
  if (!(tf_wait_s >= 0.0 && tf_wait_s <= 10.0)) e.push_back("tf_wait_s must be in [0, 10]");
  if (!(map_publish_period_s > 0.0)) e.push_back("map_publish_period_s must be > 0");
  if (!(transform_publish_period_s >= 0.0)) e.push_back("transform_publish_period_s must be >= 0");
  if (!(transform_tolerance_s >= 0.0)) e.push_back("transform_tolerance_s must be >= 0");
  if (save_map_stem.empty()) e.push_back("save_map_stem must not be empty");
  if (!(end_after_idle_s >= 0.0)) e.push_back("end_after_idle_s must be >= 0");
  if (max_queued_scans < 1) e.push_back("max_queued_scans must be >= 1");
  const std::string::size_type slash = policy.find('/');
  if (slash == std::string::npos || slash == 0 || slash + 1 == policy.size()) {
    e.push_back(
        "policy must be a plugin lookup name 'package/Name' (e.g. fogslam_offload/Ilp), got '" +
        policy + "'");
  }
  return e;
}

NodeOptions NodeOptionsFromParams(const XmlRpc::XmlRpcValue& tree, const std::string& where) {
  NodeOptions o;
  // The policy decides which sub-namespace holds its options: read it first.
  if (tree.valid() && tree.getType() == XmlRpc::XmlRpcValue::TypeStruct &&
      tree.hasMember("policy")) {
    ParamTable just_policy;
    just_policy.AddString("policy", &o.policy, "", "");
    XmlRpc::XmlRpcValue only;
    only["policy"] = tree["policy"];
    std::vector<std::string> problems;
    just_policy.Load(only, where, &problems);
    if (!problems.empty()) throw ParamError(problems);
  }
  LoadAndValidate(NodeTable(&o), tree, where, [&o] { return o.Validate(); });
  return o;
}

fogslam_rbpf::FilterOptions FilterOptionsFromParams(const XmlRpc::XmlRpcValue& tree,
                                                    const std::string& where) {
  fogslam_rbpf::FilterOptions o;
  // FilterOptions::Validate messages read "field rule".
  LoadAndValidate(FilterTable(&o), tree, where, [&o] { return o.Validate(); });
  return o;
}

fogslam_offload::SolveOptions SolveOptionsFromParams(const XmlRpc::XmlRpcValue& tree,
                                                     const std::string& where) {
  fogslam_offload::SolveOptions o;
  LoadAndValidate(SolveTable(&o), tree, where, [&o]() -> std::vector<std::string> {
    const std::string e = o.Validate();
    if (e.empty()) return {};
    return {e};
  });
  return o;
}

fogslam_tiers::TierConfig TierConfigFromParams(const XmlRpc::XmlRpcValue& tree,
                                               const std::string& where,
                                               const fogslam_tiers::TierConfig& defaults) {
  fogslam_tiers::TierConfig c = defaults;
  // TierConfig::Validate messages read "key: rule". A robot node without a log takes
  // its scans from the `scan` topic.
  // The HMAC key is read from key_file (mode 0600, the user's own), never a parameter.
  LoadAndValidate(TierTable(&c), tree, where, [&c] {
    const std::string key_error = fogslam_tiers::LoadTierKey(&c);
    if (!key_error.empty()) return std::vector<std::string>{key_error};
    return fogslam_tiers::ValidateTierConfig(c, /*has_scan_source=*/true);
  });
  return c;
}

std::string DumpNodeOptions(const NodeOptions& options) {
  NodeOptions copy = options;
  return NodeTable(&copy).Dump();
}

std::string DumpFilterOptions(const fogslam_rbpf::FilterOptions& options) {
  fogslam_rbpf::FilterOptions copy = options;
  return FilterTable(&copy).Dump();
}

std::string DumpSolveOptions(const fogslam_offload::SolveOptions& options) {
  fogslam_offload::SolveOptions copy = options;
  return SolveTable(&copy).Dump();
}

std::string DumpTierConfig(const fogslam_tiers::TierConfig& config) {
  fogslam_tiers::TierConfig copy = config;
  return TierTable(&copy).Dump();
}

std::string DumpReaderOptions(const fogslam_io::ReaderOptions& options) {
  fogslam_io::ReaderOptions copy = options;
  return ReaderTable(&copy).Dump();
}

std::string ConfigurationReference() {
  const auto all = [](const std::string&) { return true; };
  const auto not_broker = [](const std::string& key) {
    return fogslam_offload::FindBrokerOption(key) == nullptr;
  };
  const std::string head = "| key | type | unit | default | meaning |\n|---|---|---|---|---|\n";
  fogslam_rbpf::FilterOptions filter;
  fogslam_io::ReaderOptions reader;
  fogslam_tiers::TierConfig tier;
  NodeOptions node;
  fogslam_offload::SolveOptions solve;
  std::string out =
      "# Configuration reference\n\n"
      "<!-- Generated by `fogslam config keys` from the option tables in the code "
      "(`cmake --build build --target configuration-doc` rewrites it); the test "
      "configuration_doc_test fails when the two differ. Edit the tables, not this file. -->\n\n"
      "Every key fogslam reads, with its type, unit and default. An unknown key, a value of "
      "the wrong type or one outside its range is an error that names the key, before any "
      "work starts.\n\n"
      "| where | format | keys |\n|---|---|---|\n"
      "| filter `.ini` (`fogslam slam --config`, `fogslam run --config`, the tier key "
      "`filter_config`, ROS `~tier/filter_config`) | `key = value` under `[slam]` and "
      "`[reader]` | [Filter](#filter-slam), [Log reading](#log-reading-reader) |\n"
      "| ROS parameters of a tier node or nodelet | YAML under the node's private namespace | "
      "[ROS node](#ros-node), `~filter/` [Filter](#filter-slam), `~tier/` [Tier](#tier) and "
      "[Broker](#broker), `~<policy>/` [Solver](#solver) |\n"
      "| tier config file (`fogslam tier --config`; `fogslam run` writes one per tier in "
      "`OUT/tiers/`) | `key = value` lines, `#` comments | [Tier](#tier), [Broker](#broker) |\n"
      "| links file (`fogslam run --links`) | `key = value` lines | the link keys listed in "
      "`fogslam run --help` and every [Broker](#broker) key |\n\n"
      "A shipped per-log `.ini` (`packages/fogslam_rbpf/config/`) sets only `[reader]` keys, "
      "facts of the sensor and the log; the filter keys keep their defaults for every log "
      "(`docs/filter.md`).\n\n";
  out +=
      "## Filter: `[slam]`\n\nThe particle filter (`fogslam_rbpf::FilterOptions`); ROS: "
      "`~filter/<key>`.\n\n" +
      head + FilterTable(&filter).Reference(all) + "\n";
  out +=
      "## Log reading: `[reader]`\n\nHow a log is read (`fogslam_io::ReaderOptions`); "
      "only in a filter `.ini`.\n\n" +
      head + ReaderTable(&reader).Reference(all) + "\n";
  out +=
      "## Tier\n\nOne tier process (`fogslam_tiers::TierConfig`); ROS: `~tier/<key>`. "
      "(robot) and (edge) mark keys only that role reads. The HMAC key itself is never a "
      "key: it is read from `key_file`.\n\n" +
      head + TierTable(&tier).Reference(not_broker) + "\n";
  out +=
      "## Broker\n\nThe offload broker on the edge (`fogslam_offload::BrokerOptions`, "
      "`docs/offload.md`); keys of the tier config, `~tier/<key>` and the links file. "
      "`fogslam offload keys` prints this table alone.\n\n" +
      fogslam_offload::BrokerOptionsReference() + "\n";
  out +=
      "## ROS node\n\nA tier node's or nodelet's own parameters (`fogslam_ros::NodeOptions`), "
      "`~<key>`.\n\n" +
      head + NodeTable(&node).Reference(all) + "\n";
  out +=
      "## Solver\n\nThe branch-and-bound's limits (`fogslam_offload::SolveOptions`); ROS: "
      "under the policy's lookup name, e.g. `~fogslam_offload/Ilp/node_limit`.\n\n" +
      head + SolveTable(&solve).Reference(all);
  return out;
}

XmlRpc::XmlRpcValue GetParamTree(const ros::NodeHandle& nh, const std::string& sub,
                                 std::string* where) {
  const std::string name =
      sub.empty() ? nh.getNamespace() : ros::names::append(nh.getNamespace(), sub);
  if (where != nullptr) *where = name;
  XmlRpc::XmlRpcValue value;
  if (!nh.getParam(name, value)) return XmlRpc::XmlRpcValue();
  return value;
}

}  // namespace fogslam_ros
