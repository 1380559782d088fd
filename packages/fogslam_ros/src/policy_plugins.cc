// The built-in broker policies as pluginlib plugins: each wraps the fogslam_offload
// policy of the same meaning (see fogslam_offload/policy.h).
#include <pluginlib/class_list_macros.hpp>

#include "fogslam_ros/policy_plugin.h"

namespace fogslam_ros {

class StaticRobotPolicy : public PolicyPlugin {
 protected:
  std::string CoreName() const override { return "static_robot"; }
};

class StaticEdgePolicy : public PolicyPlugin {
 protected:
  std::string CoreName() const override { return "static_edge"; }
};

class StaticCloudPolicy : public PolicyPlugin {
 protected:
  std::string CoreName() const override { return "static_cloud"; }
};

class IlpPolicy : public PolicyPlugin {
 protected:
  std::string CoreName() const override { return "ilp"; }
};

}  // namespace fogslam_ros

PLUGINLIB_EXPORT_CLASS(fogslam_ros::StaticRobotPolicy, fogslam_ros::PolicyPlugin)
PLUGINLIB_EXPORT_CLASS(fogslam_ros::StaticEdgePolicy, fogslam_ros::PolicyPlugin)
PLUGINLIB_EXPORT_CLASS(fogslam_ros::StaticCloudPolicy, fogslam_ros::PolicyPlugin)
PLUGINLIB_EXPORT_CLASS(fogslam_ros::IlpPolicy, fogslam_ros::PolicyPlugin)
