// fogslam: one command-line tool, one subcommand per job.
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "commands.h"

namespace {

struct Command {
  const char* name;
  int (*run)(int, char**, int);
  const char* summary;
};

constexpr Command kCommands[] = {
    {"simulate", fogslam_cli::RunSimulate,
     "write a simulated office world: a CARMEN log, its ground truth and relations"},
    {"slam", fogslam_cli::RunSlam, "map a log with the particle filter"},
    {"eval", fogslam_cli::RunEval, "score a trajectory against ground-truth relations"},
    {"inspect", fogslam_cli::RunInspect, "read a log end to end and print what it holds"},
    {"offload", fogslam_cli::RunOffload, "solve or benchmark the offload decision model"},
    {"monitor", fogslam_cli::RunMonitor, "live table of the tiers' LCM statistics"},
    {"tier", fogslam_cli::RunTier, "one tier process (robot, edge or cloud) of a distributed run"},
    {"run", fogslam_cli::RunRun, "a distributed run: robot, edge and cloud tiers as processes"},
    {"convert", fogslam_cli::RunConvert, "write a log as a ROS bag (LaserScan, Odometry, tf)"},
    {"config", fogslam_cli::RunConfig, "print every configuration key (docs/configuration.md)"},
};

void PrintUsage(std::ostream& out) {
  out << "usage: fogslam <subcommand> [flags]   (fogslam <subcommand> --help for its flags)\n\n"
         "subcommands:\n";
  for (const auto& c : kCommands) out << "  " << c.name << std::string(10 - std::strlen(c.name), ' ')
                                     << c.summary << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    PrintUsage(std::cout);
    return 0;
  }
  for (const auto& c : kCommands) {
    if (name != c.name) continue;
    try {
      return c.run(argc, argv, 2);
    } catch (const std::exception& e) {
      std::cerr << "fogslam " << name << ": error: " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "fogslam: unknown subcommand '" << name << "'\n\n";
  PrintUsage(std::cerr);
  return 2;
}
