#include "fogslam_tiers/compute_cgroup.h"

#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

namespace fogslam_tiers {
namespace {

struct Fds {
  int compute = -1, io = -1;  // open `tasks` files; -1 when disabled
};

int ParseFd(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return -1;
  char* end = nullptr;
  const long fd = std::strtol(v, &end, 10);
  if (*end != '\0' || fd < 0 || fd > 1 << 20)
    throw std::runtime_error(std::string("compute cgroup: ") + name +
                             " must be a file descriptor number, got '" + v + "'");
  return static_cast<int>(fd);
}

const Fds& GetFds() {
  static const Fds fds = [] {
    Fds f;
    f.compute = ParseFd("FOGSLAM_CPU_CGROUP_COMPUTE_FD");
    f.io = ParseFd("FOGSLAM_CPU_CGROUP_IO_FD");
    if ((f.compute < 0) != (f.io < 0))
      throw std::runtime_error(
          "compute cgroup: set both FOGSLAM_CPU_CGROUP_COMPUTE_FD and FOGSLAM_CPU_CGROUP_IO_FD "
          "or neither");
    return f;
  }();
  return fds;
}

void MoveTo(int fd, const char* which) {
  const std::string tid = std::to_string(syscall(SYS_gettid)) + "\n";
  // One write per move: each is the kernel's "move this thread" request.
  if (::write(fd, tid.data(), tid.size()) != static_cast<ssize_t>(tid.size()))
    throw std::runtime_error(std::string("compute cgroup: cannot move thread ") +
                             tid.substr(0, tid.size() - 1) + " into the " + which + " group (fd " +
                             std::to_string(fd) + "): " + std::strerror(errno));
}

}  // namespace

bool ComputeCgroup::enabled() { return GetFds().compute >= 0; }

void ComputeCgroup::CheckOrThrow() {
  if (!enabled()) return;
  Enter();
  Leave();
}

void ComputeCgroup::Enter() {
  if (enabled()) MoveTo(GetFds().compute, "compute");
}

void ComputeCgroup::Leave() {
  if (enabled()) MoveTo(GetFds().io, "io");
}

}  // namespace fogslam_tiers
