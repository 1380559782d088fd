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
  t.AddString("map_frame", &o->map_frame);
  t.AddString("odom_frame", &o->odom_frame);
  t.AddString("base_frame", &o->base_frame);
  t.AddChoice(
      "odom_source", {"tf", "topic"}, [o](const std::string& s) { o->odom_source = s; },
      [o] { return o->odom_source; });
  t.AddDouble("tf_wait_s", &o->tf_wait_s);
  t.AddDouble("map_publish_period_s", &o->map_publish_period_s);
  t.AddDouble("transform_publish_period_s", &o->transform_publish_period_s);
  t.AddDouble("transform_tolerance_s", &o->transform_tolerance_s);
  t.AddString("save_map_stem", &o->save_map_stem);
  t.AddString("policy", &o->policy);
  t.AddBool("publish_tf", &o->publish_tf);
  t.AddDouble("end_after_idle_s", &o->end_after_idle_s);
  t.AddInt("max_queued_scans", &o->max_queued_scans);
  t.AddNamespace("filter");
  t.AddNamespace("tier");
  // The policy's own namespace is "<package>/<Name>": its first component.
  const std::string::size_type slash = o->policy.find('/');
  if (slash != std::string::npos && slash > 0) t.AddNamespace(o->policy.substr(0, slash));
  return t;
}

ParamTable FilterTable(fogslam_rbpf::FilterOptions* o) {
  ParamTable t;
  t.AddDouble("resolution_m", &o->resolution_m);
  t.AddDouble("usable_range_m", &o->usable_range_m);
  t.AddBool("no_return_clears", &o->no_return_clears);
  t.AddDouble("score_sigma_m2", &o->score_sigma_m2);
  t.AddDouble("likelihood_sigma_m2", &o->likelihood_sigma_m2);
  t.AddDouble("null_likelihood", &o->null_likelihood);
  t.AddInt("kernel_size", &o->kernel_size);
  t.AddDouble("occupancy_threshold", &o->occupancy_threshold);
  t.AddBool("free_cell_check", &o->free_cell_check);
  t.AddDouble("match_linear_step_m", &o->match_linear_step_m);
  t.AddDouble("match_angular_step_rad", &o->match_angular_step_rad);
  t.AddInt("match_refinements", &o->match_refinements);
  t.AddInt("match_max_iterations", &o->match_max_iterations);
  t.AddInt("beam_skip", &o->beam_skip);
  t.AddInt("likelihood_beam_skip", &o->likelihood_beam_skip);
  t.AddDouble("min_score", &o->min_score);
  t.AddDouble("wide_match_score_fraction", &o->wide_match_score_fraction);
  t.AddDouble("wide_match_linear_m", &o->wide_match_linear_m);
  t.AddDouble("wide_match_angular_rad", &o->wide_match_angular_rad);
  t.AddInt("wide_match_angular_steps", &o->wide_match_angular_steps);
  t.AddInt("wide_match_climbs", &o->wide_match_climbs);
  t.AddDouble("loop_search_linear_m", &o->loop_search_linear_m);
  t.AddDouble("loop_search_angular_rad", &o->loop_search_angular_rad);
  t.AddDouble("loop_search_coarse_m", &o->loop_search_coarse_m);
  t.AddDouble("loop_search_max_range_m", &o->loop_search_max_range_m);
  t.AddInt("loop_search_candidates", &o->loop_search_candidates);
  t.AddDouble("loop_search_score_margin", &o->loop_search_score_margin);
  t.AddDouble("loop_search_radius_m", &o->loop_search_radius_m);
  t.AddInt("loop_search_min_age_steps", &o->loop_search_min_age_steps);
  t.AddInt("loop_search_window_steps", &o->loop_search_window_steps);
  t.AddChoice(
      "proposal", {"paper", "gmapping"},
      [o](const std::string& s) {
        o->proposal = s == "paper" ? fogslam_rbpf::ProposalMode::kPaper
                                   : fogslam_rbpf::ProposalMode::kGmapping;
      },
      [o] {
        return std::string(o->proposal == fogslam_rbpf::ProposalMode::kPaper ? "paper"
                                                                             : "gmapping");
      });
  t.AddDouble("gmapping_motion_scale", &o->gmapping_motion_scale);
  t.AddBool("match_from_motion_sample", &o->match_from_motion_sample);
  t.AddInt("proposal_half_steps", &o->proposal_half_steps);
  t.AddDouble("proposal_linear_step_m", &o->proposal_linear_step_m);
  t.AddDouble("proposal_angular_step_rad", &o->proposal_angular_step_rad);
  t.AddDouble("proposal_min_sigma_m", &o->proposal_min_sigma_m);
  t.AddDouble("proposal_min_sigma_rad", &o->proposal_min_sigma_rad);
  t.AddDouble("motion_srr", &o->motion_srr);
  t.AddDouble("motion_srt", &o->motion_srt);
  t.AddDouble("motion_str", &o->motion_str);
  t.AddDouble("motion_stt", &o->motion_stt);
  t.AddBool("scan_odometry", &o->scan_odometry);
  t.AddDouble("scan_odometry_min_matched", &o->scan_odometry_min_matched);
  t.AddDouble("scan_odometry_keyframe_m", &o->scan_odometry_keyframe_m);
  t.AddDouble("scan_odometry_keyframe_rad", &o->scan_odometry_keyframe_rad);
  t.AddDouble("scan_odometry_trigger_rad", &o->scan_odometry_trigger_rad);
  t.AddDouble("linear_update_m", &o->linear_update_m);
  t.AddDouble("angular_update_rad", &o->angular_update_rad);
  t.AddDouble("resample_threshold", &o->resample_threshold);
  t.AddDouble("obs_gain", &o->obs_gain);
  return t;
}

ParamTable SolveTable(fogslam_offload::SolveOptions* o) {
  ParamTable t;
  t.AddInt64("node_limit", &o->node_limit);
  t.AddDouble("relative_tolerance", &o->relative_tolerance);
  return t;
}

ParamTable TierTable(fogslam_tiers::TierConfig* c) {
  ParamTable t;
  t.AddString("role", &c->role);
  t.AddString("worker_id", &c->worker_id);
  t.AddString("edge_id", &c->edge_id);
  t.AddString("url", &c->url);
  t.AddString("cloud_url", &c->cloud_url);
  t.AddStringList("cloud_workers", &c->cloud_workers);
  t.AddString("key_file", &c->key_file);
  t.AddDouble("heartbeat_period_s", &c->heartbeat_period_s);
  t.AddDouble("loss_timeout_s", &c->loss_timeout_s);
  t.AddDouble("retransmit_after_s", &c->retransmit_after_s);
  t.AddInt("max_attempts", &c->max_attempts);
  t.AddDouble("drop_probability", &c->drop_probability);
  t.AddInt("threads", &c->threads);
  t.AddString("filter_config", &c->filter_config);
  t.AddInt64("seed", &c->seed);
  t.AddString("log", &c->log);
  t.AddInt64("max_scans", &c->max_scans);
  t.AddBool("realtime", &c->realtime);
  t.AddInt64("particles", &c->particles);
  t.AddString("policy", &c->policy);
  t.AddString("out_dir", &c->out_dir);
  t.AddStringList("workers", &c->workers);
  t.AddDouble("join_wait_s", &c->join_wait_s);
  t.AddDouble("robot_edge_mbps", &c->robot_edge_mbps);
  t.AddDouble("edge_cloud_mbps", &c->edge_cloud_mbps);
  t.AddDouble("deadline_s", &c->deadline_s);
  t.AddBool("measure_full_map", &c->measure_full_map);
  t.AddBool("edge_async_step", &c->edge_async_step);
  t.AddBool("migrate_by_replay", &c->migrate_by_replay);
  t.AddBool("replay_recompute", &c->replay_recompute);
  // The broker's keys, from its one table.
  for (const auto& f : fogslam_offload::BrokerOptionFields()) {
    switch (f.type) {
      case fogslam_offload::OptionType::kDouble:
        t.AddDouble(f.key, &(c->broker.*f.dbl));
        break;
      case fogslam_offload::OptionType::kInt:
        t.AddInt(f.key, &(c->broker.*f.i32));
        break;
      case fogslam_offload::OptionType::kBool:
        t.AddBool(f.key, &(c->broker.*f.flag));
        break;
      case fogslam_offload::OptionType::kChoice:
        t.AddString(f.key, &(c->broker.*f.str));
        break;
    }
  }
  t.AddDouble("exit_after_s", &c->exit_after_s);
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
    just_policy.AddString("policy", &o.policy);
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
