#include "fogslam_ros/policy_plugin.h"

#include <stdexcept>

namespace fogslam_ros {

PolicyPlugin::~PolicyPlugin() = default;

void PolicyPlugin::initialize(const std::string& lookup_name,
                              const fogslam_offload::SolveOptions& options) {
  if (policy_ != nullptr) {
    throw std::logic_error("policy plugin '" + lookup_name_ + "' initialized twice");
  }
  if (const std::string e = options.Validate(); !e.empty()) {
    throw std::invalid_argument("policy '" + lookup_name + "': " + e);
  }
  policy_ = fogslam_offload::CreatePolicy(CoreName(), options);
  lookup_name_ = lookup_name;
  options_ = options;
  onInitialize();
}

fogslam_offload::SolveResult PolicyPlugin::Decide(
    const fogslam_offload::Model& model, const fogslam_offload::Migration* migration) const {
  if (policy_ == nullptr) {
    throw std::logic_error("policy plugin '" + CoreName() + "' used before initialize()");
  }
  return policy_->Decide(model, migration);
}

}  // namespace fogslam_ros
