#ifndef FOGSLAM_RBPF_SERIALIZATION_H_
#define FOGSLAM_RBPF_SERIALIZATION_H_

#include <cstdint>
#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "fogslam_rbpf/particle.h"

namespace fogslam_rbpf {

// Tiles by content hash, as a tier holds them.
using TileStore = std::unordered_map<uint64_t, std::shared_ptr<Tile>>;

// Adds every tile of `map` to `store` (by hash; an equal tile already there is kept, so
// particles rebuilt from the store share it).
void AddTiles(const TiledGrid& map, TileStore* store);

// A particle without its tiles: id, pose, log weight, map geometry and the hash of every
// tile slot, and its trajectory (the whole lineage, oldest first). Little-endian binary,
// starts with "FSP1". A receiving tier looks up each hash in its TileStore and asks
// for the missing ones (Tile::Serialize bytes; compress them on the wire).
std::string SerializeParticle(const Particle& particle);

// Hashes a serialised particle refers to that `store` lacks (deduplicated, sorted).
// Throws std::runtime_error on malformed bytes.
std::vector<uint64_t> MissingTiles(const std::string& bytes, const TileStore& store);

// Rebuilds a particle whose tiles are all in `store` (shared with it, not copied).
// Throws std::runtime_error on malformed bytes or a missing tile (naming its hash).
// The trajectory becomes a fresh chain of nodes.
Particle DeserializeParticle(const std::string& bytes, const TileStore& store);

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_SERIALIZATION_H_
