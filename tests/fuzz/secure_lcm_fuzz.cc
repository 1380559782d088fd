// libFuzzer harness: every fogslam LCM type's decode through SecureLcm's receive path
// (sender peek, decode, HMAC verify, replay check; the nested particle_result_t and
// tile_t inside step_result_t and particle_migration_t) on a real in-process LCM bus
// (memq://). Input: byte 0 picks the type (low 4 bits) and whether the decoded message
// is signed with the bus key before it is published (bit 7), so the fuzzer also reaches
// the replay check and the handler; the rest is the message as it arrives on the wire.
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
  fogslam_tiers::MessageAuthenticator auth{kFuzzLcmKey};
  // Per type: its channel, and a function that re-signs wire bytes (empty when they do
  // not decode).
  std::vector<std::string> channels;
  std::vector<std::function<std::vector<uint8_t>(const uint8_t*, size_t)>> resign;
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
    resign.push_back([this, channel](const uint8_t* data, size_t size) {
      T msg;
      try {
        if (msg.decode(data, 0, static_cast<int>(size)) < 0) return std::vector<uint8_t>();
      } catch (const std::exception&) {  // as SecureLcm: a forged length field
        return std::vector<uint8_t>();
      }
      auth.Sign(channel, &msg);
      return fogslam_tiers::MessageAuthenticator::EncodeMessage(msg);
    });
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static Bus* bus = new Bus;  // lives for the process: LCM's memq has no teardown cost
  if (size < 1) return 0;
  const size_t type = (data[0] & 0x0f) % bus->channels.size();
  const bool sign = (data[0] & 0x80) != 0;
  std::vector<uint8_t> bytes(data + 1, data + size);
  if (sign) {
    std::vector<uint8_t> signed_bytes = bus->resign[type](bytes.data(), bytes.size());
    if (!signed_bytes.empty()) bytes.swap(signed_bytes);
  }
  bus->lcm.raw().publish(bus->channels[type], bytes.data(), static_cast<unsigned>(bytes.size()));
  while (bus->lcm.Handle(0) > 0) {
  }
  return 0;
}
