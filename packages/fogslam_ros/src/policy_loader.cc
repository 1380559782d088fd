#include "fogslam_ros/policy_loader.h"

#include <algorithm>
#include <stdexcept>

namespace fogslam_ros {

PolicyLoader::PolicyLoader() {
  try {
    loader_ = std::make_unique<pluginlib::ClassLoader<PolicyPlugin>>("fogslam_ros",
                                                                     "fogslam_ros::PolicyPlugin");
  } catch (const pluginlib::PluginlibException& e) {
    throw std::runtime_error(std::string("cannot set up the broker policy plugins (is "
                                         "build/devel/setup.bash sourced?): ") +
                             e.what());
  }
}

std::vector<std::string> PolicyLoader::KnownNames() {
  std::vector<std::string> names = loader_->getDeclaredClasses();
  std::sort(names.begin(), names.end());
  return names;
}

std::shared_ptr<PolicyPlugin> PolicyLoader::Load(const std::string& name,
                                                 const fogslam_offload::SolveOptions& options) {
  if (!loader_->isClassAvailable(name)) {
    std::string known;
    for (const std::string& n : KnownNames()) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument(
        "unknown broker policy '" + name + "'; known: " +
        (known.empty() ? "(none found: is build/devel/setup.bash sourced?)" : known));
  }
  std::shared_ptr<PolicyPlugin> policy;
  try {
    policy = loader_->createSharedInstance(name);
  } catch (const pluginlib::PluginlibException& e) {
    throw std::runtime_error("cannot load broker policy '" + name + "': " + e.what());
  }
  policy->initialize(name, options);
  return policy;
}

}  // namespace fogslam_ros
