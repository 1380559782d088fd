#ifndef FOGSLAM_ROS_POLICY_PLUGIN_H_
#define FOGSLAM_ROS_POLICY_PLUGIN_H_

#include <memory>
#include <string>

#include "fogslam_offload/policy.h"
#include "fogslam_offload/solver.h"

namespace fogslam_ros {

// Base class of the broker policy plugins (pluginlib base class
// "fogslam_ros::PolicyPlugin", plugins listed in policy_plugins.xml and exported by
// fogslam_ros's package.xml). A plugin *is* a fogslam_offload::PolicyInterface, so the
// broker takes it as a plain policy and never sees ROS. Navigation-Layer style: pluginlib
// default-constructs the plugin, then the owner calls the non-virtual initialize(), which
// builds the core policy and then calls the virtual onInitialize().
class PolicyPlugin : public fogslam_offload::PolicyInterface {
 public:
  ~PolicyPlugin() override;

  // Makes the plugin usable: `lookup_name` is the name it was loaded by (e.g.
  // "fogslam_offload/Ilp"); `options` are the solver options, validated here. Throws
  // std::invalid_argument naming the bad option, std::logic_error when called twice.
  void initialize(const std::string& lookup_name, const fogslam_offload::SolveOptions& options);
  bool initialized() const { return policy_ != nullptr; }
  const std::string& lookup_name() const { return lookup_name_; }
  const fogslam_offload::SolveOptions& options() const { return options_; }

  // The wrapped core policy's registry name ("static_robot", ..., "ilp").
  std::string Name() const override { return CoreName(); }
  // The core policy's decision. Throws std::logic_error before initialize().
  fogslam_offload::SolveResult Decide(const fogslam_offload::Model& model,
                                      const fogslam_offload::Migration* migration) const override;
  // The core policy's (false before initialize()).
  bool AdaptsToEstimates() const override { return policy_ && policy_->AdaptsToEstimates(); }

 protected:
  PolicyPlugin() = default;
  // The fogslam_offload registry name of the policy this plugin wraps.
  virtual std::string CoreName() const = 0;
  // Called once at the end of initialize(). The default does nothing.
  virtual void onInitialize() {}

 private:
  std::string lookup_name_;
  fogslam_offload::SolveOptions options_;
  std::unique_ptr<fogslam_offload::PolicyInterface> policy_;
};

}  // namespace fogslam_ros

#endif  // FOGSLAM_ROS_POLICY_PLUGIN_H_
