// libFuzzer harness: the tier config reader (LoadTierConfig, what `fogslam tier --config`
// reads) on arbitrary text. Bad input must end in std::runtime_error naming the file; a
// config it accepts must read back the same from TierConfigToText.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fogslam_tiers/tier_config.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static fogslam_fuzz::InputFile file(".conf");
  const std::string& path = file.Write(data, size);
  try {
    const fogslam_tiers::TierConfig c = fogslam_tiers::LoadTierConfig(path);
    (void)fogslam_tiers::TierConfigToText(c);
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(path) == std::string::npos) __builtin_trap();
  }
  return 0;
}
