#ifndef FOGSLAM_RBPF_TILED_GRID_H_
#define FOGSLAM_RBPF_TILED_GRID_H_

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <mrpt/maps/COccupancyGridMap2D.h>

namespace fogslam_rbpf {

// One grid cell in GMapping's counting model: how often a beam ended here (hits) and
// how often a beam touched it at all (visits); occupancy = hits / visits. The mean hit
// position (offset from the cell centre, in 1/256 of a cell) lets the matcher work
// below the cell size. 4 bytes, so a tile is 4 KiB and a copy-on-write copy is cheap.
// Counts saturate by halving both (the ratio is kept; the cell then weighs the last
// ~255 observations, where GMapping's unbounded counts weigh all).
struct Cell {
  int8_t mean_x = 0;
  int8_t mean_y = 0;
  uint8_t hits = 0;
  uint8_t visits = 0;

  // A beam passed through.
  void Visit() {
    if (visits == 255) Halve();
    ++visits;
  }
  // A beam ended here, at (dx, dy) cells from the centre (each in [-0.5, 0.5]).
  void Hit(double dx_cells, double dy_cells) {
    if (visits == 255) Halve();
    ++visits;
    ++hits;
    mean_x = Update(mean_x, dx_cells);
    mean_y = Update(mean_y, dy_cells);
  }
  bool Occupied(double threshold) const { return hits > threshold * visits && hits > 0; }
  // The same test with the threshold in 1/1024 (integer arithmetic, for the matcher).
  bool OccupiedQ(int threshold_q10) const {
    return hits > 0 && (static_cast<int>(hits) << 10) > threshold_q10 * static_cast<int>(visits);
  }
  // Mean hit offset from the centre, in cells.
  double MeanX() const { return mean_x * (1.0 / 256.0); }
  double MeanY() const { return mean_y * (1.0 / 256.0); }

 private:
  void Halve() {
    visits = static_cast<uint8_t>((visits + 1) / 2);
    hits = static_cast<uint8_t>((hits + 1) / 2);
  }
  int8_t Update(int8_t mean, double d_cells) const {
    double q = d_cells * 256.0;
    q = q < -128.0 ? -128.0 : (q > 127.0 ? 127.0 : q);
    const double m = mean + (q - mean) / hits;
    const long r = std::lround(m);
    return static_cast<int8_t>(r < -128 ? -128 : (r > 127 ? 127 : r));
  }
};
static_assert(sizeof(Cell) == 4, "Cell layout is serialised");

constexpr int kTileShift = 5;                // tiles of 32 x 32 cells
constexpr int kTileSize = 1 << kTileShift;
constexpr int kTileMask = kTileSize - 1;
constexpr int kTileCells = kTileSize * kTileSize;

// A square block of cells. Held by shared pointers: particles share tiles, and a tile
// is copied only when a particle writes a tile someone else also holds.
class Tile {
 public:
  Tile() = default;
  Tile(const Tile& other);
  Tile& operator=(const Tile&) = delete;

  const Cell& at(int lx, int ly) const { return cells_[ly * kTileSize + lx]; }
  // Mutable access invalidates the cached hash.
  Cell& mutable_at(int lx, int ly) {
    hash_.store(0, std::memory_order_relaxed);
    return cells_[ly * kTileSize + lx];
  }
  const Cell* cells() const { return cells_; }
  Cell* mutable_cells() {
    hash_.store(0, std::memory_order_relaxed);
    return cells_;
  }

  // 64-bit content hash of the cells (never 0; 0 in a hash grid means "no tile").
  // Cached until the next write. Equal content gives an equal hash in any process.
  uint64_t Hash() const;

  // Raw little-endian bytes (kTileCells * sizeof(Cell)) and back.
  std::string Serialize() const;
  // Throws std::runtime_error if `bytes` has the wrong size.
  static std::shared_ptr<Tile> Deserialize(const std::string& bytes);

 private:
  Cell cells_[kTileCells];
  mutable std::atomic<uint64_t> hash_{0};
};

// An occupancy grid that grows on demand, made of copy-on-write tiles. Cell (ix, iy)
// covers [ix*res, (ix+1)*res) x [iy*res, (iy+1)*res) in world metres. Copying a grid
// copies tile pointers only (O(number of tiles), no cell data).
class TiledGrid {
 public:
  explicit TiledGrid(double resolution_m = 0.05);

  double resolution() const { return resolution_; }
  int WorldToCell(double v) const { return static_cast<int>(std::floor(v * inv_resolution_)); }
  double CellCenter(int i) const { return (i + 0.5) * resolution_; }

  // Read-only access; cells outside any tile read as the empty cell.
  const Cell& At(int ix, int iy) const {
    const int tx = (ix >> kTileShift) - tile_x0_;
    const int ty = (iy >> kTileShift) - tile_y0_;
    if (static_cast<unsigned>(tx) >= static_cast<unsigned>(tiles_w_) ||
        static_cast<unsigned>(ty) >= static_cast<unsigned>(tiles_h_)) {
      return kEmptyCell;
    }
    const Tile* t = tiles_[ty * tiles_w_ + tx].get();
    return t ? t->at(ix & kTileMask, iy & kTileMask) : kEmptyCell;
  }

  // Writable access: grows the grid if needed, allocates a missing tile, and copies the
  // tile first if another grid shares it (copy-on-write).
  Cell& MutableAt(int ix, int iy) { return MutableTile(ix >> kTileShift, iy >> kTileShift)
                                        ->mutable_at(ix & kTileMask, iy & kTileMask); }
  // The tile with tile coordinates (tx, ty), made exclusive to this grid.
  Tile* MutableTile(int tx, int ty);

  // Ensures tiles cover the cell box [ix0, ix1] x [iy0, iy1] (index space only).
  void Reserve(int ix0, int iy0, int ix1, int iy1);

  // Tile grid geometry: tiles (tile_x0 + i, tile_y0 + j) for i < tiles_w, j < tiles_h.
  int tile_x0() const { return tile_x0_; }
  int tile_y0() const { return tile_y0_; }
  int tiles_w() const { return tiles_w_; }
  int tiles_h() const { return tiles_h_; }
  const std::shared_ptr<Tile>& tile_slot(int i, int j) const { return tiles_[j * tiles_w_ + i]; }
  // Sets the tile geometry of an empty grid exactly (no growth margin). Throws
  // std::logic_error if the grid already has slots.
  void InitGeometry(int tile_x0, int tile_y0, int tiles_w, int tiles_h);
  // Replaces a slot (used when rebuilding a grid from serialised tiles).
  void SetTile(int tx, int ty, std::shared_ptr<Tile> tile);

  // Number of allocated tiles, and how many of them are shared with another holder.
  int AllocatedTiles() const;
  int SharedTiles() const;

  // The hash of every slot, row-major over tiles_w x tiles_h (0 = no tile).
  std::vector<uint64_t> TileHashes() const;

  // Occupancy estimate of a cell: hits/visits, or -1 when never visited.
  static double Occupancy(const Cell& c) {
    return c.visits == 0 ? -1.0 : static_cast<double>(c.hits) / c.visits;
  }

  // MRPT export. MRPT stores the probability of a cell being FREE, so a cell with
  // occupancy p becomes 1 - p; never-visited cells stay 0.5 (unknown). The extent is the
  // bounding box of the allocated tiles.
  void ExportTo(mrpt::maps::COccupancyGridMap2D* out) const;

 private:
  static const Cell kEmptyCell;
  void Grow(int tx0, int ty0, int tx1, int ty1);

  double resolution_;
  double inv_resolution_;
  int tile_x0_ = 0, tile_y0_ = 0, tiles_w_ = 0, tiles_h_ = 0;
  std::vector<std::shared_ptr<Tile>> tiles_;
};

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_TILED_GRID_H_
