#include <cmath>
#include <sstream>

#include "fogslam_offload/joint_model.h"
#include "fogslam_offload/json.h"

namespace fogslam_offload {

namespace {

constexpr int64_t kMaxJointParticles = 1000000;

bool NonNegative(double v) { return std::isfinite(v) && v >= 0; }

std::string Bad(const std::string& field, double v) {
  std::ostringstream s;
  s << field << " must be finite and >= 0, got " << v;
  return s.str();
}

std::string CheckTier(const Tier& t, const std::string& p) {
  if (!NonNegative(t.time_s)) return Bad(p + "time_s", t.time_s);
  if (!NonNegative(t.fixed_s)) return Bad(p + "fixed_s", t.fixed_s);
  if (!NonNegative(t.cost)) return Bad(p + "cost", t.cost);
  if (t.serial_s != 0.0) {
    std::ostringstream s;
    s << p << "serial_s must be 0 in the joint model, got " << t.serial_s;
    return s.str();
  }
  for (const Budget& b : t.budgets) {
    if (!NonNegative(b.per_particle)) {
      return Bad(p + "budget '" + b.what + "' per_particle", b.per_particle);
    }
    if (!NonNegative(b.budget)) return Bad(p + "budget '" + b.what + "' budget", b.budget);
  }
  return "";
}

}  // namespace

const char* JointObjectiveName(JointObjective objective) {
  return objective == JointObjective::kWorstRobot ? "worst_robot" : "weighted_sum";
}

std::string JointModel::Validate() const {
  if (!NonNegative(rho)) return Bad("joint.rho", rho);
  for (size_t j = 0; j < shared.size(); ++j) {
    const std::string e = CheckTier(shared[j], "joint.shared[" + std::to_string(j) + "] (" +
                                                   shared[j].name + ").");
    if (!e.empty()) return e;
    if (!shared[j].budgets.empty()) {
      return "joint.shared[" + std::to_string(j) + "] (" + shared[j].name +
             ").budgets must be empty (budgets are the robots')";
    }
  }
  int64_t total = 0;
  for (size_t r = 0; r < robots.size(); ++r) {
    const JointRobot& rb = robots[r];
    const std::string p = "joint.robots[" + std::to_string(r) + "] (" + rb.name + ").";
    if (rb.particles < 0 || rb.particles > kMaxJointParticles) {
      return p + "particles must be in [0, " + std::to_string(kMaxJointParticles) + "], got " +
             std::to_string(rb.particles);
    }
    total += rb.particles;
    if (rb.min_particles && (*rb.min_particles < 0 || *rb.min_particles > rb.particles)) {
      return p + "min_particles must be in [0, particles], got " +
             std::to_string(*rb.min_particles);
    }
    if (!NonNegative(rb.deadline_s)) return Bad(p + "deadline_s", rb.deadline_s);
    if (!(std::isfinite(rb.weight) && rb.weight > 0)) {
      std::ostringstream s;
      s << p << "weight must be finite and > 0, got " << rb.weight;
      return s.str();
    }
    const std::string e = CheckTier(rb.own, p + "own.");
    if (!e.empty()) return e;
    if (rb.shared_cost.size() != shared.size()) {
      return p + "shared_cost must have one entry per shared tier (" +
             std::to_string(shared.size()) + "), got " + std::to_string(rb.shared_cost.size());
    }
    for (size_t j = 0; j < shared.size(); ++j) {
      if (!NonNegative(rb.shared_cost[j])) {
        return Bad(p + "shared_cost[" + std::to_string(j) + "]", rb.shared_cost[j]);
      }
    }
  }
  if (total > kMaxJointParticles) {
    return "joint: the robots' particles must add up to at most " +
           std::to_string(kMaxJointParticles) + ", got " + std::to_string(total);
  }
  return "";
}

double JointSplitCost(const JointModel& model, const JointSplit& x) {
  double c = 0.0;
  for (size_t r = 0; r < model.robots.size(); ++r) {
    const JointRobot& rb = model.robots[r];
    c += rb.own.cost * static_cast<double>(x[r][0]);
    for (size_t j = 0; j < model.shared.size(); ++j)
      c += rb.shared_cost[j] * static_cast<double>(x[r][1 + j]);
  }
  return c;
}

std::vector<double> JointMakespans(const JointModel& model, const JointSplit& x) {
  const size_t shared = model.shared.size();
  std::vector<double> finish(shared, 0.0);
  for (size_t j = 0; j < shared; ++j) {
    int64_t load = 0;
    for (size_t r = 0; r < model.robots.size(); ++r) load += x[r][1 + j];
    const Tier& t = model.shared[j];
    if (load > 0) finish[j] = t.fixed_s + static_cast<double>(load) * t.time_s;
  }
  std::vector<double> m(model.robots.size(), 0.0);
  for (size_t r = 0; r < model.robots.size(); ++r) {
    const Tier& own = model.robots[r].own;
    if (x[r][0] > 0) m[r] = own.fixed_s + static_cast<double>(x[r][0]) * own.time_s;
    for (size_t j = 0; j < shared; ++j)
      if (x[r][1 + j] > 0 && finish[j] > m[r]) m[r] = finish[j];
  }
  return m;
}

double JointTimeTerm(const JointModel& model, const std::vector<double>& makespans) {
  double t = 0.0;
  for (size_t r = 0; r < makespans.size(); ++r) {
    if (model.objective == JointObjective::kWorstRobot) {
      if (makespans[r] > t) t = makespans[r];
    } else {
      t += model.robots[r].weight * makespans[r];
    }
  }
  return t;
}

bool JointSplitFeasible(const JointModel& model, const JointSplit& x, std::string* why) {
  auto fail = [why](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (x.size() != model.robots.size()) return fail("one row per robot");
  const std::vector<double> m = JointMakespans(model, x);
  for (size_t r = 0; r < model.robots.size(); ++r) {
    const JointRobot& rb = model.robots[r];
    const std::string name = "robot " + std::to_string(r);
    if (x[r].size() != 1 + model.shared.size()) return fail(name + ": one entry per tier");
    int64_t n = 0;
    for (int64_t v : x[r]) {
      if (v < 0) return fail(name + ": negative count");
      n += v;
    }
    const int64_t lo = rb.min_particles ? *rb.min_particles : rb.particles;
    if (n < lo || n > rb.particles) return fail(name + ": count out of range");
    if (x[r][0] > 0 && !rb.own.available) return fail(name + ": own tier unavailable");
    for (const Budget& b : rb.own.budgets) {
      if (static_cast<double>(x[r][0]) * b.per_particle > b.budget) {
        return fail(name + ": budget " + b.what);
      }
    }
    for (size_t j = 0; j < model.shared.size(); ++j) {
      if (x[r][1 + j] > 0 && !model.shared[j].available) {
        return fail(name + ": shared tier " + std::to_string(j) + " unavailable");
      }
    }
    if (m[r] > rb.deadline_s) return fail(name + ": deadline");
  }
  return true;
}

Model RobotAloneModel(const JointModel& model, int r) {
  const JointRobot& rb = model.robots[static_cast<size_t>(r)];
  Model m;
  m.particles = rb.particles;
  m.min_particles = rb.min_particles;
  m.rho = model.rho;
  m.deadline_s = rb.deadline_s;
  m.tiers.push_back(rb.own);
  for (size_t j = 0; j < model.shared.size(); ++j) {
    Tier t = model.shared[j];
    t.cost = rb.shared_cost[j];
    m.tiers.push_back(t);
  }
  return m;
}

std::string JointSolveResultToJson(const JointSolveResult& result) {
  std::ostringstream s;
  const bool feasible = result.status != SolveStatus::kInfeasible;
  s << "{\"status\": \"" << SolveStatusName(result.status) << "\", \"x\": ";
  if (feasible) {
    s << "[";
    for (size_t r = 0; r < result.x.size(); ++r) {
      s << (r ? ", " : "") << "[";
      for (size_t k = 0; k < result.x[r].size(); ++k) s << (k ? ", " : "") << result.x[r][k];
      s << "]";
    }
    s << "]";
  } else {
    s << "null";
  }
  s << ", \"particles\": [";
  for (size_t r = 0; r < result.particles.size(); ++r)
    s << (r ? ", " : "") << result.particles[r];
  s << "], \"objective\": " << (feasible ? JsonNumber(result.objective) : "null")
    << ", \"worst_makespan_s\": " << (feasible ? JsonNumber(result.worst_makespan_s) : "null")
    << ", \"nodes\": " << result.nodes << ", \"solve_us\": " << JsonNumber(result.solve_us)
    << "}";
  return s.str();
}

}  // namespace fogslam_offload
