#ifndef FOGSLAM_TIERS_TIER_H_
#define FOGSLAM_TIERS_TIER_H_

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <array>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "fogslam_io/log_reader.h"
#include "fogslam_io/types.h"
#include "fogslam_offload/policy.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_tiers/tier_config.h"

namespace fogslam_tiers {

// Where the robot tier's scans come from (before the motion gate, which the tier
// applies). Next() is called from the tier's own thread only.
class ScanSourceInterface {
 public:
  enum class Status {
    kScan,     // *scan holds the next scan
    kPending,  // nothing yet: ask again later
    kEnd,      // no more scans, ever: the run ends after the ones already sent
  };
  ScanSourceInterface() = default;
  ScanSourceInterface(const ScanSourceInterface&) = delete;
  ScanSourceInterface& operator=(const ScanSourceInterface&) = delete;
  virtual ~ScanSourceInterface() = default;

  // Never blocks.
  virtual Status Next(fogslam_io::LaserScan* scan) = 0;
};

// The scans of a log (fogslam_io::OpenLog with `reader`: the filter config's [reader]
// section, as `fogslam slam` reads it), ending after max_scans (0: all). Throws
// fogslam_io::LogError when the log cannot be opened, and from Next() at a bad line.
std::unique_ptr<ScanSourceInterface> CreateLogScanSource(
    const std::string& path, int64_t max_scans = 0, const fogslam_io::ReaderOptions& reader = {});

// Scans pushed by the robot's own software (e.g. a ROS subscriber), from any thread.
// Keeps at most max_queued scans not yet taken; a push into a full queue drops the
// oldest (counted): the tier is then slower than the sensor for longer than the queue.
class PushScanSource : public ScanSourceInterface {
 public:
  explicit PushScanSource(size_t max_queued = 100000);

  void Push(const fogslam_io::LaserScan& scan);
  // No more scans will come: Next() gives the queued ones, then kEnd.
  void Close();
  int64_t pushed() const;
  int64_t dropped() const;

  Status Next(fogslam_io::LaserScan* scan) override;

 private:
  const size_t max_queued_;
  mutable std::mutex mutex_;
  std::deque<fogslam_io::LaserScan> queue_;
  bool closed_ = false;
  int64_t pushed_ = 0, dropped_ = 0;
};

// The whole filter's estimate after a processed scan, as the edge sends it to the robot.
struct TierEstimate {
  int64_t step = 0;                    // filter step (0, 1, ...)
  double ipc_timestamp = 0.0;          // acquisition time of the scan, s
  fogslam_io::Pose2D pose;             // the best particle's base pose in the map frame
  fogslam_io::Pose2D odom;             // the base pose in the odom frame at that scan
  fogslam_io::Pose2D map_to_odom;      // so that map_to_odom (+) odom == pose
  std::array<double, 9> covariance{};  // row-major (x, y, theta); all 0 when not computed
  double neff = 0.0;                   // effective sample size after the step
};

// Called on the tier's own thread (on_tier_lost excepted); they must not block for long (the tier
// stops stepping particles and answering its peers meanwhile) and must not call Stop().
struct TierCallbacks {
  // After every processed scan (robot and edge).
  std::function<void(const TierEstimate&)> on_estimate;
  // The best particle's map: at most every TierOptions::map_period_s, after RequestMap(),
  // and (edge) once at the end of the run with final = true (the final best particle is
  // brought to the edge). The robot and the cloud give it while they hold a copy of the
  // best particle; the edge whichever tier holds it: when it has no copy it rebuilds the
  // map from the particle's lineage and the scans it keeps, off its loop (a whole
  // lineage's insertions at its compute rate), and calls on_map once that is done, with
  // the estimate of the step it was started at.
  std::function<void(const mrpt::maps::COccupancyGridMap2D& map, const TierEstimate& estimate,
                     bool final)>
      on_map;
  // (edge) A worker was declared lost: silent for silent_s (> loss_timeout_s). Called on
  // the edge's liveness thread as soon as that happens, even while the loop is busy;
  // the loop reacts (refill, re-solve) when it next runs.
  std::function<void(const std::string& worker, double silent_s)> on_tier_lost;
  // The tier's loop ended by itself (run over, or an error) with this exit code.
  std::function<void(int exit_code)> on_finished;
};

// What a tier takes besides its TierConfig. Every member is optional.
struct TierOptions {
  // (robot) The scans. Null: CreateLogScanSource(config.log, config.max_scans). Given:
  // config.log is ignored (may be empty) and config.max_scans still ends the run.
  std::shared_ptr<ScanSourceInterface> source;
  // (edge) The broker policy, e.g. a pluginlib plugin. Null: made from config.policy by
  // fogslam_offload::CreatePolicy. Must stay usable until the tier is destroyed.
  std::shared_ptr<const fogslam_offload::PolicyInterface> policy;
  // The filter's options. Unset: fogslam_rbpf::LoadOptions(config.filter_config), or the
  // defaults when that is "". Every tier of a run must use the same.
  std::optional<fogslam_rbpf::FilterOptions> filter;
  TierCallbacks callbacks;
  double map_period_s = 0.0;  // on_map at most this often; 0: only on request / at the end
};

// One tier (robot, edge or cloud) of a distributed run: the Worker every tier runs, the
// edge's coordinator, the robot's streamer, heartbeats and statistics on LCM, all on a
// thread of its own.
class TierInterface {
 public:
  TierInterface() = default;
  TierInterface(const TierInterface&) = delete;
  TierInterface& operator=(const TierInterface&) = delete;
  // Stops the tier (as Stop()).
  virtual ~TierInterface() = default;

  // Opens the LCM links and starts the tier's threads. Throws std::runtime_error (bad
  // config, LCM cannot open, the log cannot be opened, the edge's out_dir cannot be
  // written) before any thread starts; std::logic_error when called twice.
  virtual void Start() = 0;
  // Ends the loop (if still running) and joins every thread; closes the LCM links.
  // Idempotent; a tier stopped this way does not say goodbye to its peers.
  virtual void Stop() = 0;
  // Blocks until the loop ends by itself (or Stop()); returns its exit code, or rethrows
  // what ended it. Call after Start().
  virtual int Wait() = 0;
  // True between Start() and the end of the loop.
  virtual bool running() const = 0;
  // Asks for on_map at the next chance (the robot and the cloud: if they hold the best
  // particle then; the edge: its map, rebuilt when held elsewhere).
  virtual void RequestMap() = 0;
};

// Checks `config` for CreateTier: TierConfig::Validate(), except that a robot given a
// scan source needs no log. Empty when valid.
std::vector<std::string> ValidateTierConfig(const TierConfig& config, bool has_scan_source);

// Throws std::runtime_error naming the first problem of ValidateTierConfig.
std::unique_ptr<TierInterface> CreateTier(const TierConfig& config, TierOptions options = {});

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_TIER_H_
