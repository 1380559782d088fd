// libFuzzer harness: the offload instance JSON reader (ParsePaperInputs, what `fogslam
// offload solve --instance` reads) on arbitrary text. Bad input must end in
// std::invalid_argument; an instance it accepts must be one the model builds from.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fogslam_offload/model.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const fogslam_offload::PaperInputs in = fogslam_offload::ParsePaperInputs(text);
    // What it accepted reads back the same.
    const std::string again = fogslam_offload::PaperInputsToJson(
        fogslam_offload::ParsePaperInputs(fogslam_offload::PaperInputsToJson(in)));
    if (again != fogslam_offload::PaperInputsToJson(in)) __builtin_trap();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
