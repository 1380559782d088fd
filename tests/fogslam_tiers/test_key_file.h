#ifndef FOGSLAM_TESTS_FOGSLAM_TIERS_TEST_KEY_FILE_H_
#define FOGSLAM_TESTS_FOGSLAM_TIERS_TEST_KEY_FILE_H_

#include <string>

#include "fogslam_tiers/key_file.h"
#include "test_util.h"

namespace fogslam_tiers {

// A key file holding `key` (as `fogslam run` writes one: mode 0600), in a folder that
// lives as long as the test process; one file per key.
inline std::string TestKeyFile(const std::string& key) {
  static const fogslam_test::TempDir dir;
  const std::string path = dir / ("key-" + key);
  WriteKeyFile(path, key);
  return path;
}

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TESTS_FOGSLAM_TIERS_TEST_KEY_FILE_H_
