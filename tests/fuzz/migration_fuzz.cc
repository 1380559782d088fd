// libFuzzer harness: migration decode on arbitrary bytes. Byte 0 picks the record:
//   even: a replay record (ParseReplay, then every sent pose through DecodeReplayPose:
//         the XOR'd pose words against the odometry prediction);
//   odd:  a whole particle (MissingTiles, then DeserializeParticle from a store holding
//         one blank tile under every hash the record names).
// Bad input must end in std::runtime_error.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>

#include "fogslam_rbpf/particle.h"
#include "fogslam_rbpf/serialization.h"
#include "fogslam_rbpf/tiled_grid.h"

namespace {

void FuzzReplay(const std::string& bytes) {
  if (!fogslam_rbpf::IsReplayRecord(bytes)) return;
  const fogslam_rbpf::ReplayRecord r = fogslam_rbpf::ParseReplay(bytes);
  // Odometry known for even steps only, so both the predicted and the unknown branch run.
  const fogslam_rbpf::OdometryLookup odometry = [](uint64_t step, fogslam_io::Pose2D* u) {
    if (step % 2 != 0) return false;
    *u = fogslam_io::Pose2D{0.25, -0.125, 0.0625};
    return true;
  };
  fogslam_io::Pose2D pose;
  size_t sent = 0;
  for (size_t i = 0; i < r.step_ids.size(); ++i) {
    if (r.step_ids[i] != fogslam_rbpf::TrajectoryNode::kUnknownParticle) continue;
    const uint64_t step = static_cast<uint64_t>(r.anchor_step + 1) + i;
    fogslam_io::Pose2D next;
    if (fogslam_rbpf::DecodeReplayPose(r, sent, step, pose, odometry, &next)) pose = next;
    ++sent;
  }
}

void FuzzParticle(const std::string& bytes) {
  fogslam_rbpf::TileStore store;
  for (const uint64_t hash : fogslam_rbpf::MissingTiles(bytes, store)) {
    store[hash] = std::make_shared<fogslam_rbpf::Tile>();
  }
  (void)fogslam_rbpf::DeserializeParticle(bytes, store);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data + 1), size - 1);
  try {
    if (data[0] % 2 == 0) {
      FuzzReplay(bytes);
    } else {
      FuzzParticle(bytes);
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
