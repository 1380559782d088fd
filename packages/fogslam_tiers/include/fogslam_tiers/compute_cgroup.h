#ifndef FOGSLAM_TIERS_COMPUTE_CGROUP_H_
#define FOGSLAM_TIERS_COMPUTE_CGROUP_H_

#include <string>

namespace fogslam_tiers {

// The testbed's CPU emulation (tools/testbed) throttles a tier's filter computation with
// a CFS quota, but not its message handling: on a real slower machine a message is handled
// at once (slowly), while under a quota it waits for the next period whenever the quota
// is spent (up to 5 ms per hop here). When FOGSLAM_CPU_CGROUP_COMPUTE_FD and
// FOGSLAM_CPU_CGROUP_IO_FD are open file descriptors of two cgroup v1 cpu groups' `tasks`
// files (the testbed's exec passes them: `ip netns exec` hides /sys/fs/cgroup), the
// worker's step threads (its thread pool) enter the first when they start and stay there;
// a thread that replays particles or times a scratch step moves itself into the first for
// the work and back into the second after it (a move is the kernel's cgroup attach, which
// waits for an RCU grace period: 0.1-4 ms on this 2-core host under load, too slow for
// every step). Without them (a single host, `fogslam slam`) nothing happens.
class ComputeCgroup {
 public:
  // Moves this thread in and out once when the variables are set: a clear error
  // (std::runtime_error naming the variable or the group) when that fails.
  static void CheckOrThrow();
  static bool enabled();
  // Moves the calling thread into the compute (Enter) or the io group (Leave); no-op when
  // disabled. Throws std::runtime_error naming the file when the move fails.
  static void Enter();
  static void Leave();
};

// Enter() for the lifetime of the object, then Leave().
class ComputeScope {
 public:
  ComputeScope() { ComputeCgroup::Enter(); }
  ~ComputeScope() {
    try {
      ComputeCgroup::Leave();
    } catch (...) {
    }
  }
  ComputeScope(const ComputeScope&) = delete;
  ComputeScope& operator=(const ComputeScope&) = delete;
};

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_COMPUTE_CGROUP_H_
