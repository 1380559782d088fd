#ifndef FOGSLAM_ROS_POLICY_LOADER_H_
#define FOGSLAM_ROS_POLICY_LOADER_H_

#include <memory>
#include <pluginlib/class_loader.hpp>
#include <string>
#include <vector>

#include "fogslam_offload/solver.h"
#include "fogslam_ros/policy_plugin.h"

namespace fogslam_ros {

// Finds the broker policy plugins through pluginlib: the plugin XML through rospack
// (ROS_PACKAGE_PATH must reach fogslam_ros's package.xml) and the plugin library in
// <prefix>/lib of a CMAKE_PREFIX_PATH entry (build/devel/lib in a devel space), which is
// what `source build/devel/setup.bash` sets. Keep the loader alive while any policy it
// made is in use (it owns the loaded library).
class PolicyLoader {
 public:
  // Throws std::runtime_error when pluginlib cannot find fogslam_ros.
  PolicyLoader();
  PolicyLoader(const PolicyLoader&) = delete;
  PolicyLoader& operator=(const PolicyLoader&) = delete;

  // The lookup names of every declared policy plugin, sorted
  // ("fogslam_offload/Ilp", "fogslam_offload/StaticCloud", ...).
  std::vector<std::string> KnownNames();

  // Loads the plugin called `name` and initializes it with `options`. Throws
  // std::invalid_argument for an unknown name, listing the known ones, or for bad options;
  // std::runtime_error when the plugin library cannot be loaded.
  std::shared_ptr<PolicyPlugin> Load(const std::string& name,
                                     const fogslam_offload::SolveOptions& options = {});

 private:
  std::unique_ptr<pluginlib::ClassLoader<PolicyPlugin>> loader_;
};

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_POLICY_LOADER_H_
