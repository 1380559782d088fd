#include "fogslam_tiers/tile_codec.h"

#include <gtest/gtest.h>

namespace fogslam_tiers {
namespace {

TEST(TileCodec, RoundTripKeepsTheHash) {
  fogslam_rbpf::Tile tile;
  for (int i = 0; i < 200; ++i) tile.mutable_at(i % 32, i / 32).Hit(0.1 * (i % 5) - 0.2, 0.05);
  for (int i = 0; i < 300; ++i) tile.mutable_at((i * 7) % 32, (i * 3) % 32).Visit();
  const auto data = CompressTile(tile);
  EXPECT_LT(data.size(), tile.Serialize().size());
  const auto back = DecompressTile(data);
  EXPECT_EQ(back->Hash(), tile.Hash());
  EXPECT_EQ(back->Serialize(), tile.Serialize());
}

TEST(TileCodec, CorruptOrShortDataThrows) {
  fogslam_rbpf::Tile tile;
  auto data = CompressTile(tile);
  auto cut = data;
  cut.resize(cut.size() / 2);
  EXPECT_THROW(DecompressTile(cut), std::runtime_error);
  auto flipped = data;
  flipped[flipped.size() / 2] ^= 0xff;
  EXPECT_THROW(DecompressTile(flipped), std::runtime_error);
  EXPECT_THROW(DecompressTile(Compress("too short")), std::runtime_error);
}

}  // namespace
}  // namespace fogslam_tiers
