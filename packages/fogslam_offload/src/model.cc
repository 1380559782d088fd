#include "fogslam_offload/model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "fogslam_offload/json.h"

namespace fogslam_offload {

namespace {

// Particle counts above this are rejected: it keeps every double(n) * time exact in its
// integer part and far from int64 overflow.
constexpr int64_t kMaxParticles = 1000000000;

std::string Num(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

// "" when v is finite and >= 0, else a message naming `key`.
std::string CheckNonNegative(const std::string& key, double v) {
  if (!std::isfinite(v)) return key + " must be finite, got " + Num(v);
  if (v < 0) return key + " must be >= 0, got " + Num(v);
  return "";
}

double ReadNumber(const std::map<std::string, JsonValue>& obj, const char* key) {
  const JsonValue& v = obj.at(key);
  if (!v.IsNumber()) {
    throw std::invalid_argument(std::string("key \"") + key + "\": expected a number, got " +
                                JsonValue::TypeName(v.type()));
  }
  const std::string err = CheckNonNegative(std::string("key \"") + key + "\"", v.number());
  if (!err.empty()) throw std::invalid_argument(err + " (written " + v.number_text() + ")");
  return v.number();
}

int64_t ReadCount(const JsonValue& v, const char* key) {
  if (!v.IsNumber()) {
    throw std::invalid_argument(std::string("key \"") + key + "\": expected an integer, got " +
                                JsonValue::TypeName(v.type()));
  }
  const double d = v.number();
  const std::string name = std::string("key \"") + key + "\"";
  if (!std::isfinite(d))
    throw std::invalid_argument(name + " must be finite, got " + v.number_text());
  if (d < 0) throw std::invalid_argument(name + " must be >= 0, got " + v.number_text());
  if (d != std::floor(d))
    throw std::invalid_argument(name + " must be an integer, got " + v.number_text());
  if (d > static_cast<double>(kMaxParticles)) {
    throw std::invalid_argument(name + " must be <= " + std::to_string(kMaxParticles) + ", got " +
                                v.number_text());
  }
  return static_cast<int64_t>(d);
}

}  // namespace

const char* const kPaperInputKeys[20] = {
    "X",  "X_min", "rho",   "Pr",   "Pe", "Pc", "Ore",   "Oec",  "Ler",  "Lce",
    "Er", "Eo",    "omega", "Ethr", "Ce", "Cc", "alpha", "beta", "Tres", "cloud_available"};

const char* const kPaperOptionalKeys[6] = {"Fr", "Fe", "Fc", "Hr", "He", "Hc"};

PaperInputs ParsePaperInputs(const std::string& json_text) {
  const JsonValue doc = ParseJson(json_text);
  if (!doc.IsObject()) {
    throw std::invalid_argument(std::string("instance must be a JSON object, got ") +
                                JsonValue::TypeName(doc.type()));
  }
  const auto& obj = doc.object();
  for (const auto& [key, value] : obj) {
    bool known = false;
    for (const char* k : kPaperInputKeys) known = known || key == k;
    for (const char* k : kPaperOptionalKeys) known = known || key == k;
    if (!known) throw std::invalid_argument("unknown key \"" + key + "\"");
  }
  for (const char* k : kPaperInputKeys) {
    if (obj.count(k) == 0) throw std::invalid_argument(std::string("missing key \"") + k + "\"");
  }
  PaperInputs in;
  in.particles = ReadCount(obj.at("X"), "X");
  const JsonValue& x_min = obj.at("X_min");
  if (!x_min.IsNull()) {
    in.min_particles = ReadCount(x_min, "X_min");
    if (*in.min_particles > in.particles) {
      throw std::invalid_argument("key \"X_min\" (" + std::to_string(*in.min_particles) +
                                  ") must be <= X (" + std::to_string(in.particles) + ")");
    }
  }
  in.rho = ReadNumber(obj, "rho");
  in.robot_process_s = ReadNumber(obj, "Pr");
  in.edge_process_s = ReadNumber(obj, "Pe");
  in.cloud_process_s = ReadNumber(obj, "Pc");
  in.robot_to_edge_s = ReadNumber(obj, "Ore");
  in.edge_to_cloud_s = ReadNumber(obj, "Oec");
  in.edge_to_robot_s = ReadNumber(obj, "Ler");
  in.cloud_to_edge_s = ReadNumber(obj, "Lce");
  in.robot_energy_j = ReadNumber(obj, "Er");
  in.comm_energy_j = ReadNumber(obj, "Eo");
  in.energy_factor = ReadNumber(obj, "omega");
  in.energy_budget_j = ReadNumber(obj, "Ethr");
  in.edge_cost = ReadNumber(obj, "Ce");
  in.cloud_cost = ReadNumber(obj, "Cc");
  in.edge_cost_weight = ReadNumber(obj, "alpha");
  in.cloud_cost_weight = ReadNumber(obj, "beta");
  in.deadline_s = ReadNumber(obj, "Tres");
  const JsonValue& cloud = obj.at("cloud_available");
  if (!cloud.IsBool()) {
    throw std::invalid_argument(
        std::string("key \"cloud_available\": expected true or false, got ") +
        JsonValue::TypeName(cloud.type()));
  }
  in.cloud_available = cloud.bool_value();
  if (obj.count("Fr")) in.robot_step_s = ReadNumber(obj, "Fr");
  if (obj.count("Fe")) in.edge_step_s = ReadNumber(obj, "Fe");
  if (obj.count("Fc")) in.cloud_step_s = ReadNumber(obj, "Fc");
  if (obj.count("Hr")) in.robot_serial_s = ReadNumber(obj, "Hr");
  if (obj.count("He")) in.edge_serial_s = ReadNumber(obj, "He");
  if (obj.count("Hc")) in.cloud_serial_s = ReadNumber(obj, "Hc");
  return in;
}

std::string PaperInputsToJson(const PaperInputs& in) {
  std::ostringstream s;
  s << "{\"X\": " << in.particles
    << ", \"X_min\": " << (in.min_particles ? std::to_string(*in.min_particles) : "null")
    << ", \"rho\": " << JsonNumber(in.rho) << ", \"Pr\": " << JsonNumber(in.robot_process_s)
    << ", \"Pe\": " << JsonNumber(in.edge_process_s)
    << ", \"Pc\": " << JsonNumber(in.cloud_process_s)
    << ", \"Ore\": " << JsonNumber(in.robot_to_edge_s)
    << ", \"Oec\": " << JsonNumber(in.edge_to_cloud_s)
    << ", \"Ler\": " << JsonNumber(in.edge_to_robot_s)
    << ", \"Lce\": " << JsonNumber(in.cloud_to_edge_s)
    << ", \"Er\": " << JsonNumber(in.robot_energy_j) << ", \"Eo\": " << JsonNumber(in.comm_energy_j)
    << ", \"omega\": " << JsonNumber(in.energy_factor)
    << ", \"Ethr\": " << JsonNumber(in.energy_budget_j) << ", \"Ce\": " << JsonNumber(in.edge_cost)
    << ", \"Cc\": " << JsonNumber(in.cloud_cost)
    << ", \"alpha\": " << JsonNumber(in.edge_cost_weight)
    << ", \"beta\": " << JsonNumber(in.cloud_cost_weight)
    << ", \"Tres\": " << JsonNumber(in.deadline_s)
    << ", \"cloud_available\": " << (in.cloud_available ? "true" : "false");
  if (in.robot_step_s != 0.0) s << ", \"Fr\": " << JsonNumber(in.robot_step_s);
  if (in.edge_step_s != 0.0) s << ", \"Fe\": " << JsonNumber(in.edge_step_s);
  if (in.cloud_step_s != 0.0) s << ", \"Fc\": " << JsonNumber(in.cloud_step_s);
  if (in.robot_serial_s != 0.0) s << ", \"Hr\": " << JsonNumber(in.robot_serial_s);
  if (in.edge_serial_s != 0.0) s << ", \"He\": " << JsonNumber(in.edge_serial_s);
  if (in.cloud_serial_s != 0.0) s << ", \"Hc\": " << JsonNumber(in.cloud_serial_s);
  s << "}";
  return s.str();
}

const char* TierKindName(TierKind kind) {
  switch (kind) {
    case TierKind::kRobot:
      return "robot";
    case TierKind::kEdge:
      return "edge";
    case TierKind::kCloud:
      return "cloud";
  }
  return "?";
}

std::string OffloadInputs::Validate() const {
  if (particles < 0 || particles > kMaxParticles) {
    return "particles must be in [0, " + std::to_string(kMaxParticles) + "], got " +
           std::to_string(particles);
  }
  if (min_particles && (*min_particles < 0 || *min_particles > particles)) {
    return "min_particles must be in [0, particles=" + std::to_string(particles) + "], got " +
           std::to_string(*min_particles);
  }
  std::string err;
  if (!(err = CheckNonNegative("rho", rho)).empty()) return err;
  if (!(err = CheckNonNegative("deadline_s", deadline_s)).empty()) return err;
  if (!(err = CheckNonNegative("robot.process_s", robot.process_s)).empty()) return err;
  if (!(err = CheckNonNegative("robot.energy_per_particle_j", robot.energy_per_particle_j)).empty())
    return err;
  if (!(err = CheckNonNegative("robot.comm_energy_j", robot.comm_energy_j)).empty()) return err;
  if (!(err = CheckNonNegative("robot.energy_factor", robot.energy_factor)).empty()) return err;
  if (!(err = CheckNonNegative("robot.energy_budget_j", robot.energy_budget_j)).empty()) return err;
  if (!(err = CheckNonNegative("robot.energy_price", robot.energy_price)).empty()) return err;
  if (!std::isfinite(robot.energy_price * robot.energy_per_particle_j))
    return "robot.energy_price * energy_per_particle_j overflows";
  if (!(err = CheckNonNegative("robot.step_send_s", robot.step_send_s)).empty()) return err;
  if (!(err = CheckNonNegative("robot.step_return_s", robot.step_return_s)).empty()) return err;
  if (!(err = CheckNonNegative("robot.step_overhead_s", robot.step_overhead_s)).empty()) return err;
  if (!(err = CheckNonNegative("robot.step_serial_s", robot.step_serial_s)).empty()) return err;
  if (!std::isfinite(robot.step_send_s + robot.step_return_s + robot.step_overhead_s))
    return "robot.step_send_s + step_return_s + step_overhead_s overflows";
  for (size_t i = 0; i < workers.size(); ++i) {
    const WorkerInputs& w = workers[i];
    const std::string p = "workers[" + std::to_string(i) + "] (" + w.name + ").";
    if (w.kind == TierKind::kRobot) return p + "kind must be edge or cloud, got robot";
    if (!(err = CheckNonNegative(p + "process_s", w.process_s)).empty()) return err;
    if (!(err = CheckNonNegative(p + "send_s", w.send_s)).empty()) return err;
    if (!(err = CheckNonNegative(p + "return_s", w.return_s)).empty()) return err;
    if (!(err = CheckNonNegative(p + "step_send_s", w.step_send_s)).empty()) return err;
    if (!(err = CheckNonNegative(p + "step_return_s", w.step_return_s)).empty()) return err;
    if (!(err = CheckNonNegative(p + "step_overhead_s", w.step_overhead_s)).empty()) return err;
    if (!(err = CheckNonNegative(p + "step_serial_s", w.step_serial_s)).empty()) return err;
    if (!std::isfinite(w.step_send_s + w.step_return_s + w.step_overhead_s))
      return p + "step_send_s + step_return_s + step_overhead_s overflows";
    if (!(err = CheckNonNegative(p + "cost", w.cost)).empty()) return err;
    if (!(err = CheckNonNegative(p + "cost_weight", w.cost_weight)).empty()) return err;
    const double t = w.process_s + w.send_s + w.return_s;
    const double c = robot.energy_price * robot.comm_energy_j + w.cost_weight * w.cost;
    if (!std::isfinite(t)) return p + "process_s + send_s + return_s overflows";
    if (!std::isfinite(c)) return p + "comm_energy_j + cost_weight * cost overflows";
  }
  return "";
}

OffloadInputs ToOffloadInputs(const PaperInputs& in) {
  OffloadInputs out;
  out.particles = in.particles;
  out.min_particles = in.min_particles;
  out.rho = in.rho;
  out.deadline_s = in.deadline_s;
  out.robot.process_s = in.robot_process_s;
  out.robot.energy_per_particle_j = in.robot_energy_j;
  out.robot.comm_energy_j = in.comm_energy_j;
  out.robot.energy_factor = in.energy_factor;
  out.robot.energy_budget_j = in.energy_budget_j;
  out.robot.step_overhead_s = in.robot_step_s;
  out.robot.step_serial_s = in.robot_serial_s;
  WorkerInputs edge;
  edge.name = "edge";
  edge.kind = TierKind::kEdge;
  edge.process_s = in.edge_process_s;
  edge.send_s = in.robot_to_edge_s;
  edge.return_s = in.edge_to_robot_s;
  edge.cost = in.edge_cost;
  edge.cost_weight = in.edge_cost_weight;
  edge.step_overhead_s = in.edge_step_s;
  edge.step_serial_s = in.edge_serial_s;
  WorkerInputs cloud;
  cloud.name = "cloud";
  cloud.kind = TierKind::kCloud;
  cloud.process_s = in.cloud_process_s;
  cloud.send_s = in.robot_to_edge_s + in.edge_to_cloud_s;
  cloud.return_s = in.cloud_to_edge_s + in.edge_to_robot_s;
  cloud.cost = in.cloud_cost;
  cloud.cost_weight = in.cloud_cost_weight;
  cloud.available = in.cloud_available;
  cloud.step_overhead_s = in.cloud_step_s;
  cloud.step_serial_s = in.cloud_serial_s;
  out.workers = {edge, cloud};
  return out;
}

Model BuildModel(const OffloadInputs& inputs) {
  const std::string err = inputs.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  Model m;
  m.particles = inputs.particles;
  m.min_particles = inputs.min_particles;
  m.rho = inputs.rho;
  m.deadline_s = inputs.deadline_s;
  Tier robot;
  robot.name = "robot";
  robot.kind = TierKind::kRobot;
  robot.time_s = inputs.robot.process_s;
  robot.fixed_s =
      inputs.robot.step_send_s + inputs.robot.step_return_s + inputs.robot.step_overhead_s;
  robot.serial_s = inputs.robot.step_serial_s;
  const double joule = inputs.robot.energy_price;  // objective units per J (1: the paper)
  robot.cost = joule * inputs.robot.energy_per_particle_j;
  robot.available = inputs.robot.available;
  const double ethr = inputs.robot.energy_budget_j;
  robot.budgets = {{"x1*omega <= Ethr", inputs.robot.energy_factor, ethr},
                   {"x1*Er <= Ethr", inputs.robot.energy_per_particle_j, ethr},
                   {"x1*Eo <= Ethr", inputs.robot.comm_energy_j, ethr}};
  m.tiers.push_back(robot);
  for (const WorkerInputs& w : inputs.workers) {
    Tier t;
    t.name = w.name;
    t.kind = w.kind;
    // Te = Pe + Ore + Ler; Tc = Pc + (Ore + Oec) + (Lce + Ler).
    t.time_s = w.process_s + w.send_s + w.return_s;
    // F_k: what a step costs the tier once, whatever its count (the extension).
    t.fixed_s = w.step_send_s + w.step_return_s + w.step_overhead_s;
    t.serial_s = w.step_serial_s;
    // We = Eo + alpha*Ce; Wc = Eo + beta*Cc (Eo priced per J).
    t.cost = joule * inputs.robot.comm_energy_j + w.cost_weight * w.cost;
    t.available = w.available;
    m.tiers.push_back(t);
  }
  return m;
}

std::string Model::Validate() const {
  // Solve calls this on every solve: check the numbers first, build text only on failure.
  auto ok = [](double v) { return std::isfinite(v) && v >= 0; };
  if (particles < 0 || particles > kMaxParticles) {
    return "model.particles must be in [0, " + std::to_string(kMaxParticles) + "], got " +
           std::to_string(particles);
  }
  if (min_particles && (*min_particles < 0 || *min_particles > particles)) {
    return "model.min_particles must be in [0, particles], got " + std::to_string(*min_particles);
  }
  if (!ok(rho)) return CheckNonNegative("model.rho", rho);
  if (!ok(deadline_s)) return CheckNonNegative("model.deadline_s", deadline_s);
  for (size_t k = 0; k < tiers.size(); ++k) {
    const Tier& t = tiers[k];
    bool tier_ok = ok(t.time_s) && ok(t.fixed_s) && ok(t.serial_s) && ok(t.cost);
    for (const Budget& b : t.budgets) tier_ok = tier_ok && ok(b.per_particle) && ok(b.budget);
    if (tier_ok) continue;
    const std::string p = "model.tiers[" + std::to_string(k) + "] (" + t.name + ").";
    if (!ok(t.time_s)) return CheckNonNegative(p + "time_s", t.time_s);
    if (!ok(t.fixed_s)) return CheckNonNegative(p + "fixed_s", t.fixed_s);
    if (!ok(t.serial_s)) return CheckNonNegative(p + "serial_s", t.serial_s);
    if (!ok(t.cost)) return CheckNonNegative(p + "cost", t.cost);
    for (const Budget& b : t.budgets) {
      if (!ok(b.per_particle)) {
        return CheckNonNegative(p + "budget '" + b.what + "' per_particle", b.per_particle);
      }
      if (!ok(b.budget)) return CheckNonNegative(p + "budget '" + b.what + "' budget", b.budget);
    }
  }
  return "";
}

int64_t LargestCount(double per_particle, double limit, int64_t cap) {
  if (cap <= 0 || limit < 0) return 0;
  if (per_particle <= 0) return cap;
  const double q = limit / per_particle;
  if (q >= static_cast<double>(cap) + 1.0) return cap;
  int64_t n = static_cast<int64_t>(q);  // q >= 0 here
  if (n > cap) n = cap;
  // The division may be off by one ulp either way; settle it on the product itself.
  while (n < cap && static_cast<double>(n + 1) * per_particle <= limit) ++n;
  while (n > 0 && static_cast<double>(n) * per_particle > limit) --n;
  return n;
}

int64_t LargestAffineCount(double fixed, double per_particle, double limit, int64_t cap) {
  if (fixed == 0.0) return LargestCount(per_particle, limit, cap);
  if (cap <= 0 || !(fixed <= limit)) return 0;
  if (per_particle <= 0) return cap;
  const double q = (limit - fixed) / per_particle;
  if (q >= static_cast<double>(cap) + 1.0) return cap;
  int64_t n = static_cast<int64_t>(q);  // q >= 0 here
  if (n > cap) n = cap;
  while (n < cap && fixed + static_cast<double>(n + 1) * per_particle <= limit) ++n;
  while (n > 0 && fixed + static_cast<double>(n) * per_particle > limit) --n;
  return n;
}

bool HasFixedTerms(const Model& model) {
  for (const Tier& t : model.tiers)
    if (t.fixed_s != 0.0 || t.serial_s != 0.0) return true;
  return false;
}

int64_t TierCapacity(const Model& model, int k) {
  const Tier& t = model.tiers[k];
  if (!t.available) return 0;
  int64_t cap = LargestAffineCount(t.fixed_s, t.time_s, model.deadline_s, model.particles);
  for (const Budget& b : t.budgets) cap = LargestCount(b.per_particle, b.budget, cap);
  return cap;
}

double SplitCost(const Model& model, const std::vector<int64_t>& x) {
  double c = 0.0;
  for (size_t k = 0; k < model.tiers.size(); ++k)
    c += model.tiers[k].cost * static_cast<double>(x[k]);
  return c;
}

double SplitMakespan(const Model& model, const std::vector<int64_t>& x) {
  double t = 0.0, serial = 0.0;
  int used = 0;
  for (size_t k = 0; k < model.tiers.size(); ++k) {
    if (x[k] <= 0) continue;
    t = std::max(t, model.tiers[k].fixed_s + static_cast<double>(x[k]) * model.tiers[k].time_s);
    serial += model.tiers[k].serial_s;
    ++used;
  }
  // H_k is the wait for the slowest of several tiers: one tier's block is its own finish.
  return used >= 2 ? t + serial : t;
}

}  // namespace fogslam_offload
