#include "fogslam_io/map_writers.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <octomap/OcTree.h>

#include "fogslam_io/log_reader.h"

namespace fogslam_io {
namespace {

std::runtime_error IoError(const std::string& path, const std::string& what) {
  return std::runtime_error(path + ": " + what + (errno ? std::string(" (") + std::strerror(errno) + ")" : ""));
}

// Renames `from` to `to`, removing `from` when that fails.
void CommitFile(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) {
    std::filesystem::remove(from, ec);
    throw std::runtime_error(to + ": cannot rename temporary file into place");
  }
}

// Writes `data` to `path`.tmp; returns the temporary name. Removes it on failure.
std::string WriteTemp(const std::string& path, const std::string& data) {
  const std::string tmp = path + ".tmp";
  errno = 0;
  FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) throw IoError(path, "cannot open for writing");
  const bool ok = std::fwrite(data.data(), 1, data.size(), f) == data.size();
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) {
    std::remove(tmp.c_str());
    throw IoError(path, "write failed");
  }
  return tmp;
}

}  // namespace

CellClass ClassifyCell(float mrpt_cell_value) {
  const double p = 1.0 - mrpt_cell_value;  // occupancy probability
  if (p > kOccupiedThresh) return CellClass::kOccupied;
  if (p < kFreeThresh) return CellClass::kFree;
  return CellClass::kUnknown;
}

void WriteMapPgmYaml(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& stem) {
  const unsigned w = grid.getSizeX(), h = grid.getSizeY();
  if (w == 0 || h == 0) throw std::runtime_error(stem + ".pgm: the grid is empty");
  std::string pgm = "P5\n# fogslam occupancy grid\n" + std::to_string(w) + " " +
                    std::to_string(h) + "\n255\n";
  const size_t header = pgm.size();
  pgm.resize(header + size_t{w} * h);
  for (unsigned row = 0; row < h; ++row) {
    const unsigned cy = h - 1 - row;  // image row 0 is the top of the map
    for (unsigned cx = 0; cx < w; ++cx) {
      uint8_t v = 205;
      switch (ClassifyCell(grid.getCell(cx, cy))) {
        case CellClass::kOccupied: v = 0; break;
        case CellClass::kFree: v = 254; break;
        case CellClass::kUnknown: v = 205; break;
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

void WriteOctomapBt(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& path,
                    double height_m) {
  if (!(height_m > 0.0) || !std::isfinite(height_m))
    throw std::invalid_argument(path + ": octomap height must be > 0 m, got " +
                                std::to_string(height_m));
  const double res = grid.getResolution();
  if (grid.getSizeX() == 0 || grid.getSizeY() == 0)
    throw std::runtime_error(path + ": the grid is empty");
  const int layers = std::max(1, static_cast<int>(std::lround(height_m / res)));
  octomap::OcTree tree(res);
  const float occ = tree.getClampingThresMaxLog(), fre = tree.getClampingThresMinLog();
  for (unsigned cy = 0; cy < grid.getSizeY(); ++cy) {
    const double y = grid.idx2y(cy);
    for (unsigned cx = 0; cx < grid.getSizeX(); ++cx) {
      const CellClass c = ClassifyCell(grid.getCell(cx, cy));
      if (c == CellClass::kUnknown) continue;
      const double x = grid.idx2x(cx);
      const float value = c == CellClass::kOccupied ? occ : fre;
      for (int k = 0; k < layers; ++k) tree.setNodeValue(x, y, (k + 0.5) * res, value, true);
    }
  }
  tree.updateInnerOccupancy();
  tree.prune();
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
    if (!std::isfinite(r.ipc_timestamp) || !std::isfinite(r.pose.x) ||
        !std::isfinite(r.pose.y) || !std::isfinite(r.pose.theta))
      throw std::invalid_argument(path + ": non-finite trajectory value at timestamp " +
                                  std::to_string(r.ipc_timestamp));
    std::snprintf(buf, sizeof(buf), "%.6f %.6f %.6f %.6f\n", r.ipc_timestamp, r.pose.x,
                  r.pose.y, r.pose.theta);
    out += buf;
  }
  CommitFile(WriteTemp(path, out), path);
}

std::vector<TrajectoryRow> ReadTrajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw LogError(path, 0, "cannot open trajectory file");
  std::vector<TrajectoryRow> rows;
  std::string line;
  long line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    double v[4];
    const char* p = line.c_str();
    for (int i = 0; i < 4; ++i) {
      char* end = nullptr;
      errno = 0;
      v[i] = std::strtod(p, &end);
      if (end == p || errno == ERANGE || !std::isfinite(v[i]))
        throw LogError(path, line_no,
                       "expected 4 numbers 'ipc_timestamp x y theta', field " +
                           std::to_string(i + 1) + " is missing or not a finite number");
      p = end;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r') ++p;
    if (*p != '\0')
      throw LogError(path, line_no, "trailing text after 'ipc_timestamp x y theta'");
    rows.push_back({v[0], {v[1], v[2], v[3]}});
  }
  if (in.bad()) throw LogError(path, line_no, "read error");
  return rows;
}

}  // namespace fogslam_io
