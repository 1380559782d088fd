// fogslam offload solve --instance FILE.json   one JSON result object on stdout
// fogslam offload bench [--json]               solve-time table (or JSON rows)
// fogslam offload keys                         the broker's configuration reference
#include <algorithm>
#include <cstdio>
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

int RunBench(int argc, char** argv, int first) {
  bool json = false;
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
  if (auto code = ParseOrExit(parser, argc, argv, first)) return *code;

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
