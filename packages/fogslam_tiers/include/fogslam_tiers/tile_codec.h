#ifndef FOGSLAM_TIERS_TILE_CODEC_H_
#define FOGSLAM_TIERS_TILE_CODEC_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fogslam_rbpf/tiled_grid.h"

namespace fogslam_tiers {

// zlib (compress2, default level) of arbitrary bytes.
std::vector<uint8_t> Compress(const std::string& raw);

// A tile's cells (Tile::Serialize) compressed for the wire, and back. DecompressTile
// throws std::runtime_error on corrupt data or a wrong size.
std::vector<uint8_t> CompressTile(const fogslam_rbpf::Tile& tile);
std::shared_ptr<fogslam_rbpf::Tile> DecompressTile(const std::vector<uint8_t>& data);

// Many tiles as one zlib stream (best compression) of their cells split into byte
// planes (every cell's first byte, then every second byte, ...): neighbouring cells'
// counts and offsets line up, which zlib finds far better than interleaved cells.
std::vector<uint8_t> CompressTiles(const std::vector<const fogslam_rbpf::Tile*>& tiles);
// Throws std::runtime_error unless `data` holds exactly `count` tiles.
std::vector<std::shared_ptr<fogslam_rbpf::Tile>> DecompressTiles(const std::vector<uint8_t>& data,
                                                                  size_t count);

// zlib with the raw size in front (4 bytes, little-endian), and back; Unpack throws
// std::runtime_error on corrupt data or a size above max_bytes.
std::vector<uint8_t> Pack(const std::string& raw);
std::string Unpack(const std::vector<uint8_t>& packed, size_t max_bytes = 1u << 28);

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_TILE_CODEC_H_
