// fogslam tier: one tier process (robot, edge or cloud) of a distributed run.
#include <iostream>
#include <string>

#include "commands.h"
#include "fogslam_cli/flags.h"
#include "fogslam_tiers/tier_config.h"

namespace fogslam_cli {

int RunTier(int argc, char** argv, int first) {
  std::string role, config_path;
  FlagParser flags("fogslam tier",
                   "Runs one tier of a distributed run over LCM: the robot streams its log and "
                   "steps its particles, the edge coordinates (gathers, resamples, asks the "
                   "broker, writes the outputs), a cloud worker steps its particles. The config "
                   "is 'key = value' lines (see fogslam_tiers/tier_config.h); `fogslam run` "
                   "writes them.");
  flags.AddString("role", &role, "robot | edge | cloud (must match the config's role)", true);
  flags.AddString("config", &config_path, "tier config file", true);
  if (auto code = ParseOrExit(flags, argc, argv, first)) return *code;
  if (role != "robot" && role != "edge" && role != "cloud") {
    std::cerr << "fogslam tier: error: --role must be robot, edge or cloud, got '" << role << "'\n";
    return 2;
  }
  fogslam_tiers::TierConfig config;
  try {
    config = fogslam_tiers::LoadTierConfig(config_path);
  } catch (const std::exception& e) {
    std::cerr << "fogslam tier: error: " << e.what() << "\n";
    return 2;
  }
  if (config.role != role) {
    std::cerr << "fogslam tier: error: --role " << role << " but " << config_path
              << " says role = " << config.role << "\n";
    return 2;
  }
  return fogslam_tiers::RunTier(config);
}

}  // namespace fogslam_cli
