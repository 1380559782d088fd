#include "fogslam_rbpf/serialization.h"

#include <gtest/gtest.h>

#include <cstring>
#include <utility>
#include <vector>

namespace fogslam_rbpf {
namespace {

Particle MakeParticle() {
  Particle p;
  p.id = 77;
  p.pose = {1.5, -2.25, 0.3};
  p.log_weight = -12.5;
  p.map = TiledGrid(0.05);
  for (int i = -100; i < 100; i += 7) p.map.MutableAt(i, 2 * i).hits = 1;
  p.head = std::make_shared<const TrajectoryNode>(nullptr, 0, 10.0, Pose2D{0, 0, 0});
  p.head = std::make_shared<const TrajectoryNode>(p.head, 4, 11.0, p.pose);
  return p;
}

TEST(SerializationTest, RoundTripSharesTilesFromTheStore) {
  const Particle p = MakeParticle();
  const std::string bytes = SerializeParticle(p);
  TileStore store;
  EXPECT_EQ(MissingTiles(bytes, store).size(), static_cast<size_t>(p.map.AllocatedTiles()));
  AddTiles(p.map, &store);
  EXPECT_TRUE(MissingTiles(bytes, store).empty());
  const Particle q = DeserializeParticle(bytes, store);
  EXPECT_EQ(q.id, p.id);
  EXPECT_EQ(q.pose.x, p.pose.x);
  EXPECT_EQ(q.pose.theta, p.pose.theta);
  EXPECT_EQ(q.log_weight, p.log_weight);
  EXPECT_EQ(q.map.TileHashes(), p.map.TileHashes());
  EXPECT_EQ(q.map.tile_x0(), p.map.tile_x0());
  EXPECT_EQ(q.map.tiles_w(), p.map.tiles_w());
  EXPECT_EQ(q.map.At(-93, -186).hits, 1);
  const auto path = LineageOf(q.head.get());
  ASSERT_EQ(path.size(), 2u);
  EXPECT_EQ(path[1]->step, 4u);
  EXPECT_EQ(path[1]->timestamp, 11.0);
  EXPECT_EQ(SerializeParticle(q), bytes);  // stable
}

// The geometry a record states is checked before it is used: tile coordinates whose
// cell indices would overflow an int, and more tile hashes than the bytes hold.
TEST(SerializationTest, HostileGeometryIsAnError) {
  const Particle p = MakeParticle();
  const std::string bytes = SerializeParticle(p);
  TileStore store;
  AddTiles(p.map, &store);
  const auto with_int = [&](size_t offset, int32_t v) {
    std::string b = bytes;
    std::memcpy(&b[offset], &v, sizeof(v));
    return b;
  };
  // After magic (4), id (8), pose (24), log_weight (8), resolution (8): x0, y0, w, h.
  for (const auto& [offset, value] :
       std::vector<std::pair<size_t, int32_t>>{{52, -503316482}, {56, 1 << 30}, {60, 1 << 25}}) {
    try {
      DeserializeParticle(with_int(offset, value), store);
      ADD_FAILURE() << "accepted " << value << " at " << offset;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("bad map geometry"), std::string::npos) << e.what();
    }
  }
  try {
    DeserializeParticle(with_int(64, 4000), store);  // 4000 x w hashes: far more than sent
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated at tile hash"), std::string::npos) << e.what();
  }
}

TEST(SerializationTest, MalformedBytesAndMissingTilesAreErrors) {
  const Particle p = MakeParticle();
  const std::string bytes = SerializeParticle(p);
  TileStore store;
  AddTiles(p.map, &store);
  EXPECT_THROW(DeserializeParticle(bytes.substr(0, bytes.size() - 3), store), std::runtime_error);
  EXPECT_THROW(DeserializeParticle("XXXX" + bytes.substr(4), store), std::runtime_error);
  EXPECT_THROW(DeserializeParticle(bytes + "x", store), std::runtime_error);
  store.erase(store.begin());
  try {
    DeserializeParticle(bytes, store);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);
  }
}

}  // namespace
}  // namespace fogslam_rbpf
