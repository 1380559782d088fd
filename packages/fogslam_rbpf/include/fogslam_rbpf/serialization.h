#ifndef FOGSLAM_RBPF_SERIALIZATION_H_
#define FOGSLAM_RBPF_SERIALIZATION_H_

#include <cstdint>
#include <functional>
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

// 64-bit digest of a map's geometry and tile hashes: equal digests mean equal maps
// (up to hash collisions), so a rebuilt map can be checked against its original.
uint64_t MapDigest(const TiledGrid& map);

// A particle as the receiver can rebuild it (migration by replay): id, pose, log weight,
// map resolution and digest, and the trajectory poses after `anchor_step` (the receiver
// holds the node at anchor_step, or anchor_step = -1 and the whole lineage travels).
// The receiver takes each node's time from its scan, rebuilds the map by inserting each
// scan of the lineage at its node's pose and checks the digest. Each pose travels as
// the XOR of its bits with a prediction both sides compute alike (the previous pose
// composed with the scan's odometry increment, or the previous pose where the sender
// lacks a scan), in byte planes, so the wire compression finds the shared leading bytes.
// Little-endian binary, starts with "FSR1".
struct ReplayRecord {
  uint64_t id = 0;
  Pose2D pose;
  double log_weight = 0.0;
  double resolution = 0.0;
  uint64_t map_digest = 0;
  int64_t head_step = -1;    // step of the newest node
  int32_t anchor_id = -1;    // as resampling_plan_t.anchor_ids
  int64_t anchor_step = -1;  // nodes after this step travel
  bool odometry_predicted = false;
  std::vector<uint64_t> words;  // 3 per node (x, y, theta), steps anchor_step + 1 ..
};

// The odometry increment that drives `step` (false when unknown here).
using OdometryLookup = std::function<bool(uint64_t step, Pose2D* u)>;

// Throws std::invalid_argument when the lineage is not one node per step from 0, or
// anchor_step is outside [-1, head step].
std::string SerializeReplay(const Particle& particle, int32_t anchor_id, int64_t anchor_step,
                            const OdometryLookup& odometry);
bool IsReplayRecord(const std::string& bytes);
// Throws std::runtime_error on malformed bytes.
ReplayRecord ParseReplay(const std::string& bytes);
// The poses of steps anchor_step + 1 .. head_step, from the anchor node's pose (any pose
// when anchor_step is -1). False when an increment the record was predicted with is
// unknown here.
bool DecodeReplayPoses(const ReplayRecord& record, const Pose2D& anchor_pose,
                       const OdometryLookup& odometry, std::vector<Pose2D>* poses);

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_SERIALIZATION_H_
