// libFuzzer harness: the tile codec's decoders (DecompressTile, DecompressTiles, Unpack:
// what a migration by tiles and a tile reply carry) on arbitrary bytes. Byte 0 picks the
// decoder (and DecompressTiles' count); bad input must end in std::runtime_error.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <vector>

#include "fogslam_tiers/tile_codec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::vector<uint8_t> bytes(data + 1, data + size);
  try {
    switch (data[0] % 3) {
      case 0: {
        const auto tile = fogslam_tiers::DecompressTile(bytes);
        if (!tile) __builtin_trap();
        // A tile it accepts survives its own round trip.
        if (fogslam_tiers::DecompressTile(fogslam_tiers::CompressTile(*tile))->Serialize() !=
            tile->Serialize())
          __builtin_trap();
        break;
      }
      case 1:
        fogslam_tiers::DecompressTiles(bytes, data[0] / 3);
        break;
      default:
        fogslam_tiers::Unpack(bytes, 1u << 22);
        break;
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
