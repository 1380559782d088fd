#include "fogslam_offload/profiler.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace fogslam_offload {

namespace {

std::string Num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

bool Moved(double now, double then, double fraction, double floor = 0.0) {
  return std::fabs(now - then) > fraction * std::max(std::fabs(then), floor);
}

}  // namespace

std::string ProfilerOptions::Validate() const {
  if (!(smoothing > 0 && smoothing <= 1))
    return "smoothing must be in (0, 1], got " + Num(smoothing);
  if (!(drift_fraction > 0 && std::isfinite(drift_fraction))) {
    return "drift_fraction must be finite and > 0, got " + Num(drift_fraction);
  }
  if (!(latency_floor_s >= 0 && std::isfinite(latency_floor_s))) {
    return "latency_floor_s must be finite and >= 0, got " + Num(latency_floor_s);
  }
  if (!(min_transfer_change_s >= 0 && std::isfinite(min_transfer_change_s))) {
    return "min_transfer_change_s must be finite and >= 0, got " + Num(min_transfer_change_s);
  }
  return "";
}

OnlineProfiler::OnlineProfiler(const ProfilerOptions& options, int num_tiers, int num_links)
    : options_(options) {
  const std::string err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  if (num_tiers < 0 || num_links < 0) throw std::invalid_argument("negative tier or link count");
  tiers_.resize(num_tiers);
  links_.resize(num_links);
}

void OnlineProfiler::CheckTier(int tier) const {
  if (tier < 0 || tier >= num_tiers()) {
    throw std::invalid_argument("tier " + std::to_string(tier) + " out of range [0, " +
                                std::to_string(num_tiers()) + ")");
  }
}

void OnlineProfiler::CheckLink(int link) const {
  if (link < 0 || link >= num_links()) {
    throw std::invalid_argument("link " + std::to_string(link) + " out of range [0, " +
                                std::to_string(num_links()) + ")");
  }
}

double OnlineProfiler::SampleWeight(int64_t samples_before) const {
  if (samples_before == 0) return 1.0;
  if (options_.mean_first_samples)
    return std::max(options_.smoothing, 1.0 / static_cast<double>(samples_before + 1));
  return options_.smoothing;
}

void OnlineProfiler::AddComputeSample(int tier, double seconds, int64_t particles) {
  CheckTier(tier);
  if (!(seconds >= 0 && std::isfinite(seconds))) {
    throw std::invalid_argument("compute sample: seconds must be finite and >= 0, got " +
                                Num(seconds));
  }
  if (particles <= 0) {
    throw std::invalid_argument("compute sample: particles must be > 0, got " +
                                std::to_string(particles));
  }
  TierState& t = tiers_[tier];
  const double v = seconds / static_cast<double>(particles);
  const double a = SampleWeight(t.samples);
  t.per_particle_s = (1 - a) * t.per_particle_s + a * v;
  ++t.samples;
}

void OnlineProfiler::AddTransferSample(int link, double bytes, double seconds) {
  CheckLink(link);
  if (!(bytes > 0 && std::isfinite(bytes))) {
    throw std::invalid_argument("transfer sample: bytes must be finite and > 0, got " + Num(bytes));
  }
  if (!(seconds >= 0 && std::isfinite(seconds))) {
    throw std::invalid_argument("transfer sample: seconds must be finite and >= 0, got " +
                                Num(seconds));
  }
  LinkState& l = links_[link];
  const double a = SampleWeight(l.samples);
  l.mean_b = (1 - a) * l.mean_b + a * bytes;
  l.mean_t = (1 - a) * l.mean_t + a * seconds;
  l.mean_bb = (1 - a) * l.mean_bb + a * bytes * bytes;
  l.mean_bt = (1 - a) * l.mean_bt + a * bytes * seconds;
  ++l.samples;
}

std::optional<double> OnlineProfiler::ProcessingTime(int tier) const {
  CheckTier(tier);
  if (tiers_[tier].samples == 0) return std::nullopt;
  return tiers_[tier].per_particle_s;
}

std::optional<LinkEstimate> OnlineProfiler::Link(int link) const {
  CheckLink(link);
  const LinkState& l = links_[link];
  if (l.samples == 0) return std::nullopt;
  LinkEstimate e;
  e.samples = l.samples;
  e.mean_bytes = l.mean_b;
  const double var_b = l.mean_bb - l.mean_b * l.mean_b;
  const double cov = l.mean_bt - l.mean_b * l.mean_t;
  // Sizes must spread by more than 1 % of their mean before a slope is trusted.
  const bool spread = var_b > 1e-4 * l.mean_b * l.mean_b;
  const double slope = spread ? cov / var_b : 0.0;
  const double latency = l.mean_t - slope * l.mean_b;
  if (spread && slope > 0 && latency >= 0) {
    e.bandwidth_bytes_per_s = 1.0 / slope;
    e.latency_s = latency;
  } else {
    e.latency_s = 0.0;
    e.bandwidth_bytes_per_s =
        l.mean_t > 0 ? l.mean_b / l.mean_t : std::numeric_limits<double>::infinity();
  }
  return e;
}

std::optional<double> OnlineProfiler::TransferTime(int link, double bytes) const {
  const auto e = Link(link);
  if (!e) return std::nullopt;
  return e->latency_s + bytes / e->bandwidth_bytes_per_s;
}

void OnlineProfiler::DecayCompute(int tier, double prior_per_particle_s, double weight) {
  CheckTier(tier);
  if (!(weight > 0 && weight <= 1) || !(prior_per_particle_s >= 0) ||
      !std::isfinite(prior_per_particle_s)) {
    throw std::invalid_argument(
        "DecayCompute: weight must be in (0, 1] and the prior finite "
        "and >= 0, got " +
        Num(weight) + ", " + Num(prior_per_particle_s));
  }
  TierState& t = tiers_[tier];
  if (t.samples == 0) return;
  t.per_particle_s = (1 - weight) * t.per_particle_s + weight * prior_per_particle_s;
}

void OnlineProfiler::DecayTransfer(int link, double bytes, double prior_seconds, double weight) {
  CheckLink(link);
  if (!(weight > 0 && weight <= 1) || !(bytes > 0) || !std::isfinite(bytes) ||
      !(prior_seconds >= 0) || !std::isfinite(prior_seconds)) {
    throw std::invalid_argument(
        "DecayTransfer: weight must be in (0, 1], bytes > 0 and the "
        "prior finite and >= 0, got " +
        Num(weight) + ", " + Num(bytes) + ", " + Num(prior_seconds));
  }
  LinkState& l = links_[link];
  if (l.samples == 0) return;
  const double a = weight;
  l.mean_b = (1 - a) * l.mean_b + a * bytes;
  l.mean_t = (1 - a) * l.mean_t + a * prior_seconds;
  l.mean_bb = (1 - a) * l.mean_bb + a * bytes * bytes;
  l.mean_bt = (1 - a) * l.mean_bt + a * bytes * prior_seconds;
}

const char* RedecideReasonName(RedecideReason reason) {
  switch (reason) {
    case RedecideReason::kNone:
      return "none";
    case RedecideReason::kStart:
      return "start";
    case RedecideReason::kTierLost:
      return "tier_lost";
    case RedecideReason::kTierReturned:
      return "tier_returned";
    case RedecideReason::kResampled:
      return "resampled";
    case RedecideReason::kDrift:
      return "drift";
  }
  return "?";
}

RedecideTrigger::RedecideTrigger(const ProfilerOptions& options, int num_tiers, int num_links)
    : options_(options) {
  const std::string err = options.Validate();
  if (!err.empty()) throw std::invalid_argument(err);
  if (num_tiers < 0 || num_links < 0) throw std::invalid_argument("negative tier or link count");
  available_.assign(num_tiers, true);
  reference_time_.resize(num_tiers);
  reference_link_.resize(num_links);
}

void RedecideTrigger::SetTierAvailable(int tier, bool available) {
  if (tier < 0 || tier >= static_cast<int>(available_.size())) {
    throw std::invalid_argument("tier " + std::to_string(tier) + " out of range");
  }
  if (available_[tier] == available) return;
  available_[tier] = available;
  (available ? returned_ : lost_) = true;
}

bool RedecideTrigger::TierAvailable(int tier) const {
  if (tier < 0 || tier >= static_cast<int>(available_.size())) {
    throw std::invalid_argument("tier " + std::to_string(tier) + " out of range");
  }
  return available_[tier];
}

bool RedecideTrigger::Drifted(const OnlineProfiler& p) const {
  if (p.num_tiers() != static_cast<int>(reference_time_.size()) ||
      p.num_links() != static_cast<int>(reference_link_.size())) {
    throw std::invalid_argument("RedecideTrigger: profiler has a different tier or link count");
  }
  const double f = options_.drift_fraction;
  for (int i = 0; i < p.num_tiers(); ++i) {
    const auto now = p.ProcessingTime(i);
    if (!now) continue;
    if (!reference_time_[i] || Moved(*now, *reference_time_[i], f)) return true;
  }
  for (int i = 0; i < p.num_links(); ++i) {
    const auto now = p.Link(i);
    if (!now) continue;
    const auto& then = reference_link_[i];
    if (!then) return true;
    const bool moved = Moved(now->bandwidth_bytes_per_s, then->bandwidth_bytes_per_s, f) ||
                       Moved(now->latency_s, then->latency_s, f, options_.latency_floor_s);
    if (!moved) continue;
    if (options_.min_transfer_change_s > 0) {
      const double b = now->mean_bytes;
      const double dt = std::fabs((now->latency_s + b / now->bandwidth_bytes_per_s) -
                                  (then->latency_s + b / then->bandwidth_bytes_per_s));
      if (!(dt > options_.min_transfer_change_s)) continue;
    }
    return true;
  }
  return false;
}

RedecideReason RedecideTrigger::Check(const OnlineProfiler& profiler) const {
  if (!decided_) return RedecideReason::kStart;
  if (lost_) return RedecideReason::kTierLost;
  if (returned_) return RedecideReason::kTierReturned;
  if (resampled_) return RedecideReason::kResampled;
  if (Drifted(profiler)) return RedecideReason::kDrift;
  return RedecideReason::kNone;
}

void RedecideTrigger::MarkDecided(const OnlineProfiler& profiler) {
  if (profiler.num_tiers() != static_cast<int>(reference_time_.size()) ||
      profiler.num_links() != static_cast<int>(reference_link_.size())) {
    throw std::invalid_argument("RedecideTrigger: profiler has a different tier or link count");
  }
  decided_ = true;
  resampled_ = lost_ = returned_ = false;
  for (int i = 0; i < profiler.num_tiers(); ++i) reference_time_[i] = profiler.ProcessingTime(i);
  for (int i = 0; i < profiler.num_links(); ++i) reference_link_[i] = profiler.Link(i);
}

MeasuredTier::MeasuredTier(const ProfilerOptions& options, const TierPrior& prior)
    : options_(options), prior_(prior), profiler_(options, 1, 1), trigger_(options, 1, 1) {
  auto bad = [](double v) { return !std::isfinite(v) || v < 0; };
  if (bad(prior.process_s) || bad(prior.step_overhead_s) || bad(prior.serial_s) ||
      !(prior.bandwidth_bytes_per_s > 0) || !std::isfinite(prior.bandwidth_bytes_per_s)) {
    throw std::invalid_argument(
        "MeasuredTier: the prior's times must be finite and >= 0 and its bandwidth finite and "
        "> 0, got process_s " +
        Num(prior.process_s) + ", step_overhead_s " + Num(prior.step_overhead_s) + ", serial_s " +
        Num(prior.serial_s) + ", bandwidth_bytes_per_s " + Num(prior.bandwidth_bytes_per_s));
  }
}

void MeasuredTier::AddStep(int64_t particles, double compute_s, double link_s, double scan_bytes,
                           double result_bytes) {
  if (particles <= 0 || !(scan_bytes > 0) || !(result_bytes > 0) || !std::isfinite(scan_bytes) ||
      !std::isfinite(result_bytes) || !(link_s >= 0) || !std::isfinite(link_s)) {
    throw std::invalid_argument(
        "MeasuredTier::AddStep: particles, scan_bytes and result_bytes "
        "must be > 0 and link_s finite and >= 0, got " +
        std::to_string(particles) + ", " + Num(scan_bytes) + ", " + Num(result_bytes) + ", " +
        Num(link_s));
  }
  profiler_.AddComputeSample(0, compute_s, particles);
  // The result message: a fixed part and one record per particle (the record's size
  // stays as last estimated; the fixed part is what remains).
  scan_bytes_ = scan_bytes;
  result_header_bytes_ =
      std::max(0.0, result_bytes - static_cast<double>(particles) * result_per_particle_bytes_);
  // The link's fit: while the sizes vary little OnlineProfiler gives latency 0 and puts
  // the whole time on the bytes; the tier's overhead is then taken from the prior, i.e.
  // the sample enters as (bytes, link_s - overhead prior) and the overhead is added back.
  profiler_.AddTransferSample(0, scan_bytes + result_bytes,
                              std::max(0.0, link_s - prior_.step_overhead_s));
  ++samples_;
}

double MeasuredTier::ProcessS() const {
  return profiler_.ProcessingTime(0).value_or(prior_.process_s);
}

double MeasuredTier::bandwidth_bytes_per_s() const {
  const auto e = profiler_.Link(0);
  if (!e || !(e->bandwidth_bytes_per_s > 0) || !std::isfinite(e->bandwidth_bytes_per_s))
    return prior_.bandwidth_bytes_per_s;
  return e->bandwidth_bytes_per_s;
}

double MeasuredTier::ReturnPerParticleS() const {
  return result_per_particle_bytes_ / bandwidth_bytes_per_s();
}
double MeasuredTier::StepSendS() const { return scan_bytes_ / bandwidth_bytes_per_s(); }
double MeasuredTier::StepReturnS() const { return result_header_bytes_ / bandwidth_bytes_per_s(); }
double MeasuredTier::StepOverheadS() const {
  const auto e = profiler_.Link(0);
  return prior_.step_overhead_s + (e ? e->latency_s : 0.0);
}

double MeasuredTier::PredictStepS(int64_t particles) const {
  const double n = static_cast<double>(particles);
  return StepSendS() + StepReturnS() + StepOverheadS() + n * (ProcessS() + ReturnPerParticleS());
}

bool MeasuredTier::Drifted() const { return trigger_.Check(profiler_) == RedecideReason::kDrift; }

void MeasuredTier::MarkDecided() { trigger_.MarkDecided(profiler_); }

void FillFromMeasured(const MeasuredTier& tier, RobotInputs* robot) {
  robot->process_s = tier.ProcessS() + tier.ReturnPerParticleS();
  robot->step_send_s = tier.StepSendS();
  robot->step_return_s = tier.StepReturnS();
  robot->step_overhead_s = tier.StepOverheadS();
  robot->step_serial_s = tier.SerialS();
}

void FillFromMeasured(const MeasuredTier& tier, WorkerInputs* worker) {
  worker->process_s = tier.ProcessS();
  worker->send_s = 0.0;  // the scan is sent once per step: step_send_s
  worker->return_s = tier.ReturnPerParticleS();
  worker->step_send_s = tier.StepSendS();
  worker->step_return_s = tier.StepReturnS();
  worker->step_overhead_s = tier.StepOverheadS();
  worker->step_serial_s = tier.SerialS();
}

void ApplyEstimates(const OnlineProfiler& profiler, const PaperIds& ids, double observation_bytes,
                    double update_bytes, PaperInputs* in, const RedecideTrigger* trigger) {
  if (const auto v = profiler.ProcessingTime(ids.robot)) in->robot_process_s = *v;
  if (const auto v = profiler.ProcessingTime(ids.edge)) in->edge_process_s = *v;
  if (const auto v = profiler.ProcessingTime(ids.cloud)) in->cloud_process_s = *v;
  if (const auto v = profiler.TransferTime(ids.robot_to_edge, observation_bytes))
    in->robot_to_edge_s = *v;
  if (const auto v = profiler.TransferTime(ids.edge_to_cloud, observation_bytes))
    in->edge_to_cloud_s = *v;
  if (const auto v = profiler.TransferTime(ids.edge_to_robot, update_bytes))
    in->edge_to_robot_s = *v;
  if (const auto v = profiler.TransferTime(ids.cloud_to_edge, update_bytes))
    in->cloud_to_edge_s = *v;
  if (trigger != nullptr) in->cloud_available = trigger->TierAvailable(ids.cloud);
}

}  // namespace fogslam_offload
