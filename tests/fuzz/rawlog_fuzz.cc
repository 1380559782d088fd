// libFuzzer harness: the MRPT rawlog reader (OpenLog on a *.rawlog file) on arbitrary bytes.
#include "log_reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fogslam_fuzz::FuzzLog(".rawlog", data, size);
  return 0;
}
