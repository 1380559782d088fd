#ifndef FOGSLAM_RBPF_RANDOM_H_
#define FOGSLAM_RBPF_RANDOM_H_

#include <cmath>
#include <cstdint>

namespace fogslam_rbpf {

// SplitMix64 finaliser: a bijective 64-bit mixer with full avalanche.
inline uint64_t Mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Counter-based random numbers. The stream is a pure function of its key
// (run seed, particle id, step, purpose) and the draw counter: there is no global or
// shared state, so a particle draws the same numbers whichever thread, process or tier
// steps it. Not thread-safe per object; make one per (particle, step).
class CounterRng {
 public:
  // `purpose` separates independent streams with the same (seed, id, step), e.g. the
  // proposal draw and the resampling offset.
  CounterRng(uint64_t seed, uint64_t particle_id, uint64_t step, uint64_t purpose = 0)
      : key_(Mix64(Mix64(Mix64(Mix64(seed) ^ particle_id) ^ step) ^ purpose)) {}

  uint64_t NextU64() { return Mix64(key_ ^ Mix64(counter_++)); }

  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(NextU64() >> 11) * 0x1.0p-53; }

  // Standard normal by Box-Muller (both values of a pair are not cached, so each call
  // consumes exactly two counters: the sequence is easy to reason about).
  double Gaussian() {
    double u1 = Uniform();
    const double u2 = Uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

  uint64_t counter() const { return counter_; }

 private:
  uint64_t key_;
  uint64_t counter_ = 0;
};

// Purposes of the streams the filter uses.
enum RngPurpose : uint64_t {
  kRngProposal = 1,
  kRngMotion = 2,
  kRngResample = 3,
  kRngMatchStart = 4,  // the motion sample hill climbing starts from (GMapping mode)
};

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_RANDOM_H_
