#ifndef FOGSLAM_OFFLOAD_BROKER_OPTIONS_H_
#define FOGSLAM_OFFLOAD_BROKER_OPTIONS_H_

#include <cstdint>
#include <string>
#include <vector>

namespace fogslam_offload {

// The broker's options (docs/offload.md): the model's configured inputs (priors, energy,
// costs, the deadline) and the rules around the solver. Units are in the names. Every
// field has one row in BrokerOptionFields(), which drives the tier config file, the ROS
// parameters, the text dump, Validate() and the configuration reference.
struct BrokerOptions {
  // per_step: each tier used is charged its scan transfer, result return and step
  // overhead once per step, measured online; paper: DESIGN.md 5 as written.
  std::string model = "per_step";
  double prior_robot_particle_s = 0.004;  // Pr until measured
  double prior_edge_particle_s = 0.002;   // Pe until measured
  double prior_cloud_particle_s = 0.001;  // Pc until measured
  double prior_robot_step_s = 0.002;      // a tier's step overhead until measured
  double prior_edge_step_s = 0.0005;
  double prior_cloud_step_s = 0.0005;
  // The robot's energy (docs/offload.md "Energy"): measured CPU seconds x active power +
  // bytes sent x tx + bytes received x rx + idle power x the step's wall time. Defaults:
  // a laptop-class computer (IBM ThinkPad R40, 8 W idle to 30 W under a CPU-bound load;
  // Mahesri & Vardhan, PACS 2004) and an 802.11 NIC (1.9 uJ/byte sent, 0.42 uJ/byte
  // received; Feeney & Nilsson, INFOCOM 2001).
  double robot_active_power_w = 22.0;  // above idle while a CPU is busy
  double robot_idle_power_w = 8.0;     // the whole computer, idle
  double radio_tx_j_per_byte = 1.9e-6;
  double radio_rx_j_per_byte = 0.42e-6;
  double robot_energy_budget_j = 1e9;  // Ethr, per step (1e9: no limit)
  double robot_battery_j = 0.0;        // over the run, paced per step when the run's
                                       // length is known (0: none)
  // The objective in US dollars per step (docs/offload.md "Price"): each tier's particles
  // at its price per CPU-second times their measured CPU seconds, the robot's energy at
  // its price per J, and rho per second of makespan. Defaults: AWS EC2 on-demand Linux,
  // us-east-1, c6i.large, $0.085/h for 2 vCPU; the US average residential electricity
  // price of 2023 (EIA, 16.0 cents/kWh).
  double edge_usd_per_cpu_s = 0.085 / 2.0 / 3600.0;
  double cloud_usd_per_cpu_s = 0.085 / 2.0 / 3600.0;
  double robot_usd_per_j = 0.16 / 3.6e6;
  double rho = 0.01;        // USD per s of makespan ($36/h)
  double deadline_s = 1e6;  // Tres on every tier (1e6: no limit)
  // X_min: when no split of the run's particles meets the deadline, the largest count
  // down to this one that does (0: the count never changes; docs/offload.md "Degradation").
  int min_particles = 0;
  double scan_bytes = 3000.0;   // one observation on the wire (paper model)
  double update_bytes = 300.0;  // one location update (paper model)
  double migration_bytes_prior = 20000.0;
  double drift_fraction = 0.2;  // an estimate moved this much: re-decide

  // One message per bad field, "key: rule, got value", in table order; empty when valid.
  std::vector<std::string> Validate() const;
};

enum class OptionType { kDouble, kInt, kBool, kChoice };

// One key of BrokerOptions. Numbers must lie in [min, max] (an end is excluded when its
// *_open flag is set; max = inf: no upper end).
struct OptionField {
  const char* key;   // as written in a tier config file and a ROS parameter
  const char* unit;  // "s", "J", "W", "" (dimensionless), ...
  const char* help;  // one line for the reference
  OptionType type;
  double min = 0.0, max = 0.0;
  bool min_open = false, max_open = false;
  std::vector<std::string> choices;  // kChoice
  double BrokerOptions::*dbl = nullptr;
  int BrokerOptions::*i32 = nullptr;
  bool BrokerOptions::*flag = nullptr;
  std::string BrokerOptions::*str = nullptr;
};

// Every key, in the order Validate() and the dumps use.
const std::vector<OptionField>& BrokerOptionFields();
// The field named `key`, or null.
const OptionField* FindBrokerOption(const std::string& key);

// Sets `field` of `options` from its text form (a number, an integer, true/false/1/0 or
// one of the choices); returns "" or what is wrong ("not a number: 'x'"). Range rules
// are Validate()'s.
std::string SetBrokerOption(const OptionField& field, const std::string& text,
                            BrokerOptions* options);
// The text form SetBrokerOption reads back to the same value.
std::string BrokerOptionText(const OptionField& field, const BrokerOptions& options);
// The rule a value must meet, e.g. "must be in [0, 1)" ("" for a bool).
std::string BrokerOptionRule(const OptionField& field);

// The configuration reference: a Markdown table of every key, its unit, default, rule
// and meaning (docs/configuration.md holds its output).
std::string BrokerOptionsReference();

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_BROKER_OPTIONS_H_
