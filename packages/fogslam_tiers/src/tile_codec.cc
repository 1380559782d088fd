#include "fogslam_tiers/tile_codec.h"

#include <zlib.h>

#include <stdexcept>

namespace fogslam_tiers {

std::vector<uint8_t> Compress(const std::string& raw) {
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<uint8_t> out(size);
  if (compress2(out.data(), &size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), Z_DEFAULT_COMPRESSION) != Z_OK)
    throw std::runtime_error("zlib compress2 failed");
  out.resize(size);
  return out;
}

std::vector<uint8_t> CompressTile(const fogslam_rbpf::Tile& tile) {
  return Compress(tile.Serialize());
}

std::shared_ptr<fogslam_rbpf::Tile> DecompressTile(const std::vector<uint8_t>& data) {
  const size_t expected = fogslam_rbpf::kTileCells * sizeof(fogslam_rbpf::Cell);
  std::string raw(expected, '\0');
  uLongf size = static_cast<uLongf>(expected);
  const int rc = uncompress(reinterpret_cast<Bytef*>(&raw[0]), &size, data.data(),
                            static_cast<uLong>(data.size()));
  if (rc != Z_OK || size != expected)
    throw std::runtime_error("tile payload: corrupt zlib data or wrong size (" +
                             std::to_string(size) + " bytes, want " + std::to_string(expected) +
                             ")");
  return fogslam_rbpf::Tile::Deserialize(raw);
}

}  // namespace fogslam_tiers
