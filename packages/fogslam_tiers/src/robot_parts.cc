#include "robot_parts.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "fogslam_io/map_merge.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_offload/joint_policy.h"
#include "fogslam_tiers/tier.h"

namespace fogslam_tiers {
namespace {

// Every robot's final map (the edge's on_map with final = true), kept for the merged map.
struct FinalMaps {
  std::mutex mutex;
  std::vector<std::unique_ptr<mrpt::maps::COccupancyGridMap2D>> maps;
};

// out_dir/merged.*: the robots' final maps placed at their start poses. Every robot's run
// must have ended well (each gave its final map); otherwise nothing is written.
int WriteMerged(const TierConfig& config, FinalMaps* finals) {
  std::vector<std::array<double, 3>> poses;
  ParseStartPoses(config.start_poses, &poses);  // validated
  std::vector<fogslam_io::PlacedGrid> placed;
  for (int i = 0; i < config.robots; ++i) {
    if (!finals->maps[i]) {
      std::fprintf(stderr, "%s: no merged map: robot %d's run gave no final map\n",
                   config.worker_id.c_str(), i + 1);
      return 1;
    }
    const TierConfig c = RobotPartConfig(config, i + 1);
    std::vector<fogslam_io::TrajectoryRow> rows =
        fogslam_io::ReadTrajectory(c.out_dir + "/trajectory.txt");
    if (rows.empty()) {
      std::fprintf(stderr, "%s: no merged map: robot %d's trajectory is empty\n",
                   config.worker_id.c_str(), i + 1);
      return 1;
    }
    // The start pose is the robot's at its first scan; its map frame is its odometry's.
    const fogslam_io::Pose2D frame =
        fogslam_io::MapFramePose({poses[i][0], poses[i][1], poses[i][2]}, rows.front().pose);
    placed.push_back({finals->maps[i].get(), frame, std::move(rows)});
  }
  fogslam_io::WriteMergedMap(placed, config.out_dir + "/merged");
  std::fprintf(stderr, "%s: merged map of %d robots: %s/merged.pgm\n", config.worker_id.c_str(),
               config.robots, config.out_dir.c_str());
  return 0;
}

}  // namespace

int RunRobotParts(const TierConfig& config) {
  const auto errors = config.Validate();
  if (!errors.empty()) throw std::runtime_error("tier config: " + errors.front());
  if (config.role == "robot") throw std::runtime_error("robots: a robot tier is one robot");
  std::shared_ptr<fogslam_offload::JointDecider> decider;
  if (config.role == "edge" && config.joint_decision && config.policy == "ilp")
    decider = std::make_shared<fogslam_offload::JointDecider>();
  const bool merge = config.role == "edge" && !config.start_poses.empty();
  FinalMaps finals;
  finals.maps.resize(config.robots);
  std::vector<std::unique_ptr<TierInterface>> tiers;
  for (int i = 1; i <= config.robots; ++i) {
    const TierConfig c = RobotPartConfig(config, i);
    if (c.role == "edge") {
      std::error_code ec;
      std::filesystem::create_directories(c.out_dir, ec);
      if (ec) throw std::runtime_error("out_dir: " + c.out_dir + ": " + ec.message());
    }
    TierOptions options;
    if (decider) {
      options.policy = fogslam_offload::CreateJointPolicy(decider, i);
      // Its run is over: its share of the edge and the clouds is the others'.
      options.callbacks.on_finished = [decider, i](int) { decider->Leave(i); };
    }
    if (merge) {
      options.callbacks.on_map = [&finals, i](const mrpt::maps::COccupancyGridMap2D& map,
                                              const TierEstimate&, bool final) {
        if (!final) return;
        std::lock_guard<std::mutex> lock(finals.mutex);
        finals.maps[i - 1] = std::make_unique<mrpt::maps::COccupancyGridMap2D>(map);
      };
    }
    tiers.push_back(CreateTier(c, std::move(options)));
  }
  for (auto& t : tiers) t->Start();
  int code = 0;
  for (size_t i = 0; i < tiers.size(); ++i) {
    try {
      const int c = tiers[i]->Wait();
      if (c != 0)
        std::fprintf(stderr, "%s: robot %zu's part ended with %d\n", config.worker_id.c_str(),
                     i + 1, c);
      code = std::max(code, c);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: robot %zu's part: %s\n", config.worker_id.c_str(), i + 1, e.what());
      code = std::max(code, 1);
    }
  }
  for (auto& t : tiers) t->Stop();
  if (merge && code == 0) code = WriteMerged(config, &finals);
  return code;
}

}  // namespace fogslam_tiers
