// libFuzzer harness: the ROS 1 bag reader (OpenLog on a *.bag file) on arbitrary bytes.
#include "log_reader_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fogslam_fuzz::FuzzLog(".bag", data, size);
  return 0;
}
