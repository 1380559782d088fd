#include "test_util.h"

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>

namespace fogslam_test {

double JsonNumberField(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\":(-?[0-9.eE+-]+)");
  std::smatch m;
  if (!std::regex_search(json, m, re)) {
    ADD_FAILURE() << "no " << key << " in " << json;
    return -1;
  }
  return std::stod(m[1]);
}

CommandResult RunShell(const std::string& command) {
  CommandResult r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (p == nullptr) {
    ADD_FAILURE() << "popen failed for: " << command;
    return r;
  }
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

CommandResult RunFogslam(const std::string& args) {
  const char* bin = std::getenv("FOGSLAM_BIN_DIR");
  if (bin == nullptr) {
    ADD_FAILURE() << "FOGSLAM_BIN_DIR is not set (run the tests through ctest)";
    return {};
  }
  return RunShell(std::string(bin) + "/fogslam " + args);
}

bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && std::string(ci) == "true";
}

std::string DatasetPath(const std::string& name) {
  const char* dir = std::getenv("FOGSLAM_DATASETS");
  const std::string path = std::string(dir ? dir : "../shared/datasets") + "/" + name;
  return std::filesystem::exists(path) ? path : std::string();
}

TempDir::TempDir() {
  std::random_device rd;
  const auto base = std::filesystem::temp_directory_path();
  for (;;) {
    std::ostringstream name;
    name << "fogslam-test-" << std::hex << rd() << rd();
    const auto p = base / name.str();
    if (std::filesystem::create_directory(p)) {
      path_ = p.string();
      return;
    }
  }
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ADD_FAILURE() << "cannot read " << path;
    return "";
  }
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const char* const kRunOutputs[5] = {"trajectory.txt", "map.pgm", "map.yaml", "map.bt", "map.png"};

void ExpectSameOutputs(const std::string& a, const std::string& b) {
  for (const char* f : kRunOutputs) {
    std::ifstream ia(a + "/" + f, std::ios::binary), ib(b + "/" + f, std::ios::binary);
    std::stringstream x, y;
    x << ia.rdbuf();
    y << ib.rdbuf();
    EXPECT_FALSE(x.str().empty()) << a << "/" << f;
    EXPECT_TRUE(x.str() == y.str()) << f << " differs between " << a << " and " << b;
  }
}

}  // namespace fogslam_test
