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

}  // namespace fogslam_tiers

#endif  // FOGSLAM_TIERS_TILE_CODEC_H_
