#include "fogslam_offload/broker_options.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace fogslam_offload {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using O = BrokerOptions;

OptionField Num(const char* key, const char* unit, double O::*field, double min, double max,
                bool min_open, bool max_open, const char* help) {
  OptionField f{key, unit, help, OptionType::kDouble};
  f.min = min;
  f.max = max;
  f.min_open = min_open;
  f.max_open = max_open;
  f.dbl = field;
  return f;
}

OptionField Int(const char* key, const char* unit, int O::*field, double max, const char* help) {
  OptionField f{key, unit, help, OptionType::kInt};
  f.min = 0.0;
  f.max = max;
  f.i32 = field;
  return f;
}

OptionField Choice(const char* key, std::string O::*field, std::vector<std::string> choices,
                   const char* help) {
  OptionField f{key, "", help, OptionType::kChoice};
  f.choices = std::move(choices);
  f.str = field;
  return f;
}

// Positive, non-negative and bounded-duration numbers.
OptionField Positive(const char* key, const char* unit, double O::*field, const char* help) {
  return Num(key, unit, field, 0.0, kInf, true, false, help);
}
OptionField NonNegative(const char* key, const char* unit, double O::*field, const char* help) {
  return Num(key, unit, field, 0.0, kInf, false, false, help);
}
OptionField StepTerm(const char* key, double O::*field, const char* help) {
  return Num(key, "s", field, 0.0, 1e6, false, true, help);
}
std::string Bound(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.15g", v);
  return buf;
}

bool InRange(const OptionField& f, double v) {
  if (!std::isfinite(v)) return false;
  if (f.min_open ? !(v > f.min) : !(v >= f.min)) return false;
  if (std::isinf(f.max)) return true;
  return f.max_open ? v < f.max : v <= f.max;
}

}  // namespace

const std::vector<OptionField>& BrokerOptionFields() {
  static const std::vector<OptionField>* fields = new std::vector<OptionField>{
      Choice("broker_model", &O::model, {"per_step", "paper"},
             "per_step: tiers charged their measured per-step terms; paper: DESIGN.md 5 as "
             "written"),
      Positive("prior_robot_particle_s", "s", &O::prior_robot_particle_s,
               "Pr, one particle's step on the robot until measured"),
      Positive("prior_edge_particle_s", "s", &O::prior_edge_particle_s,
               "Pe, one particle's step on an edge until measured"),
      Positive("prior_cloud_particle_s", "s", &O::prior_cloud_particle_s,
               "Pc, one particle's step on a cloud until measured"),
      StepTerm("prior_robot_step_s", &O::prior_robot_step_s,
               "the robot's fixed time per step besides the transfers, until measured"),
      StepTerm("prior_edge_step_s", &O::prior_edge_step_s,
               "an edge's fixed time per step, until measured"),
      StepTerm("prior_cloud_step_s", &O::prior_cloud_step_s,
               "a cloud's fixed time per step, until measured"),
      NonNegative("robot_active_power_w", "W", &O::robot_active_power_w,
                  "the robot's power above idle per busy CPU (Er = this x measured CPU s)"),
      NonNegative("robot_idle_power_w", "W", &O::robot_idle_power_w,
                  "the robot computer's idle power, charged over each step's wall time"),
      NonNegative("radio_tx_j_per_byte", "J/byte", &O::radio_tx_j_per_byte,
                  "the robot radio's energy per byte sent"),
      NonNegative("radio_rx_j_per_byte", "J/byte", &O::radio_rx_j_per_byte,
                  "the robot radio's energy per byte received"),
      Positive("robot_energy_budget_j", "J", &O::robot_energy_budget_j,
               "Ethr, the robot's energy budget per step (1e9: none)"),
      NonNegative("robot_battery_j", "J", &O::robot_battery_j,
                  "the robot's energy over the run, paced over the steps left (0: none)"),
      NonNegative("edge_usd_per_cpu_s", "USD/CPU-s", &O::edge_usd_per_cpu_s,
                  "an edge's price per CPU-second (the default: AWS c6i.large on demand, "
                  "us-east-1, $0.085/h for 2 vCPU)"),
      NonNegative("cloud_usd_per_cpu_s", "USD/CPU-s", &O::cloud_usd_per_cpu_s,
                  "a cloud's price per CPU-second (the default: as the edge)"),
      NonNegative("robot_usd_per_j", "USD/J", &O::robot_usd_per_j,
                  "the price of the robot's energy (the default: 16 cents/kWh)"),
      NonNegative("broker_rho", "USD/s", &O::rho,
                  "rho, the value of a second of makespan per step"),
      Positive("broker_deadline_s", "s", &O::deadline_s,
               "Tres: every tier's step within this; a slower step is a deadline miss (1e6: "
               "no limit)"),
      Int("min_particles", "particles", &O::min_particles, 100000.0,
          "X_min: no split meets Tres: the largest count down to this that does (0: the "
          "count never changes; at most the run's particles)"),
      Positive("scan_bytes", "bytes", &O::scan_bytes, "one observation on the wire (paper model)"),
      Positive("update_bytes", "bytes", &O::update_bytes,
               "one location update on the wire (paper model)"),
      Positive("migration_bytes_prior", "bytes", &O::migration_bytes_prior,
               "one migration, until measured"),
      Num("broker_drift_fraction", "", &O::drift_fraction, 0.0, 1e6, true, true,
          "an estimate that moved this much since the last decision re-decides"),
  };
  return *fields;
}

const OptionField* FindBrokerOption(const std::string& key) {
  for (const OptionField& f : BrokerOptionFields())
    if (key == f.key) return &f;
  return nullptr;
}

std::string BrokerOptionRule(const OptionField& f) {
  switch (f.type) {
    case OptionType::kBool:
      return "";
    case OptionType::kChoice: {
      std::string s = "must be ";
      for (size_t i = 0; i < f.choices.size(); ++i)
        s += (i == 0 ? "" : i + 1 == f.choices.size() ? " or " : ", ") + f.choices[i];
      return s;
    }
    default:
      break;
  }
  if (std::isinf(f.max))
    return std::string("must be ") + (f.min_open ? "> " : ">= ") + Bound(f.min);
  return std::string("must be in ") + (f.min_open ? "(" : "[") + Bound(f.min) + ", " +
         Bound(f.max) + (f.max_open ? ")" : "]");
}

std::vector<std::string> BrokerOptions::Validate() const {
  std::vector<std::string> e;
  for (const OptionField& f : BrokerOptionFields()) {
    bool ok = true;
    std::string got;
    switch (f.type) {
      case OptionType::kDouble:
        ok = InRange(f, this->*f.dbl);
        got = std::to_string(this->*f.dbl);
        break;
      case OptionType::kInt:
        ok = InRange(f, static_cast<double>(this->*f.i32));
        got = std::to_string(this->*f.i32);
        break;
      case OptionType::kChoice: {
        ok = false;
        for (const auto& c : f.choices) ok = ok || c == this->*f.str;
        got = "'" + this->*f.str + "'";
        break;
      }
      case OptionType::kBool:
        break;
    }
    if (!ok) e.push_back(std::string(f.key) + ": " + BrokerOptionRule(f) + ", got " + got);
  }
  return e;
}

std::string SetBrokerOption(const OptionField& f, const std::string& v, BrokerOptions* o) {
  switch (f.type) {
    case OptionType::kDouble: {
      try {
        size_t used = 0;
        const double d = std::stod(v, &used);
        if (used != v.size() || !std::isfinite(d)) return "not a number: '" + v + "'";
        o->*f.dbl = d;
      } catch (...) {
        return "not a number: '" + v + "'";
      }
      return "";
    }
    case OptionType::kInt: {
      try {
        size_t used = 0;
        const long long n = std::stoll(v, &used);
        if (used != v.size() || n < -2147483647LL || n > 2147483647LL)
          return "not an integer: '" + v + "'";
        o->*f.i32 = static_cast<int>(n);
      } catch (...) {
        return "not an integer: '" + v + "'";
      }
      return "";
    }
    case OptionType::kBool:
      if (v == "true" || v == "1") {
        o->*f.flag = true;
      } else if (v == "false" || v == "0") {
        o->*f.flag = false;
      } else {
        return "must be true or false, got '" + v + "'";
      }
      return "";
    case OptionType::kChoice:
      o->*f.str = v;  // Validate() names the choices
      return "";
  }
  return "";
}

std::string BrokerOptionText(const OptionField& f, const BrokerOptions& o) {
  switch (f.type) {
    case OptionType::kDouble: {
      std::ostringstream s;
      s.precision(17);
      s << o.*f.dbl;
      return s.str();
    }
    case OptionType::kInt:
      return std::to_string(o.*f.i32);
    case OptionType::kBool:
      return o.*f.flag ? "true" : "false";
    case OptionType::kChoice:
      return o.*f.str;
  }
  return "";
}

std::string BrokerOptionsReference() {
  const BrokerOptions defaults;
  std::string out = "| key | unit | default | rule | meaning |\n|---|---|---|---|---|\n";
  for (const OptionField& f : BrokerOptionFields()) {
    std::string def = BrokerOptionText(f, defaults);
    if (f.type == OptionType::kDouble) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%g", defaults.*f.dbl);
      def = buf;
    }
    out += std::string("| `") + f.key + "` | " + f.unit + " | " + def + " | " +
           BrokerOptionRule(f) + " | " + f.help + " |\n";
  }
  return out;
}

}  // namespace fogslam_offload
