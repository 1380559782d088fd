#include "fogslam_offload/profiler.h"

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
  t.per_particle_s =
      t.samples == 0 ? v : (1 - options_.smoothing) * t.per_particle_s + options_.smoothing * v;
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
  const double a = l.samples == 0 ? 1.0 : options_.smoothing;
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
    if (Moved(now->bandwidth_bytes_per_s, then->bandwidth_bytes_per_s, f)) return true;
    if (Moved(now->latency_s, then->latency_s, f, options_.latency_floor_s)) return true;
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
