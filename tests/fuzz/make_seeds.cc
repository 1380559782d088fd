// Writes the binary seed inputs of tests/fuzz/corpus (tile codec, migration, secure_lcm,
// a rawlog) from the real encoders: `make_seeds DIR` fills DIR/NAME/. The text seeds (CARMEN,
// configs, JSON) and the bag are cut from real files (tests/fuzz/corpus/README.md).
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "fogslam_rbpf/particle.h"
#include "fogslam_rbpf/serialization.h"
#include "fogslam_rbpf/tiled_grid.h"
#include "fogslam_tiers/secure_lcm.h"
#include "fogslam_tiers/tile_codec.h"
#include "lcm_types_list.h"

namespace {

void Write(const std::filesystem::path& path, uint8_t first, const std::string& bytes) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out.put(static_cast<char>(first));
  out << bytes;
}

std::string Str(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

fogslam_rbpf::Particle MakeParticle() {
  fogslam_rbpf::Particle p;
  p.id = 77;
  p.pose = {1.5, -2.25, 0.3};
  p.log_weight = -12.5;
  p.map = fogslam_rbpf::TiledGrid(0.05);
  for (int i = -40; i < 40; i += 7) {
    p.map.MutableAt(i, 2 * i).hits = 2;
    p.map.MutableAt(i, 2 * i).visits = 3;
  }
  p.head = std::make_shared<const fogslam_rbpf::TrajectoryNode>(nullptr, 0, 10.0,
                                                                fogslam_io::Pose2D{0, 0, 0});
  p.head = std::make_shared<const fogslam_rbpf::TrajectoryNode>(p.head, 1, 10.5,
                                                                fogslam_io::Pose2D{0.5, 0, 0.1});
  p.head = std::make_shared<const fogslam_rbpf::TrajectoryNode>(p.head, 2, 11.0, p.pose);
  return p;
}

template <typename T>
void WriteLcm(const std::filesystem::path& dir, int index, const char* name) {
  T msg{};
  const std::string channel = std::string("FUZZ_") + T::getTypeName();
  fogslam_tiers::MessageAuthenticator auth(kFuzzLcmKey);
  msg.sender = "edge";
  msg.seq = 1000 + index;
  auth.Sign(channel, &msg);
  const std::string bytes = Str(fogslam_tiers::MessageAuthenticator::EncodeMessage(msg));
  Write(dir / (std::string(name) + "-signed"), static_cast<uint8_t>(index), bytes);
}

// Three odometry + laser pairs, the observation-only rawlog layout, 30 beams each.
void WriteRawlog(const std::filesystem::path& path) {
  std::filesystem::create_directories(path.parent_path());
  mrpt::io::CFileOutputStream out(path.string());
  auto archive = mrpt::serialization::archiveFrom(out);
  for (int k = 0; k < 3; ++k) {
    auto odometry = mrpt::obs::CObservationOdometry::Create();
    odometry->odometry = mrpt::poses::CPose2D(0.1 * k, 0.0, 0.05 * k);
    odometry->timestamp = mrpt::Clock::fromDouble(100.0 + k);
    archive << *odometry;
    auto scan = mrpt::obs::CObservation2DRangeScan::Create();
    scan->resizeScan(30);
    for (size_t i = 0; i < 30; ++i) {
      scan->setScanRange(i, 1.0f + 0.1f * static_cast<float>(i % 7));
      scan->setScanRangeValidity(i, i % 11 != 0);
    }
    scan->aperture = static_cast<float>(M_PI);
    scan->maxRange = 20.0f;
    scan->timestamp = mrpt::Clock::fromDouble(100.0 + k);
    scan->sensorLabel = "LASER";
    archive << *scan;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_seeds DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const fogslam_rbpf::Particle p = MakeParticle();
  std::vector<const fogslam_rbpf::Tile*> tiles;
  for (int i = 0; i < p.map.tiles_w() * p.map.tiles_h() && tiles.size() < 2; ++i) {
    const auto& slot = p.map.tile_slot(i % p.map.tiles_w(), i / p.map.tiles_w());
    if (slot) tiles.push_back(slot.get());
  }
  Write(dir / "tile_codec/tile", 0, Str(fogslam_tiers::CompressTile(*tiles[0])));
  Write(dir / "tile_codec/tiles", 3 * static_cast<uint8_t>(tiles.size()) + 1,
        Str(fogslam_tiers::CompressTiles(tiles)));
  Write(dir / "tile_codec/packed", 2, Str(fogslam_tiers::Pack(SerializeParticle(p))));
  const fogslam_rbpf::OdometryLookup odometry = [](uint64_t step, fogslam_io::Pose2D* u) {
    if (step % 2 != 0) return false;
    *u = fogslam_io::Pose2D{0.25, -0.125, 0.0625};
    return true;
  };
  Write(dir / "migration/replay", 0, SerializeReplay(p, -1, -1, odometry, /*recompute=*/false));
  Write(dir / "migration/replay-anchored", 0, SerializeReplay(p, 5, 0, odometry, false));
  Write(dir / "migration/particle", 1, SerializeParticle(p));
  WriteRawlog(dir / "rawlog/three-scans.rawlog");
  int index = 0;
#define FOGSLAM_FUZZ_WRITE(type) WriteLcm<fogslam::type>(dir / "secure_lcm", index++, #type);
  FOGSLAM_FUZZ_LCM_TYPES(FOGSLAM_FUZZ_WRITE)
#undef FOGSLAM_FUZZ_WRITE
  std::cout << "seeds written to " << dir << "\n";
  return 0;
}
