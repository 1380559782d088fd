#ifndef FOGSLAM_TESTS_FUZZ_LOG_READER_FUZZ_H_
#define FOGSLAM_TESTS_FUZZ_LOG_READER_FUZZ_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "fogslam_io/log_reader.h"
#include "fuzz_util.h"

namespace fogslam_fuzz {

// Reads the input as a log named *`suffix` to its end. Bad input must end in a LogError;
// anything else (a crash, a sanitizer report, another exception) is a finding.
inline void FuzzLog(const std::string& suffix, const uint8_t* data, size_t size) {
  static InputFile file(suffix);
  const std::string& path = file.Write(data, size);
  fogslam_io::ReaderOptions options;
  options.on_warning = [](const std::string&) {};
  long odometry = 0;
  options.on_odometry = [&odometry](const fogslam_io::OdometryReading&) { ++odometry; };
  try {
    auto reader = fogslam_io::OpenLog(path, options);
    fogslam_io::LaserScan scan;
    while (reader->Next(&scan)) {
      if (scan.valid.size() != scan.ranges_m.size()) __builtin_trap();
    }
  } catch (const fogslam_io::LogError&) {
  }
}

}  // namespace fogslam_fuzz

#endif  // FOGSLAM_TESTS_FUZZ_LOG_READER_FUZZ_H_
