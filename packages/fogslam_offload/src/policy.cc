#include "fogslam_offload/policy.h"

#include <map>
#include <stdexcept>

namespace fogslam_offload {

namespace {

// Restricts the model to the tiers of one kind (the others become unavailable), solves
// it, and reports the objective of the full model (which is the same number: unused tiers
// hold no particles). Migration is ignored: a static split never moves particles on
// purpose.
class StaticPolicy : public PolicyInterface {
 public:
  StaticPolicy(std::string name, TierKind kind, SolveOptions options)
      : name_(std::move(name)), kind_(kind), options_(options) {}

  std::string Name() const override { return name_; }

  SolveResult Decide(const Model& model, const Migration*) const override {
    Model restricted = model;
    for (Tier& t : restricted.tiers) t.available = t.available && t.kind == kind_;
    return Solve(restricted, options_);
  }

 private:
  std::string name_;
  TierKind kind_;
  SolveOptions options_;
};

class IlpPolicy : public PolicyInterface {
 public:
  explicit IlpPolicy(SolveOptions options) : options_(options) {}
  std::string Name() const override { return "ilp"; }
  SolveResult Decide(const Model& model, const Migration* migration) const override {
    return Solve(model, options_, migration);
  }
  bool AdaptsToEstimates() const override { return true; }

 private:
  SolveOptions options_;
};

std::map<std::string, PolicyFactory>& Registry() {
  static std::map<std::string, PolicyFactory>* registry = [] {
    auto* r = new std::map<std::string, PolicyFactory>();
    (*r)["static_robot"] = [](const SolveOptions& o) {
      return std::make_unique<StaticPolicy>("static_robot", TierKind::kRobot, o);
    };
    (*r)["static_edge"] = [](const SolveOptions& o) {
      return std::make_unique<StaticPolicy>("static_edge", TierKind::kEdge, o);
    };
    (*r)["static_cloud"] = [](const SolveOptions& o) {
      return std::make_unique<StaticPolicy>("static_cloud", TierKind::kCloud, o);
    };
    (*r)["ilp"] = [](const SolveOptions& o) { return std::make_unique<IlpPolicy>(o); };
    return r;
  }();
  return *registry;
}

}  // namespace

std::unique_ptr<PolicyInterface> CreatePolicy(const std::string& name,
                                              const SolveOptions& options) {
  const std::string err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  const auto& registry = Registry();
  const auto it = registry.find(name);
  if (it == registry.end()) {
    std::string known;
    for (const auto& [n, f] : registry) known += (known.empty() ? "" : ", ") + n;
    throw std::invalid_argument("unknown offload policy '" + name + "' (known: " + known + ")");
  }
  return it->second(options);
}

std::vector<std::string> PolicyNames() {
  std::vector<std::string> names;
  for (const auto& [n, f] : Registry()) names.push_back(n);
  return names;
}

void RegisterPolicy(const std::string& name, PolicyFactory factory) {
  if (name.empty()) throw std::invalid_argument("RegisterPolicy: empty policy name");
  if (!factory) throw std::invalid_argument("RegisterPolicy: no factory for '" + name + "'");
  if (!Registry().emplace(name, std::move(factory)).second) {
    throw std::invalid_argument("RegisterPolicy: policy '" + name + "' already registered");
  }
}

}  // namespace fogslam_offload
