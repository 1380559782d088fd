#ifndef FOGSLAM_OFFLOAD_PROFILER_H_
#define FOGSLAM_OFFLOAD_PROFILER_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fogslam_offload/model.h"

namespace fogslam_offload {

struct ProfilerOptions {
  double smoothing = 0.2;       // weight of a new sample in every moving estimate, (0, 1]
  double drift_fraction = 0.2;  // re-decide when an estimate moved by more than this
  // Latencies are compared against max(latency at the decision, this), so that a link
  // measured at ~0 latency does not trigger on microseconds of jitter.
  double latency_floor_s = 0.001;
  // A link drifts only when, besides the relative change, the time of its mean message
  // size moved by more than this (0: any change; for noisy per-step samples).
  double min_transfer_change_s = 0.0;
  // Average the first samples instead of taking the first as is: sample n (from 1) gets
  // the weight max(1 / n, smoothing), so the first 1 / smoothing samples are a plain mean
  // and one odd first step does not stand for the tier until later ones wash it out.
  bool mean_first_samples = false;

  std::string Validate() const;  // "" when valid
};

struct LinkEstimate {
  double bandwidth_bytes_per_s = 0.0;
  double latency_s = 0.0;
  int64_t samples = 0;
  double mean_bytes = 0.0;  // the moving mean of the sizes seen
};

// Moving estimates of each tier's per-particle processing time and each link's bandwidth
// and latency from observed messages. Processing time: exponentially weighted mean of
// seconds/particles. Links: an exponentially weighted least-squares line
// seconds = latency + bytes / bandwidth over (bytes, seconds) samples; while the sizes
// seen do not vary (or the fit has a non-positive slope) latency is taken as 0 and
// bandwidth as mean bytes / mean seconds, which still predicts that size exactly.
class OnlineProfiler {
 public:
  // Throws std::invalid_argument on invalid options or counts < 0.
  OnlineProfiler(const ProfilerOptions& options, int num_tiers, int num_links);

  // Tier `tier` ran `particles` (> 0) particles through one scan in `seconds` (>= 0).
  // Throws std::invalid_argument naming the bad argument.
  void AddComputeSample(int tier, double seconds, int64_t particles);
  // One message of `bytes` (> 0) crossed `link` in `seconds` (>= 0), send to receipt.
  void AddTransferSample(int link, double bytes, double seconds);

  int num_tiers() const { return static_cast<int>(tiers_.size()); }
  int num_links() const { return static_cast<int>(links_.size()); }
  const ProfilerOptions& options() const { return options_; }

  // Seconds per particle and scan; nullopt before the first sample.
  std::optional<double> ProcessingTime(int tier) const;
  std::optional<LinkEstimate> Link(int link) const;
  // latency + bytes / bandwidth; nullopt before the first sample.
  std::optional<double> TransferTime(int link, double bytes) const;

  // Pulls the estimates towards a prior with `weight` in (0, 1] (as a sample of the prior
  // would): for a tier that holds no particles, whose estimates would otherwise freeze.
  // No effect before the first sample (the prior is used then anyway).
  void DecayCompute(int tier, double prior_per_particle_s, double weight);
  void DecayTransfer(int link, double bytes, double prior_seconds, double weight);

 private:
  struct TierState {
    int64_t samples = 0;
    double per_particle_s = 0.0;
  };
  struct LinkState {
    int64_t samples = 0;
    double mean_b = 0, mean_t = 0, mean_bb = 0, mean_bt = 0;  // moving moments
  };
  void CheckTier(int tier) const;
  void CheckLink(int link) const;
  // The weight of the next sample of an estimate that has `samples_before` samples.
  double SampleWeight(int64_t samples_before) const;

  ProfilerOptions options_;
  std::vector<TierState> tiers_;
  std::vector<LinkState> links_;
};

// Why the broker should re-decide, in priority order.
enum class RedecideReason { kNone, kStart, kTierLost, kTierReturned, kResampled, kDrift };
const char* RedecideReasonName(RedecideReason reason);

// Decides when to re-run the policy: at start (before the first decision), after each
// resampling, when a tier is lost or comes back, and when any profiler estimate has
// drifted by more than drift_fraction from its value at the last decision (an estimate
// that was unknown then and is known now counts as drift).
class RedecideTrigger {
 public:
  RedecideTrigger(const ProfilerOptions& options, int num_tiers, int num_links);

  void OnResampled() { resampled_ = true; }
  // Records a tier's reachability; a change from the last call is a lost/returned event.
  void SetTierAvailable(int tier, bool available);
  bool TierAvailable(int tier) const;

  // The highest-priority pending reason, kNone when nothing calls for a new decision.
  RedecideReason Check(const OnlineProfiler& profiler) const;
  // A decision was just taken with `profiler`'s current estimates: clears all pending
  // events and takes them as the new reference for drift.
  void MarkDecided(const OnlineProfiler& profiler);

 private:
  bool Drifted(const OnlineProfiler& profiler) const;

  ProfilerOptions options_;
  bool decided_ = false;
  bool resampled_ = false;
  bool lost_ = false;
  bool returned_ = false;
  std::vector<bool> available_;
  std::vector<std::optional<double>> reference_time_;
  std::vector<std::optional<LinkEstimate>> reference_link_;
};

// The priors of one tier for MeasuredTier: what the broker assumes before the tier has
// reported.
struct TierPrior {
  double process_s = 0.0;              // per particle and step
  double bandwidth_bytes_per_s = 0.0;  // of the tier's link (all hops), > 0
  double step_overhead_s = 0.0;        // the tier's fixed time per step besides the transfers
  double serial_s = 0.0;               // the coordinator's serial time for the tier per step
};

// One tier's inputs to the per-step model (docs/offload.md "Per-step terms"), measured
// online. Per step that the tier holds particles the coordinator reports its compute time
// and its link time: result arrival - scan forwarded - compute, i.e. the scan's transfer,
// the result's transfer and the tier's own overhead, against the bytes of that step's
// scan and result. The link time is fitted as latency + bytes / bandwidth (OnlineProfiler);
// while the sizes do not vary the prior's overhead is taken as the latency and the rest as
// transfer. Drift of any estimate by more than drift_fraction since the last decision is
// reported (RedecideTrigger); a tier that holds no particles keeps its last estimates.
class MeasuredTier {
 public:
  // Throws std::invalid_argument on invalid options or priors.
  MeasuredTier(const ProfilerOptions& options, const TierPrior& prior);

  // scan_bytes: the scan sent to the tier; result_bytes: its result message holding
  // `particles` particle results. Throws std::invalid_argument on bad values.
  void AddStep(int64_t particles, double compute_s, double link_s, double scan_bytes,
               double result_bytes);
  // Per particle: process time and the result bytes' transfer.
  double ProcessS() const;
  double ReturnPerParticleS() const;
  // Per step when used: the scan's transfer, the result message's fixed part, the rest.
  double StepSendS() const;
  double StepReturnS() const;
  double StepOverheadS() const;
  double SerialS() const { return prior_.serial_s; }
  // What ProcessS..StepOverheadS predict for a step of `particles` particles.
  double PredictStepS(int64_t particles) const;
  int64_t samples() const { return samples_; }
  double bandwidth_bytes_per_s() const;

  bool Drifted() const;
  void MarkDecided();

 private:
  ProfilerOptions options_;
  TierPrior prior_;
  OnlineProfiler profiler_;
  RedecideTrigger trigger_;
  int64_t samples_ = 0;
  // Sizes last seen: the scan, a result message's fixed part, one particle's result.
  double scan_bytes_ = 1000.0, result_header_bytes_ = 100.0, result_per_particle_bytes_ = 41.0;
};

// The per-step model's inputs of one tier from its measurements: process time (the robot:
// plus its results' transfer per particle, which RobotInputs has no field for), per-particle
// return, the three per-step fixed terms and the serial term. Energy and cost fields are
// left as they are.
void FillFromMeasured(const MeasuredTier& tier, RobotInputs* robot);
void FillFromMeasured(const MeasuredTier& tier, WorkerInputs* worker);

// Which profiler tier and link ids stand for the paper's tiers and transfers.
struct PaperIds {
  int robot = 0, edge = 1, cloud = 2;
  int robot_to_edge = 0, edge_to_cloud = 1, edge_to_robot = 2, cloud_to_edge = 3;
};

// Overwrites Pr, Pe, Pc and Ore, Oec, Ler, Lce in `inputs` with the profiler's estimates
// where it has them (observation_bytes for Ore/Oec, update_bytes for Ler/Lce), and
// cloud_available from the trigger's view of the cloud tier when `trigger` is given.
void ApplyEstimates(const OnlineProfiler& profiler, const PaperIds& ids, double observation_bytes,
                    double update_bytes, PaperInputs* inputs,
                    const RedecideTrigger* trigger = nullptr);

}  // namespace fogslam_offload

#endif  // FOGSLAM_OFFLOAD_PROFILER_H_
