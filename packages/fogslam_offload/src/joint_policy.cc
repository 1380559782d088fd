#include "fogslam_offload/joint_policy.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <utility>

namespace fogslam_offload {
namespace {

// The shared tiers of the robots' models by name: the deciding robot's in its order, then
// any other robot's it lacks.
std::vector<std::string> SharedNames(const std::map<int, const Model*>& models, int first) {
  std::vector<std::string> names;
  auto add = [&](const Model& m) {
    for (size_t k = 1; k < m.tiers.size(); ++k)
      if (std::find(names.begin(), names.end(), m.tiers[k].name) == names.end())
        names.push_back(m.tiers[k].name);
  };
  add(*models.at(first));
  for (const auto& [r, m] : models)
    if (r != first) add(*m);
  return names;
}

// Index of tier `name` in model (-1: not there).
int Find(const Model& m, const std::string& name) {
  for (size_t k = 1; k < m.tiers.size(); ++k)
    if (m.tiers[k].name == name) return static_cast<int>(k);
  return -1;
}

// rho * max_k c_k(x_k - current_k) of Migration's definition (solver.h).
double MigrationS(const Model& model, const Migration& mig, const std::vector<int64_t>& x) {
  double worst = 0.0;
  for (size_t k = 0; k < x.size() && k < mig.current.size(); ++k) {
    const int64_t now = model.tiers[k].available ? mig.current[k] : 0;
    const int64_t d = x[k] - now;
    const double out = mig.migrate_out_s.empty() ? mig.migrate_s[k] : mig.migrate_out_s[k];
    worst = std::max(
        worst, d > 0 ? static_cast<double>(d) * mig.migrate_s[k] : static_cast<double>(-d) * out);
  }
  return worst;
}

class JointPolicy : public PolicyInterface {
 public:
  JointPolicy(std::shared_ptr<JointDecider> decider, int robot)
      : decider_(std::move(decider)), robot_(robot) {}
  std::string Name() const override { return "joint"; }
  SolveResult Decide(const Model& model, const Migration* migration) const override {
    return decider_->Decide(robot_, model, migration);
  }
  bool AdaptsToEstimates() const override { return true; }
  bool SharedLoadChanged() const override { return decider_->Changed(robot_); }

 private:
  std::shared_ptr<JointDecider> decider_;
  int robot_;
};

}  // namespace

JointDecider::JointDecider(SolveOptions options, JointObjective objective)
    : options_(options), objective_(objective) {
  const std::string e = options_.Validate();
  if (!e.empty()) throw std::invalid_argument("joint decider: " + e);
}

JointSolveResult JointDecider::SolveLocked(int robot) {
  std::map<int, const Model*> models;
  for (const auto& [r, e] : robots_) models[r] = &e.model;
  const std::vector<std::string> names = SharedNames(models, robot);
  JointModel jm;
  jm.rho = robots_.at(robot).model.rho;
  jm.objective = objective_;
  for (const std::string& name : names) {
    Tier t;
    t.name = name;
    t.kind = TierKind::kEdge;
    bool everywhere = true;
    for (const auto& [r, m] : models) {
      const int k = Find(*m, name);
      if (k < 0 || !m->tiers[k].available) {
        everywhere = false;
        continue;
      }
      t.kind = m->tiers[k].kind;
      t.time_s = std::max(t.time_s, m->tiers[k].time_s);
      t.fixed_s = std::max(t.fixed_s, m->tiers[k].fixed_s);
    }
    t.available = everywhere;
    jm.shared.push_back(t);
  }
  for (const auto& [r, m] : models) {
    JointRobot rb;
    rb.name = "robot-" + std::to_string(r);
    rb.particles = m->particles;
    rb.min_particles = m->min_particles;
    rb.deadline_s = m->deadline_s;
    rb.own = m->tiers[0];
    rb.own.serial_s = 0.0;
    for (const std::string& name : names) {
      const int k = Find(*m, name);
      rb.shared_cost.push_back(k < 0 ? 0.0 : m->tiers[k].cost);
    }
    jm.robots.push_back(rb);
  }
  const JointSolveResult j = SolveJoint(jm, options_);
  ++solves_;
  // Infeasible: the deciding robot gets no split (its broker's rules take over); the
  // others keep the shares they have.
  if (j.status == SolveStatus::kInfeasible) {
    robots_.at(robot).share.clear();
    return j;
  }
  size_t row = 0;
  for (auto& [r, e] : robots_) {
    e.share.assign(e.model.tiers.size(), 0);
    e.share[0] = j.x[row][0];
    for (size_t s = 0; s < names.size(); ++s) {
      const int k = Find(e.model, names[s]);
      if (k >= 0) e.share[k] = j.x[row][1 + s];
    }
    ++row;
  }
  return j;
}

SolveResult JointDecider::Decide(int robot, const Model& model, const Migration* migration) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string e = model.Validate();
  if (!e.empty())
    throw std::invalid_argument("joint decider: robot " + std::to_string(robot) + ": " + e);
  if (model.tiers.empty()) throw std::invalid_argument("joint decider: a model without tiers");
  std::lock_guard<std::mutex> lock(mutex_);
  Entry& entry = robots_[robot];
  entry.model = model;
  for (Tier& t : entry.model.tiers) t.serial_s = 0.0;
  const JointSolveResult j = SolveLocked(robot);
  SolveResult r;
  r.nodes = j.nodes;
  if (j.status != SolveStatus::kInfeasible) {
    r.status = j.status;
    r.x = entry.share;
    for (int64_t v : r.x) r.particles += v;
    r.degraded = r.particles < model.particles;
    r.cost = SplitCost(model, r.x);
    r.makespan_s = SplitMakespan(model, r.x);
    r.migration_s = migration != nullptr ? MigrationS(model, *migration, r.x) : 0.0;
    r.objective = r.cost + model.rho * (r.makespan_s + r.migration_s);
  }
  entry.given = r.x;
  r.solve_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

void JointDecider::Leave(int robot) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (robots_.erase(robot) == 0 || robots_.empty()) return;
  SolveLocked(robots_.begin()->first);
}

bool JointDecider::Changed(int robot) const {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = robots_.find(robot);
  return it != robots_.end() && !it->second.given.empty() && it->second.share != it->second.given;
}

std::vector<int> JointDecider::Robots() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<int> out;
  for (const auto& [r, e] : robots_) out.push_back(r);
  return out;
}

int64_t JointDecider::solves() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return solves_;
}

std::unique_ptr<PolicyInterface> CreateJointPolicy(std::shared_ptr<JointDecider> decider,
                                                   int robot) {
  if (!decider) throw std::invalid_argument("CreateJointPolicy: no decider");
  return std::make_unique<JointPolicy>(std::move(decider), robot);
}

}  // namespace fogslam_offload
