#include "fogslam_io/map_writers.h"

#include <octomap/OcTree.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "fogslam_io/file_util.h"
#include "fogslam_io/log_reader.h"

namespace fogslam_io {

CellClass ClassifyCell(float mrpt_cell_value) {
  const double p = 1.0 - mrpt_cell_value;  // occupancy probability
  if (p > kOccupiedThresh) return CellClass::kOccupied;
  if (p < kFreeThresh) return CellClass::kFree;
  return CellClass::kUnknown;
}

void WriteMapPgmYaml(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& stem) {
  const unsigned w = grid.getSizeX(), h = grid.getSizeY();
  if (w == 0 || h == 0) throw std::runtime_error(stem + ".pgm: the grid is empty");
  std::string pgm =
      "P5\n# fogslam occupancy grid\n" + std::to_string(w) + " " + std::to_string(h) + "\n255\n";
  const size_t header = pgm.size();
  pgm.resize(header + size_t{w} * h);
  for (unsigned row = 0; row < h; ++row) {
    const unsigned cy = h - 1 - row;  // image row 0 is the top of the map
    for (unsigned cx = 0; cx < w; ++cx) {
      uint8_t v = 205;
      switch (ClassifyCell(grid.getCell(cx, cy))) {
        case CellClass::kOccupied:
          v = 0;
          break;
        case CellClass::kFree:
          v = 254;
          break;
        case CellClass::kUnknown:
          v = 205;
          break;
      }
      pgm[header + size_t{row} * w + cx] = static_cast<char>(v);
    }
  }
  const std::string pgm_path = stem + ".pgm", yaml_path = stem + ".yaml";
  char buf[512];
  std::snprintf(buf, sizeof(buf),
                "image: %s\nresolution: %.6f\norigin: [%.6f, %.6f, 0.0]\nnegate: 0\n"
                "occupied_thresh: %.3f\nfree_thresh: %.3f\n",
                std::filesystem::path(pgm_path).filename().c_str(), grid.getResolution(),
                grid.getXMin(), grid.getYMin(), kOccupiedThresh, kFreeThresh);
  const std::string pgm_tmp = WriteTemp(pgm_path, pgm);
  std::string yaml_tmp;
  try {
    yaml_tmp = WriteTemp(yaml_path, buf);
  } catch (...) {
    std::remove(pgm_tmp.c_str());
    throw;
  }
  try {
    CommitFile(pgm_tmp, pgm_path);
  } catch (...) {
    std::remove(yaml_tmp.c_str());
    throw;
  }
  CommitFile(yaml_tmp, yaml_path);
}

namespace {

// Writes the extruded tree's .bt file straight from the grid, without building an
// OcTree: octomap's binary format is the pruned tree depth first, two bytes per inner
// node (two bits per child: 00 none, 01 occupied leaf, 10 free leaf, 11 inner). A cube
// whose footprint is all occupied (or all free) grid cells and whose height lies inside
// the column is one leaf; a cube touching no known cell is left out; anything else is
// inner. The footprints come from a pyramid of aligned squares (one byte per square:
// which classes it holds), 4/3 byte per grid cell in all; the output is the tree's
// 2 bytes per inner node. Equal, byte for byte, to OcTree::writeBinary of the tree built
// voxel by voxel (writers_test).
class ExtrudedTreeWriter {
 public:
  static constexpr uint8_t kOcc = 1, kFree = 2, kUnknown = 4;

  // Cell (cx, cy) has key (kx0 + cx, ky0 + cy); layers have keys [kz0, kz0 + layers).
  ExtrudedTreeWriter(const mrpt::maps::COccupancyGridMap2D& grid, unsigned tree_depth, int kx0,
                     int ky0, int kz0, int layers)
      : depth_(tree_depth), kz0_(kz0), kz1_(kz0 + layers) {
    Level base;
    base.x0 = kx0;
    base.y0 = ky0;
    base.w = static_cast<int>(grid.getSizeX());
    base.h = static_cast<int>(grid.getSizeY());
    base.bits.resize(size_t(base.w) * base.h);
    for (int cy = 0; cy < base.h; ++cy)
      for (int cx = 0; cx < base.w; ++cx) {
        const CellClass c = ClassifyCell(grid.getCell(cx, cy));
        base.bits[size_t(cy) * base.w + cx] = c == CellClass::kOccupied ? kOcc
                                              : c == CellClass::kFree   ? kFree
                                                                        : kUnknown;
      }
    levels_.push_back(std::move(base));
    for (unsigned k = 1; k <= depth_; ++k) {
      const Level& lo = levels_.back();
      Level up;
      up.x0 = lo.x0 >> 1;
      up.y0 = lo.y0 >> 1;
      up.w = ((lo.x0 + lo.w - 1) >> 1) - up.x0 + 1;
      up.h = ((lo.y0 + lo.h - 1) >> 1) - up.y0 + 1;
      up.bits.resize(size_t(up.w) * up.h);
      for (int y = 0; y < up.h; ++y)
        for (int x = 0; x < up.w; ++x) {
          const int X = 2 * (up.x0 + x), Y = 2 * (up.y0 + y);
          up.bits[size_t(y) * up.w + x] =
              lo.At(X, Y) | lo.At(X + 1, Y) | lo.At(X, Y + 1) | lo.At(X + 1, Y + 1);
        }
      levels_.push_back(std::move(up));
    }
  }

  // The tree's node count (the header's "size") and its binary data.
  void Write(uint64_t* nodes, std::string* data) {
    *nodes = 0;
    data->clear();
    if (Classify(0, 0, 0, 0) == 0) return;  // nothing known: an empty tree
    *nodes = 1;  // the root (never a leaf: the grid is checked to fit the tree)
    WriteNode(0, 0, 0, 0, nodes, data);
  }

 private:
  struct Level {
    int x0 = 0, y0 = 0, w = 0, h = 0;  // squares [x0, x0 + w) x [y0, y0 + h) of this size
    std::vector<uint8_t> bits;
    uint8_t At(int x, int y) const {
      x -= x0;
      y -= y0;
      if (x < 0 || y < 0 || x >= w || y >= h) return kUnknown;
      return bits[size_t(y) * w + x];
    }
  };

  // 0: no known voxel, 1: occupied leaf, 2: free leaf, 3: inner. (bx, by, bz): the
  // cube's smallest keys.
  int Classify(unsigned depth, int bx, int by, int bz) const {
    const unsigned k = depth_ - depth;
    const int size = 1 << k;
    if (bz >= kz1_ || bz + size <= kz0_) return 0;
    const uint8_t b = levels_[k].At(bx >> k, by >> k);
    if ((b & (kOcc | kFree)) == 0) return 0;
    if (bz >= kz0_ && bz + size <= kz1_ && (b == kOcc || b == kFree)) return b;
    return 3;
  }

  void WriteNode(unsigned depth, int bx, int by, int bz, uint64_t* nodes, std::string* data) {
    const int half = 1 << (depth_ - depth - 1);
    int kind[8];
    unsigned code = 0;
    for (unsigned i = 0; i < 8; ++i) {
      kind[i] = Classify(depth + 1, bx + ((i & 1) ? half : 0), by + ((i & 2) ? half : 0),
                         bz + ((i & 4) ? half : 0));
      // octomap's bit order: bit 2i set = free, bit 2i+1 set = occupied, both = inner.
      static constexpr unsigned kBits[4] = {0, 2, 1, 3};
      code |= kBits[kind[i]] << (2 * i);
      *nodes += kind[i] != 0;
    }
    data->push_back(static_cast<char>(code & 0xff));
    data->push_back(static_cast<char>(code >> 8));
    for (unsigned i = 0; i < 8; ++i)
      if (kind[i] == 3)
        WriteNode(depth + 1, bx + ((i & 1) ? half : 0), by + ((i & 2) ? half : 0),
                  bz + ((i & 4) ? half : 0), nodes, data);
  }

  unsigned depth_;
  int kz0_, kz1_;
  std::vector<Level> levels_;  // levels_[k]: squares of 2^k cells
};

}  // namespace

void WriteOctomapBt(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& path,
                    double height_m) {
  if (!(height_m > 0.0) || !std::isfinite(height_m))
    throw std::invalid_argument(path + ": octomap height must be > 0 m, got " +
                                std::to_string(height_m));
  const double res = grid.getResolution();
  const int w = static_cast<int>(grid.getSizeX()), h = static_cast<int>(grid.getSizeY());
  if (w == 0 || h == 0) throw std::runtime_error(path + ": the grid is empty");
  const int layers = std::max(1, static_cast<int>(std::lround(height_m / res)));
  // An empty tree of the resolution: its key arithmetic and its file header.
  octomap::OcTree tree(res);
  const int kx0 = tree.coordToKey(grid.idx2x(0)), ky0 = tree.coordToKey(grid.idx2y(0));
  const int kz0 = tree.coordToKey(0.5 * res);
  const int max_key = 1 << tree.getTreeDepth();
  // Grid cells must map to consecutive voxel keys (same resolution, no rounding slip)
  // and the map must fit in the tree (±1638 m at 0.05 m).
  if (kx0 < 0 || ky0 < 0 || kx0 + w > max_key || ky0 + h > max_key || kz0 + layers > max_key ||
      tree.coordToKey(grid.idx2x(w - 1)) != kx0 + w - 1 ||
      tree.coordToKey(grid.idx2y(h - 1)) != ky0 + h - 1 ||
      tree.coordToKey((layers - 0.5) * res) != kz0 + layers - 1)
    throw std::runtime_error(path + ": the grid does not fit an octree of its resolution");
  uint64_t nodes = 0;
  std::string data;
  {
    ExtrudedTreeWriter writer(grid, tree.getTreeDepth(), kx0, ky0, kz0, layers);
    writer.Write(&nodes, &data);
  }
  // octomap's own header for an empty tree, with the node count put in.
  std::ostringstream header_stream;
  if (!tree.writeBinaryConst(header_stream))
    throw std::runtime_error(path + ": cannot write octomap header");
  std::string header = header_stream.str();
  const size_t at = header.find("\nsize 0\n");
  if (at == std::string::npos || header.size() < 5 ||
      header.compare(header.size() - 5, 5, "data\n") != 0)
    throw std::runtime_error(path + ": unexpected octomap header layout");
  header.replace(at, 8, "\nsize " + std::to_string(nodes) + "\n");
  header += data;
  CommitFile(WriteTemp(path, header), path);
}

void WriteTrajectory(const std::vector<TrajectoryRow>& rows, const std::string& path) {
  std::string out;
  out.reserve(rows.size() * 56);
  char buf[160];
  for (const auto& r : rows) {
    if (!std::isfinite(r.ipc_timestamp) || !std::isfinite(r.pose.x) || !std::isfinite(r.pose.y) ||
        !std::isfinite(r.pose.theta))
      throw std::invalid_argument(path + ": non-finite trajectory value at timestamp " +
                                  std::to_string(r.ipc_timestamp));
    std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f %.6f\n", r.ipc_timestamp, r.pose.x, r.pose.y,
                  r.pose.theta);
    out += buf;
  }
  CommitFile(WriteTemp(path, out), path);
}

std::vector<TrajectoryRow> ReadTrajectory(const std::string& path) {
  std::vector<TrajectoryRow> rows;
  ForEachNumberRow(path, "trajectory file", 4, "ipc_timestamp x y theta",
                   [&](long, const double* v) {
                     rows.push_back({v[0], {v[1], v[2], v[3]}});
                   });
  return rows;
}

}  // namespace fogslam_io
