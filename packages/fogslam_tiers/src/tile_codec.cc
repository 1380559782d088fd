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

namespace {

std::vector<uint8_t> CompressLevel(const uint8_t* data, size_t n, int level) {
  uLongf size = compressBound(static_cast<uLong>(n));
  std::vector<uint8_t> out(size);
  if (compress2(out.data(), &size, data, static_cast<uLong>(n), level) != Z_OK)
    throw std::runtime_error("zlib compress2 failed");
  out.resize(size);
  return out;
}

std::string Inflate(const uint8_t* data, size_t n, size_t expected) {
  std::string raw(expected, '\0');
  uLongf size = static_cast<uLongf>(expected);
  const int rc = uncompress(reinterpret_cast<Bytef*>(&raw[0]), &size, data, static_cast<uLong>(n));
  if (rc != Z_OK || size != expected)
    throw std::runtime_error("corrupt zlib data or wrong size (" + std::to_string(size) +
                             " bytes, want " + std::to_string(expected) + ")");
  return raw;
}

constexpr size_t kTileBytes = fogslam_rbpf::kTileCells * sizeof(fogslam_rbpf::Cell);

}  // namespace

std::vector<uint8_t> CompressTiles(const std::vector<const fogslam_rbpf::Tile*>& tiles) {
  constexpr size_t kPlanes = sizeof(fogslam_rbpf::Cell);
  std::vector<uint8_t> planes(tiles.size() * kTileBytes);
  const size_t cells = tiles.size() * fogslam_rbpf::kTileCells;
  for (size_t t = 0; t < tiles.size(); ++t) {
    const std::string raw = tiles[t]->Serialize();
    for (size_t c = 0; c < static_cast<size_t>(fogslam_rbpf::kTileCells); ++c)
      for (size_t b = 0; b < kPlanes; ++b)
        planes[b * cells + t * fogslam_rbpf::kTileCells + c] =
            static_cast<uint8_t>(raw[c * kPlanes + b]);
  }
  return CompressLevel(planes.data(), planes.size(), Z_BEST_COMPRESSION);
}

std::vector<std::shared_ptr<fogslam_rbpf::Tile>> DecompressTiles(const std::vector<uint8_t>& data,
                                                                 size_t count) {
  constexpr size_t kPlanes = sizeof(fogslam_rbpf::Cell);
  if (count == 0 || count > 4096) throw std::runtime_error("tile batch: bad tile count");
  const std::string planes = Inflate(data.data(), data.size(), count * kTileBytes);
  const size_t cells = count * fogslam_rbpf::kTileCells;
  std::vector<std::shared_ptr<fogslam_rbpf::Tile>> out;
  std::string raw(kTileBytes, '\0');
  for (size_t t = 0; t < count; ++t) {
    for (size_t c = 0; c < static_cast<size_t>(fogslam_rbpf::kTileCells); ++c)
      for (size_t b = 0; b < kPlanes; ++b)
        raw[c * kPlanes + b] = planes[b * cells + t * fogslam_rbpf::kTileCells + c];
    out.push_back(fogslam_rbpf::Tile::Deserialize(raw));
  }
  return out;
}

std::vector<uint8_t> Pack(const std::string& raw) {
  std::vector<uint8_t> out(4);
  const uint32_t n = static_cast<uint32_t>(raw.size());
  for (int i = 0; i < 4; ++i) out[i] = static_cast<uint8_t>(n >> (8 * i));
  const auto z =
      CompressLevel(reinterpret_cast<const uint8_t*>(raw.data()), raw.size(), Z_BEST_COMPRESSION);
  out.insert(out.end(), z.begin(), z.end());
  return out;
}

std::string Unpack(const std::vector<uint8_t>& packed, size_t max_bytes) {
  if (packed.size() < 4) throw std::runtime_error("packed state: shorter than its size field");
  uint32_t n = 0;
  for (int i = 0; i < 4; ++i) n |= static_cast<uint32_t>(packed[i]) << (8 * i);
  if (n > max_bytes)
    throw std::runtime_error("packed state: size " + std::to_string(n) + " too large");
  return Inflate(packed.data() + 4, packed.size() - 4, n);
}

}  // namespace fogslam_tiers
