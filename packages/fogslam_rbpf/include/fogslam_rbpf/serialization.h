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
// map resolution and digest, a digest of the trajectory poses after `anchor_step` (the
// receiver holds the node at anchor_step, or anchor_step = -1 and the whole lineage
// travels), and for each of those steps how the receiver gets its pose:
//   * recomputed: the step is a pure function of the ancestor's pose and map, the scan,
//     the odometry increment, the seed, the step and the id the ancestor had then
//     (StepParticle; InitParticle at step 0), so only that id travels (in runs);
//   * sent: where the id is unknown (a node rebuilt from a whole state), the pose
//     travels as the XOR of its bits with a prediction both sides compute alike (the
//     previous pose composed with the scan's odometry increment, or the previous pose
//     where the sender lacks a scan), in byte planes, so the wire compression finds the
//     shared leading bytes.
// The receiver takes each node's time from its scan, rebuilds the map by inserting each
// scan of the lineage at its node's pose and checks both digests.
// Little-endian binary, starts with "FSR2".
struct ReplayRecord {
  uint64_t id = 0;
  Pose2D pose;
  double log_weight = 0.0;
  double resolution = 0.0;
  uint64_t map_digest = 0;
  uint64_t trajectory_digest = 0;  // TrajectoryDigest of the nodes after anchor_step
  int64_t head_step = -1;          // step of the newest node
  int32_t anchor_id = -1;          // as resampling_plan_t.anchor_ids
  int64_t anchor_step = -1;        // nodes after this step travel
  bool odometry_predicted = false;
  // One per node after anchor_step: the id its pose is recomputed with, or
  // TrajectoryNode::kUnknownParticle where the pose travels (in `words`).
  std::vector<uint64_t> step_ids;
  std::vector<uint64_t> words;  // 3 per sent node (x, y, theta), oldest first
};

// Digest of the poses (bit for bit) and steps of the nodes after `after_step` on the
// lineage ending at `head`.
uint64_t TrajectoryDigest(const TrajectoryNode* head, int64_t after_step);

// The odometry increment that drives `step` (false when unknown here).
using OdometryLookup = std::function<bool(uint64_t step, Pose2D* u)>;

// Throws std::invalid_argument when the lineage is not one node per step from 0, or
// anchor_step is outside [-1, head step]. With recompute false every pose travels.
std::string SerializeReplay(const Particle& particle, int32_t anchor_id, int64_t anchor_step,
                            const OdometryLookup& odometry, bool recompute = true);
bool IsReplayRecord(const std::string& bytes);
// Throws std::runtime_error on malformed bytes.
ReplayRecord ParseReplay(const std::string& bytes);
// The pose of the `sent_index`-th sent node (step `step`) from the pose before it.
// False when an increment the record was predicted with is unknown here.
bool DecodeReplayPose(const ReplayRecord& record, size_t sent_index, uint64_t step,
                      const Pose2D& previous, const OdometryLookup& odometry, Pose2D* pose);

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_SERIALIZATION_H_
