#include "fogslam_ros/tier_node.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace fogslam_ros {
namespace {

bool HasMember(const XmlRpc::XmlRpcValue& tree, const std::string& key) {
  return tree.valid() && tree.getType() == XmlRpc::XmlRpcValue::TypeStruct &&
         const_cast<XmlRpc::XmlRpcValue&>(tree).hasMember(key);
}

void MakeDirs(const std::string& path) {
  std::string prefix;
  for (size_t i = 0; i <= path.size(); ++i) {
    if (i == path.size() || (path[i] == '/' && i > 0)) {
      prefix = path.substr(0, i);
      if (::mkdir(prefix.c_str(), 0755) != 0 && errno != EEXIST)
        throw std::runtime_error(prefix + ": cannot create directory: " + std::strerror(errno));
    }
  }
}

}  // namespace

TierNode::TierNode(ros::NodeHandle nh, ros::NodeHandle private_nh, const std::string& role)
    : role_(role), name_(private_nh.getNamespace()) {
  if (role != "robot" && role != "edge" && role != "cloud")
    throw std::invalid_argument("tier node role must be robot, edge or cloud, got '" + role + "'");
  std::string where, filter_where, tier_where;
  const XmlRpc::XmlRpcValue top = GetParamTree(private_nh, "", &where);
  options_ = NodeOptionsFromParams(top, where);
  const XmlRpc::XmlRpcValue tier_tree = GetParamTree(private_nh, "tier", &tier_where);
  fogslam_tiers::TierConfig defaults;
  defaults.role = role;
  defaults.worker_id = role == "robot" ? "robot" : role == "edge" ? "edge" : "cloud-1";
  if (role == "edge") defaults.out_dir = "fogslam_out";  // relative: $ROS_HOME under roslaunch
  config_ = TierConfigFromParams(tier_tree, tier_where, defaults);
  if (config_.role != role) {
    throw ParamError(
        {tier_where + "/role: this is the " + role + " tier node, got '" + config_.role + "'"});
  }
  if (role == "edge" && HasMember(tier_tree, "policy")) {
    throw ParamError({tier_where + "/policy: the edge node's policy is " + where +
                      "/policy (a plugin lookup name, e.g. fogslam_offload/Ilp)"});
  }
  // The filter: ~filter parameters or an .ini named by ~tier/filter_config, not both.
  const XmlRpc::XmlRpcValue filter_tree = GetParamTree(private_nh, "filter", &filter_where);
  fogslam_rbpf::FilterOptions filter;
  if (filter_tree.valid()) {
    if (!config_.filter_config.empty()) {
      throw ParamError({filter_where + ": set either " + filter_where + "/* or " + tier_where +
                        "/filter_config, not both"});
    }
    filter = FilterOptionsFromParams(filter_tree, filter_where);
  } else if (!config_.filter_config.empty()) {
    try {
      filter = fogslam_rbpf::LoadOptions(config_.filter_config);
    } catch (const std::exception& e) {
      throw ParamError({tier_where + "/filter_config: " + e.what()});
    }
  }

  fogslam_offload::SolveOptions solve;
  if (role == "edge") {
    std::string policy_where;
    solve = SolveOptionsFromParams(GetParamTree(private_nh, options_.policy, &policy_where),
                                   policy_where);
    policy_loader_ = std::make_unique<PolicyLoader>();
    try {
      policy_ = policy_loader_->Load(options_.policy, solve);
    } catch (const std::invalid_argument& e) {
      throw ParamError({where + "/policy: " + e.what()});
    }
    config_.policy = policy_->Name();
    if (!config_.out_dir.empty()) MakeDirs(config_.out_dir);
  }

  ROS_INFO_STREAM(name_ << ": " << role << " tier, effective options:\n"
                        << DumpNodeOptions(options_) << "tier:\n"
                        << DumpTierConfig(config_) << "filter:\n"
                        << DumpFilterOptions(filter)
                        << (role == "edge" ? options_.policy + ":\n" + DumpSolveOptions(solve)
                                           : std::string()));

  fogslam_tiers::TierOptions to;
  to.filter = filter;
  to.policy = policy_;
  if (role != "cloud") {
    output_ = std::make_unique<SlamOutput>(nh, private_nh, options_);
    to.map_period_s = options_.map_publish_period_s;
    to.callbacks.on_estimate = [this](const fogslam_tiers::TierEstimate& e) { OnEstimate(e); };
    to.callbacks.on_map = [this](const mrpt::maps::COccupancyGridMap2D& m,
                                 const fogslam_tiers::TierEstimate& e,
                                 bool final) { OnMap(m, e, final); };
  }
  to.callbacks.on_finished = [this](int code) { OnFinished(code); };
  if (role == "robot" && config_.log.empty()) {
    source_ = std::make_shared<fogslam_tiers::PushScanSource>(
        static_cast<size_t>(options_.max_queued_scans));
    to.source = source_;
  }
  tier_ = fogslam_tiers::CreateTier(config_, std::move(to));
  tier_->Start();
  if (source_) {
    input_ = std::make_unique<ScanInput>(nh, options_,
                                         [this](const fogslam_io::LaserScan& s) { OnScan(s); });
    idle_timer_ = nh.createWallTimer(ros::WallDuration(0.1), &TierNode::OnIdleTimer, this);
  }
  ROS_INFO("%s: %s tier started (worker %s, LCM %s)%s", name_.c_str(), role.c_str(),
           config_.worker_id.c_str(), config_.url.c_str(),
           role != "robot"       ? ""
           : config_.log.empty() ? ", scans from the scan topic"
                                 : (", scans from " + config_.log).c_str());
}

TierNode::~TierNode() {
  idle_timer_.stop();
  input_.reset();  // no more pushes
  if (tier_) tier_->Stop();
  tier_.reset();
  output_.reset();
  policy_.reset();
  policy_loader_.reset();
}

void TierNode::OnScan(const fogslam_io::LaserScan& scan) {
  if (closed_.load()) return;
  last_scan_wall_s_.store(ros::WallTime::now().toSec());
  source_->Push(scan);
  const int64_t dropped = source_->dropped();
  if (dropped > reported_drops_.load()) {
    reported_drops_.store(dropped);
    ROS_WARN_THROTTLE(5.0, "%s: %lld scans dropped: the tier is slower than the sensor (%d queued)",
                      name_.c_str(), static_cast<long long>(dropped), options_.max_queued_scans);
  }
}

void TierNode::OnIdleTimer(const ros::WallTimerEvent&) {
  const ros::WallTime now = ros::WallTime::now();
  if (now > next_status_) {
    next_status_ = now + ros::WallDuration(5.0);
    const int64_t received = input_->scans_delivered(), dropped = input_->scans_dropped();
    if (received != status_received_ || dropped != status_dropped_) {
      status_received_ = received;
      status_dropped_ = dropped;
      ROS_INFO(
          "%s: %lld scans received from scan (%lld dropped: no odometry or bad; %lld never "
          "arrived, by header.seq; %lld stamped back with odometry interpolated)",
          name_.c_str(), static_cast<long long>(received), static_cast<long long>(dropped),
          static_cast<long long>(input_->scans_missed()),
          static_cast<long long>(input_->scans_interpolated_back()));
    }
  }
  if (options_.end_after_idle_s <= 0.0) return;
  const double last = last_scan_wall_s_.load();
  if (closed_.load() || last == 0.0) return;
  if (ros::WallTime::now().toSec() - last < options_.end_after_idle_s) return;
  // Scans still waiting for their transforms are delivered or dropped (counted) now, not
  // left behind.
  input_->Flush();
  if (last_scan_wall_s_.load() != last) return;  // one came: the run goes on
  closed_.store(true);
  source_->Close();
  ROS_INFO("%s: no scan for %.1f s: ending the run after the %lld scans received", name_.c_str(),
           options_.end_after_idle_s, static_cast<long long>(source_->pushed()));
}

void TierNode::OnEstimate(const fogslam_tiers::TierEstimate& e) {
  PoseEstimate pe;
  pe.mean = e.pose;
  pe.covariance = e.covariance;
  output_->UpdatePose(pe, e.odom, ros::Time(e.ipc_timestamp));
  ROS_INFO("%s: step %lld t=%.3f pose (%.3f m, %.3f m, %.3f rad) neff %.1f", name_.c_str(),
           static_cast<long long>(e.step), e.ipc_timestamp, e.pose.x, e.pose.y, e.pose.theta,
           e.neff);
}

void TierNode::OnMap(const mrpt::maps::COccupancyGridMap2D& map,
                     const fogslam_tiers::TierEstimate& e, bool final) {
  output_->UpdateMap(map, ros::Time(e.ipc_timestamp), /*force=*/true);
  ROS_INFO("%s: %smap of step %lld published (%u x %u cells)", name_.c_str(), final ? "final " : "",
           static_cast<long long>(e.step), map.getSizeX(), map.getSizeY());
}

void TierNode::OnFinished(int exit_code) {
  finished_.store(true);
  if (exit_code != 0) {
    ROS_ERROR("%s: the %s tier stopped with exit code %d (see the messages above)", name_.c_str(),
              role_.c_str(), exit_code);
  } else if (role_ == "edge") {
    ROS_INFO("%s: run finished; outputs in %s", name_.c_str(), config_.out_dir.c_str());
  } else {
    ROS_INFO("%s: run finished", name_.c_str());
  }
}

int TierNodeMain(int argc, char** argv, const std::string& role) {
  ros::init(argc, argv, role + "_tier");
  ros::NodeHandle nh, pnh("~");
  std::unique_ptr<TierNode> node;
  try {
    node = std::make_unique<TierNode>(nh, pnh, role);
  } catch (const std::exception& e) {
    ROS_FATAL("%s: cannot start the %s tier: %s", pnh.getNamespace().c_str(), role.c_str(),
              e.what());
    return 1;
  }
  ros::spin();
  node.reset();
  return 0;
}

}  // namespace fogslam_ros
