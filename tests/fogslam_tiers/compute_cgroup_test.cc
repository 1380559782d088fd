// ComputeCgroup against real cgroup v1 cpu groups (needs root, as the testbed does):
// Enter/Leave move the calling thread between the groups whose `tasks` files the
// environment names by file descriptor; a bad variable is a clear error.
#include "fogslam_tiers/compute_cgroup.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <thread>

namespace fogslam_tiers {
namespace {

// This thread's cpu cgroup, e.g. "/fogslam-cc-123-io".
std::string CpuGroup() {
  std::ifstream f("/proc/thread-self/cgroup");
  for (std::string line; std::getline(f, line);) {
    const auto a = line.find(':'), b = line.find(':', a + 1);
    if (line.substr(a + 1, b - a - 1) == "cpu") return line.substr(b + 1);
  }
  return "";
}

TEST(ComputeCgroup, MovesTheCallingThreadBetweenTheGroups) {
  ASSERT_EQ(geteuid(), 0u) << "needs root (cgroup v1), as tools/testbed does";
  ASSERT_TRUE(std::ifstream("/sys/fs/cgroup/cpu/tasks").good()) << "no cgroup v1 cpu controller";
  const std::string base = "/sys/fs/cgroup/cpu/fogslam-cc-" + std::to_string(getpid());
  ASSERT_EQ(mkdir(base.c_str(), 0755), 0);
  ASSERT_EQ(mkdir((base + "-io").c_str(), 0755), 0);
  const int compute = open((base + "/tasks").c_str(), O_WRONLY | O_APPEND);
  const int io = open((base + "-io/tasks").c_str(), O_WRONLY | O_APPEND);
  ASSERT_GE(compute, 0);
  ASSERT_GE(io, 0);
  setenv("FOGSLAM_CPU_CGROUP_COMPUTE_FD", std::to_string(compute).c_str(), 1);
  setenv("FOGSLAM_CPU_CGROUP_IO_FD", std::to_string(io).c_str(), 1);
  const std::string start = CpuGroup();
  EXPECT_TRUE(ComputeCgroup::enabled());
  std::string in_compute, in_io, other_thread;
  std::thread t([&] {
    ComputeCgroup::CheckOrThrow();
    {
      ComputeScope scope;
      in_compute = CpuGroup();
    }
    in_io = CpuGroup();
  });
  t.join();
  other_thread = CpuGroup();  // only the calling thread moved
  EXPECT_EQ(in_compute, "/fogslam-cc-" + std::to_string(getpid()));
  EXPECT_EQ(in_io, "/fogslam-cc-" + std::to_string(getpid()) + "-io");
  EXPECT_EQ(other_thread, start);
  close(compute);
  close(io);
  // The groups are empty again (the thread ended): remove them.
  EXPECT_EQ(rmdir(base.c_str()), 0);
  EXPECT_EQ(rmdir((base + "-io").c_str()), 0);
  // A closed descriptor: the move fails with the group named.
  try {
    ComputeCgroup::Enter();
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("into the compute group"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace fogslam_tiers
