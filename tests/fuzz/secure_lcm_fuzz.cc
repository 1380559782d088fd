// libFuzzer harness: every fogslam LCM message type through SecureLcm's receive path on
// a real in-process LCM bus (memq://), as a sender without the key sees it: the sender
// peek, the type fingerprint and the HMAC over the wire bytes, then (for the authentic
// seeds) the decode, with its nested particle_result_t and tile_t, and the replay window.
// Input: byte 0 picks the type (low 4 bits); the rest is the message as it arrives.
// Messages of key holders are trusted: lcm-gen's decoders are not hardened against
// malformed authentic bytes, which is why nothing else reaches them.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "fogslam_tiers/secure_lcm.h"
#include "lcm_types_list.h"

namespace {

struct Bus {
  fogslam_tiers::SecureLcm lcm;
  std::vector<std::string> channels;  // per type
  int64_t handled = 0;

  static fogslam_tiers::SecureLcmOptions Options() {
    fogslam_tiers::SecureLcmOptions o;
    o.url = "memq://";
    o.sender = "fuzz-receiver";
    o.key = kFuzzLcmKey;
    return o;
  }

  Bus() : lcm(Options()) {
#define FOGSLAM_FUZZ_ADD(type) Add<fogslam::type>();
    FOGSLAM_FUZZ_LCM_TYPES(FOGSLAM_FUZZ_ADD)
#undef FOGSLAM_FUZZ_ADD
  }

  template <typename T>
  void Add() {
    const std::string channel = std::string("FUZZ_") + T::getTypeName();
    channels.push_back(channel);
    lcm.Subscribe<T>(
        channel, [this](const T&) { ++handled; }, /*acknowledge=*/false);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Bus* bus = new Bus;  // lives for the process: LCM's memq has no teardown cost
  if (size < 1) return 0;
  const size_t type = (data[0] & 0x0f) % bus->channels.size();
  const std::vector<uint8_t> bytes(data + 1, data + size);
  bus->lcm.raw().publish(bus->channels[type], bytes.data(), static_cast<unsigned>(bytes.size()));
  while (bus->lcm.Handle(0) > 0) {
  }
  return 0;
}
