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

// Builds the extruded tree directly, node by node: an aligned cube whose footprint is
// all occupied (or all free) grid cells and whose height lies inside the column becomes
// one (pruned) leaf; a cube touching no known cell is left out; anything else is split.
// That costs O(nodes) instead of one setNodeValue() per voxel (a 40 m x 40 m map,
// 2 m high, is 25 million voxels: 20 s the simple way). A subclass, because an empty
// OcTree's root can only be created from inside.
class ExtrudedTree : public octomap::OcTree {
 public:
  using octomap::OcTree::OcTree;

  // Cell (cx, cy) has key (kx0 + cx, ky0 + cy); layers have keys [kz0, kz0 + layers).
  void Build(const mrpt::maps::COccupancyGridMap2D& grid, int kx0, int ky0, int kz0, int layers) {
    w_ = static_cast<int>(grid.getSizeX());
    h_ = static_cast<int>(grid.getSizeY());
    kx0_ = kx0;
    ky0_ = ky0;
    kz0_ = kz0;
    kz1_ = kz0 + layers;
    // Summed-area tables of occupied and free cells: sat[(y) * (w+1) + x] counts cells
    // with cx < x and cy < y.
    occ_.assign(size_t(w_ + 1) * (h_ + 1), 0);
    free_.assign(occ_.size(), 0);
    for (int cy = 0; cy < h_; ++cy)
      for (int cx = 0; cx < w_; ++cx) {
        const CellClass c = ClassifyCell(grid.getCell(cx, cy));
        const size_t i = size_t(cy + 1) * (w_ + 1) + cx + 1;
        const size_t up = size_t(cy) * (w_ + 1) + cx + 1, left = i - 1, diag = up - 1;
        occ_[i] = occ_[up] + occ_[left] - occ_[diag] + (c == CellClass::kOccupied);
        free_[i] = free_[up] + free_[left] - free_[diag] + (c == CellClass::kFree);
      }
    occ_value_ = getClampingThresMaxLog();
    free_value_ = getClampingThresMinLog();
    clear();
    root = new octomap::OcTreeNode();
    tree_size = 1;
    if (!Fill(root, 0, 0, 0, 0)) {
      clear();  // nothing known
      return;
    }
    updateInnerOccupancy();
  }

 private:
  int64_t Count(const std::vector<int64_t>& sat, int x0, int y0, int x1, int y1) const {
    auto at = [&](int x, int y) { return sat[size_t(y) * (w_ + 1) + x]; };
    return at(x1, y1) - at(x0, y1) - at(x1, y0) + at(x0, y0);
  }

  // Fills `node`, the cube at `depth` with smallest keys (bx, by, bz). Returns false
  // when the cube holds no known voxel (the caller then deletes it).
  bool Fill(octomap::OcTreeNode* node, unsigned depth, int bx, int by, int bz) {
    const int size = 1 << (tree_depth - depth);
    if (bz >= kz1_ || bz + size <= kz0_) return false;
    const int x0 = std::max(bx - kx0_, 0), x1 = std::min(bx + size - kx0_, w_);
    const int y0 = std::max(by - ky0_, 0), y1 = std::min(by + size - ky0_, h_);
    if (x0 >= x1 || y0 >= y1) return false;
    const int64_t n_occ = Count(occ_, x0, y0, x1, y1), n_free = Count(free_, x0, y0, x1, y1);
    if (n_occ + n_free == 0) return false;
    const int64_t area = int64_t(size) * size;
    const bool z_inside = bz >= kz0_ && bz + size <= kz1_;
    if (z_inside && (n_occ == area || n_free == area)) {
      node->setLogOdds(n_occ == area ? occ_value_ : free_value_);
      return true;
    }
    const int half = size / 2;
    bool any = false;
    for (unsigned i = 0; i < 8; ++i) {
      octomap::OcTreeNode* child = createNodeChild(node, i);
      if (Fill(child, depth + 1, bx + ((i & 1) ? half : 0), by + ((i & 2) ? half : 0),
               bz + ((i & 4) ? half : 0))) {
        any = true;
      } else {
        deleteNodeChild(node, i);
      }
    }
    return any;
  }

  int w_ = 0, h_ = 0, kx0_ = 0, ky0_ = 0, kz0_ = 0, kz1_ = 0;
  std::vector<int64_t> occ_, free_;
  float occ_value_ = 0.f, free_value_ = 0.f;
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
  ExtrudedTree tree(res);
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
  tree.Build(grid, kx0, ky0, kz0, layers);
  const std::string tmp = path + ".tmp";
  if (!tree.writeBinary(tmp)) {
    std::remove(tmp.c_str());
    throw std::runtime_error(path + ": cannot write octomap");
  }
  CommitFile(tmp, path);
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
