// The tiers as nodelets (nodelet_plugins.xml). onInit() builds the TierNode, which loads
// and validates the parameters, builds the core and wires topics and LCM; nothing else.
#include <nodelet/nodelet.h>

#include <memory>
#include <pluginlib/class_list_macros.hpp>
#include <stdexcept>
#include <string>

#include "fogslam_ros/tier_node.h"

namespace fogslam_ros {

class TierNodelet : public nodelet::Nodelet {
 public:
  ~TierNodelet() override { node_.reset(); }

 protected:
  explicit TierNodelet(std::string role) : role_(std::move(role)) {}

 private:
  void onInit() override {
    try {
      node_ = std::make_unique<TierNode>(getNodeHandle(), getPrivateNodeHandle(), role_);
    } catch (const std::exception& e) {
      NODELET_FATAL("cannot start the %s tier: %s", role_.c_str(), e.what());
      // The manager reports the failed load and unloads the nodelet.
      throw;
    }
  }

  std::string role_;
  std::unique_ptr<TierNode> node_;
};

class RobotTierNodelet : public TierNodelet {
 public:
  RobotTierNodelet() : TierNodelet("robot") {}
};
class EdgeTierNodelet : public TierNodelet {
 public:
  EdgeTierNodelet() : TierNodelet("edge") {}
};
class CloudTierNodelet : public TierNodelet {
 public:
  CloudTierNodelet() : TierNodelet("cloud") {}
};

}  // namespace fogslam_ros

PLUGINLIB_EXPORT_CLASS(fogslam_ros::RobotTierNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(fogslam_ros::EdgeTierNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(fogslam_ros::CloudTierNodelet, nodelet::Nodelet)
