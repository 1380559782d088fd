// libFuzzer harness: the CARMEN reader (FLASER, ROBOTLASER1, ODOM, PARAM lines; plain,
// gzip or bzip2) through OpenLog on arbitrary bytes.
#include "log_reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fogslam_fuzz::FuzzLog(".clf", data, size);
  return 0;
}
