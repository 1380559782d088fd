#ifndef FOGSLAM_TESTS_COMMON_TEST_UTIL_H_
#define FOGSLAM_TESTS_COMMON_TEST_UTIL_H_

#include <string>

namespace fogslam_test {

struct CommandResult {
  int exit_code = -1;  // -1 when the process did not exit normally
  std::string output;  // stdout and stderr together
};

// Runs `build/bin/fogslam <args>` through the shell and captures its output.
CommandResult RunFogslam(const std::string& args);

// Runs any shell command and captures stdout and stderr.
CommandResult RunShell(const std::string& command);

// The number after "key": in a one-line JSON text (fogslam eval --json, stats.json);
// records a test failure and returns -1 when it is not there.
double JsonNumberField(const std::string& json, const std::string& key);

// Path of a file in the shared datasets folder. When the file is missing this returns ""
// and records a test failure if CI=true; otherwise the caller should GTEST_SKIP.
// Use through FOGSLAM_REQUIRE_DATASET.
std::string DatasetPath(const std::string& name);

// A fresh empty directory under the system temp dir, removed by the destructor.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Whole file as a string; fails the test (and returns "") when it cannot be read.
std::string ReadFile(const std::string& path);

// The outputs both `fogslam slam` and `fogslam run` write in their folder.
extern const char* const kRunOutputs[5];
// Each of kRunOutputs is non-empty in folder `a` and byte for byte the same in `b`.
void ExpectSameOutputs(const std::string& a, const std::string& b);

}  // namespace fogslam_test

// Declares `std::string var` = path of dataset `name`; fails in CI, skips elsewhere.
#define FOGSLAM_REQUIRE_DATASET(var, name)                                   \
  const std::string var = ::fogslam_test::DatasetPath(name);                 \
  if (var.empty()) {                                                         \
    if (::fogslam_test::InCi()) FAIL() << "dataset missing in CI: " << name; \
    GTEST_SKIP() << "dataset not found: " << name;                           \
  }

namespace fogslam_test {
bool InCi();
}

#endif  // FOGSLAM_TESTS_COMMON_TEST_UTIL_H_
