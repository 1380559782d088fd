#include "fogslam_io/map_merge.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "fogslam_io/geometry.h"
#include "fogslam_io/picture.h"

namespace fogslam_io {
namespace {

// An observed cell's occupancy as log-odds, bounded so that a certain cell does not make
// the sum infinite; 0 for an unobserved one.
double LogOdds(float free_probability) {
  const double p = std::clamp(1.0 - static_cast<double>(free_probability), 1e-3, 1.0 - 1e-3);
  return std::log(p / (1.0 - p));
}

void Check(const std::vector<PlacedGrid>& grids) {
  if (grids.empty()) throw std::invalid_argument("MergeGrids: no grids");
  for (size_t i = 0; i < grids.size(); ++i) {
    const PlacedGrid& g = grids[i];
    const std::string which = "MergeGrids: grid " + std::to_string(i);
    if (g.grid == nullptr || g.grid->getSizeX() == 0 || g.grid->getSizeY() == 0)
      throw std::invalid_argument(which + " is null or empty");
    if (!std::isfinite(g.pose.x) || !std::isfinite(g.pose.y) || !std::isfinite(g.pose.theta))
      throw std::invalid_argument(which + ": its pose is not finite");
  }
}

}  // namespace

void MergeGrids(const std::vector<PlacedGrid>& grids, mrpt::maps::COccupancyGridMap2D* out) {
  Check(grids);
  const double res = grids[0].grid->getResolution();
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const PlacedGrid& g : grids) {
    for (const double x : {g.grid->getXMin(), g.grid->getXMax()})
      for (const double y : {g.grid->getYMin(), g.grid->getYMax()}) {
        const Pose2D c = Compose(g.pose, {x, y, 0.0});
        x0 = std::min(x0, c.x);
        x1 = std::max(x1, c.x);
        y0 = std::min(y0, c.y);
        y1 = std::max(y1, c.y);
      }
  }
  out->setSize(static_cast<float>(x0), static_cast<float>(x1), static_cast<float>(y0),
               static_cast<float>(y1), static_cast<float>(res), 0.5f);
  std::vector<Pose2D> to_grid;
  for (const PlacedGrid& g : grids) to_grid.push_back(Inverse(g.pose));
  const int w = static_cast<int>(out->getSizeX()), h = static_cast<int>(out->getSizeY());
  for (int cy = 0; cy < h; ++cy)
    for (int cx = 0; cx < w; ++cx) {
      const Pose2D p{out->idx2x(cx), out->idx2y(cy), 0.0};
      double l = 0.0;
      bool seen = false;
      for (size_t i = 0; i < grids.size(); ++i) {
        const mrpt::maps::COccupancyGridMap2D& g = *grids[i].grid;
        const Pose2D q = Compose(to_grid[i], p);
        const int gx = g.x2idx(q.x), gy = g.y2idx(q.y);
        if (gx < 0 || gy < 0 || gx >= static_cast<int>(g.getSizeX()) ||
            gy >= static_cast<int>(g.getSizeY()))
          continue;
        const float v = g.getCell(gx, gy);
        if (v == 0.5f) continue;
        l += LogOdds(v);
        seen = true;
      }
      if (seen) out->setCell(cx, cy, static_cast<float>(1.0 / (1.0 + std::exp(l))));
    }
}

Pose2D MapFramePose(const Pose2D& start, const Pose2D& first) {
  return Compose(start, Inverse(first));
}

std::vector<std::vector<TrajectoryRow>> PlacedTrajectories(const std::vector<PlacedGrid>& grids) {
  std::vector<std::vector<TrajectoryRow>> out;
  for (const PlacedGrid& g : grids) {
    std::vector<TrajectoryRow> rows;
    for (const TrajectoryRow& r : g.trajectory)
      rows.push_back({r.ipc_timestamp, Compose(g.pose, r.pose)});
    out.push_back(std::move(rows));
  }
  return out;
}

void WriteMergedMap(const std::vector<PlacedGrid>& grids, const std::string& stem) {
  mrpt::maps::COccupancyGridMap2D merged;
  MergeGrids(grids, &merged);
  WriteMapPgmYaml(merged, stem);
  WriteOctomapBt(merged, stem + ".bt");
  WriteMapPngTrajectories(merged, PlacedTrajectories(grids), stem + ".png");
}

}  // namespace fogslam_io
