// fogslam offload solve --instance FILE.json   one JSON result object on stdout
// fogslam offload bench [--json]               solve-time table (or JSON rows)
// fogslam offload keys                         the broker's configuration reference
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_offload/bench.h"
#include "fogslam_offload/broker_options.h"
#include "fogslam_offload/joint_bench.h"
#include "fogslam_offload/json.h"
#include "fogslam_offload/model.h"
#include "fogslam_offload/policy.h"
#include "fogslam_offload/solver.h"

namespace fogslam_cli {

namespace {

constexpr const char* kOffloadSummary =
    "solve or benchmark the offload decision model (DESIGN.md section 5, docs/offload.md)\n\n"
    "subcommands:\n"
    "  solve     solve one instance: fogslam offload solve --instance FILE.json\n"
    "  bench     time the solver for K in {3, 8}, X in {10, 120, 1000, 10000}\n"
    "  keys      print the broker's keys (unit, default, rule, meaning) as Markdown\n\n"
    "fogslam offload <subcommand> --help lists its flags.";

int RunSolve(int argc, char** argv, int first) {
  std::string instance;
  std::string policy = "ilp";
  FlagParser parser("fogslam offload solve",
                    "Solves one instance (the JSON keys of docs/offload.md) and prints one JSON "
                    "object: status, x [robot, edge, cloud], particles, objective, makespan_s, "
                    "nodes, solve_us.");
  parser.AddString("instance", &instance, "instance JSON file", true);
  parser.AddString("policy", &policy,
                   "placement policy: ilp, static_robot, static_edge or static_cloud");
  if (auto code = ParseOrExit(parser, argc, argv, first)) return *code;

  std::unique_ptr<fogslam_offload::PolicyInterface> p;
  try {
    p = fogslam_offload::CreatePolicy(policy);
  } catch (const std::invalid_argument& e) {
    std::cerr << "fogslam offload solve: error: --policy: " << e.what() << "\n";
    return 2;
  }
  std::ifstream in(instance, std::ios::binary);
  if (!in) {
    std::cerr << "fogslam offload solve: error: cannot read instance file '" << instance << "'\n";
    return 1;
  }
  std::ostringstream text;
  text << in.rdbuf();
  fogslam_offload::Model model;
  try {
    model = fogslam_offload::BuildModel(
        fogslam_offload::ToOffloadInputs(fogslam_offload::ParsePaperInputs(text.str())));
  } catch (const std::invalid_argument& e) {
    std::cerr << "fogslam offload solve: error: " << instance << ": " << e.what() << "\n";
    return 1;
  }
  const fogslam_offload::SolveResult r = p->Decide(model, nullptr);
  std::cout << fogslam_offload::SolveResultToJson(r) << "\n";
  return 0;
}

// The joint decision's bench (fogslam offload bench --robots 1,2,4,8): one row per R.
int RunJointBenchTable(const std::string& robots, int64_t tiers, bool weighted, int64_t instances,
                       int64_t repeats, int64_t seed) {
  fogslam_offload::JointBenchOptions options;
  options.robots.clear();
  std::stringstream list(robots);
  std::string item;
  while (std::getline(list, item, ',')) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || *end != '\0') {
      std::cerr << "fogslam offload bench: error: --robots must be a comma-separated list of "
                   "robot counts, got '" << robots << "'\n";
      return 2;
    }
    options.robots.push_back(static_cast<int>(v));
  }
  options.tiers = static_cast<int>(std::max<int64_t>(std::min<int64_t>(tiers, 1 << 20), -1));
  options.objective = weighted ? fogslam_offload::JointObjective::kWeightedSum
                               : fogslam_offload::JointObjective::kWorstRobot;
  options.instances = static_cast<int>(std::min<int64_t>(instances, 1 << 30));
  options.repeats = static_cast<int>(std::min<int64_t>(repeats, 1 << 30));
  options.seed = static_cast<uint64_t>(seed);
  const std::string err = options.Validate();
  if (!err.empty()) {
    std::cerr << "fogslam offload bench: error: " << err << "\n";
    return 2;
  }
  const auto rows = fogslam_offload::RunJointBench(options);
  std::cout << "machine: " << fogslam_offload::MachineDescription() << "\n";
  std::cout << "joint decision, objective " << fogslam_offload::JointObjectiveName(options.objective)
            << ", K = " << options.tiers << " tiers per robot, " << options.min_particles << "-"
            << options.max_particles << " particles per robot\n";
  std::cout << "instances per row: " << options.instances << " x " << options.repeats
            << " solves, seed " << options.seed << "\n\n";
  std::printf("%3s %3s %10s %9s %9s %7s %9s %7s %9s %9s\n", "R", "K", "median_us", "p99_us",
              "alone_us", "nodes", "max_nodes", "flows", "optimal", "degraded");
  for (const auto& r : rows) {
    std::printf("%3d %3d %10.2f %9.2f %9.2f %7lld %9lld %7lld %4d/%-4d %9d\n", r.robots, r.tiers,
                r.median_us, r.p99_us, r.alone_median_us, static_cast<long long>(r.nodes),
                static_cast<long long>(r.max_nodes), static_cast<long long>(r.flows), r.optimal,
                r.solves, r.degraded);
  }
  std::fflush(stdout);
  return 0;
}

int RunBench(int argc, char** argv, int first) {
  bool json = false;
  std::string robots;
  int64_t tiers = 3;
  bool weighted = false;
  int64_t instances = 200;
  int64_t repeats = 5;
  int64_t seed = 1;
  FlagParser parser("fogslam offload bench",
                    "Times the exact solver on random paper-like instances for K in {3, 8} and "
                    "X in {10, 120, 1000, 10000}; prints a table with the machine, or with "
                    "--json a list of {\"K\", \"X\", \"median_us\", \"p99_us\", \"nodes\"} rows.");
  parser.AddBool("json", &json, "print a JSON list instead of the table");
  parser.AddInt("instances", &instances, "random instances per (K, X) cell");
  parser.AddInt("repeats", &repeats, "timed solves per instance");
  parser.AddInt("seed", &seed, "instance generator seed");
  parser.AddString("robots", &robots,
                   "time the joint decision of several robots instead, one row per robot count "
                   "(e.g. 1,2,4,8; docs/offload.md \"Several robots\")");
  parser.AddInt("tiers", &tiers, "with --robots: tiers a robot may use (its own, the edge, clouds)");
  parser.AddBool("weighted", &weighted, "with --robots: the weighted-sum objective");
  if (auto code = ParseOrExit(parser, argc, argv, first)) return *code;
  if (!robots.empty()) {
    if (json) {
      std::cerr << "fogslam offload bench: error: --json is not available with --robots\n";
      return 2;
    }
    if (instances < 1 || repeats < 1) {
      std::cerr << "error: --instances and --repeats must be >= 1\n\n" << parser.Usage();
      return 2;
    }
    return RunJointBenchTable(robots, tiers, weighted, instances, repeats, seed);
  }

  fogslam_offload::BenchOptions options;
  options.instances = static_cast<int>(std::min<int64_t>(instances, 1 << 30));
  options.repeats = static_cast<int>(std::min<int64_t>(repeats, 1 << 30));
  options.seed = static_cast<uint64_t>(seed);
  if (instances < 1 || repeats < 1) {
    std::cerr << "error: --instances and --repeats must be >= 1\n\n" << parser.Usage();
    return 2;
  }
  const std::string machine = fogslam_offload::MachineDescription();
  const auto rows = fogslam_offload::RunBench(options);
  if (json) {
    std::cout << "[";
    for (size_t i = 0; i < rows.size(); ++i) {
      const auto& r = rows[i];
      std::cout << (i ? ",\n " : "") << "{\"K\": " << r.tiers << ", \"X\": " << r.particles
                << ", \"median_us\": " << fogslam_offload::JsonNumber(r.median_us)
                << ", \"p99_us\": " << fogslam_offload::JsonNumber(r.p99_us)
                << ", \"nodes\": " << r.nodes << "}";
    }
    std::cout << "]\n";
    return 0;
  }
  std::cout << "machine: " << machine << "\n";
  std::cout << "instances per cell: " << options.instances << " x " << options.repeats
            << " solves, seed " << options.seed << "\n\n";
  std::printf("%3s %6s %10s %9s %7s %9s %9s %10s %5s\n", "K", "X", "median_us", "p99_us", "nodes",
              "max_nodes", "optimal", "target_us", "met");
  for (const auto& r : rows) {
    const double target = r.tiers <= 3 ? 5.0 : 50.0;
    std::printf("%3d %6lld %10.2f %9.2f %7lld %9lld %4d/%-4d %10.0f %5s\n", r.tiers,
                static_cast<long long>(r.particles), r.median_us, r.p99_us,
                static_cast<long long>(r.nodes), static_cast<long long>(r.max_nodes), r.optimal,
                r.solves, target, r.median_us <= target ? "yes" : "NO");
  }
  std::fflush(stdout);
  return 0;
}

int RunKeys(int argc, char** argv, int first) {
  FlagParser parser("fogslam offload keys",
                    "Prints the broker's configuration keys (tier config file, ROS parameters, "
                    "the links file of fogslam run) as a Markdown table: key, unit, default, "
                    "rule, meaning.");
  if (auto code = ParseOrExit(parser, argc, argv, first)) return *code;
  std::cout << fogslam_offload::BrokerOptionsReference();
  return 0;
}

}  // namespace

int RunOffload(int argc, char** argv, int first) {
  if (first < argc) {
    const std::string sub = argv[first];
    if (sub == "solve") return RunSolve(argc, argv, first + 1);
    if (sub == "bench") return RunBench(argc, argv, first + 1);
    if (sub == "keys") return RunKeys(argc, argv, first + 1);
  }
  // No subcommand: --help, a flag (rejected by name) or an unknown word.
  FlagParser parser("fogslam offload <solve|bench|keys>", kOffloadSummary);
  if (first >= argc) {
    std::cerr << "error: missing subcommand\n\n" << parser.Usage();
    return 2;
  }
  if (std::string(argv[first]).rfind("-", 0) != 0) {
    std::cerr << "error: unknown offload subcommand '" << argv[first] << "'\n\n" << parser.Usage();
    return 2;
  }
  if (auto code = ParseOrExit(parser, argc, argv, first)) return *code;
  std::cerr << "error: missing subcommand\n\n" << parser.Usage();
  return 2;
}

}  // namespace fogslam_cli
