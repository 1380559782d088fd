#ifndef FOGSLAM_IO_MAP_MERGE_H_
#define FOGSLAM_IO_MAP_MERGE_H_

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <string>
#include <vector>

#include "fogslam_io/map_writers.h"
#include "fogslam_io/types.h"

namespace fogslam_io {

// One robot's map and where its map frame lies in the common frame. (A filter's map frame
// is its log's odometry frame: its first pose is the odometry of its first scan.)
struct PlacedGrid {
  const mrpt::maps::COccupancyGridMap2D* grid = nullptr;
  Pose2D pose;
  std::vector<TrajectoryRow> trajectory;  // in its own map frame (may be empty)
};

// Several robots' maps as one, in the common frame, at the first grid's resolution: a
// grid covering every placed grid, each of whose cells holds the occupancy of the robots'
// maps at its centre combined as independent evidence (their log-odds summed; each map's
// cell nearest that point; a cell a map never observed, or a point outside it, adds
// nothing). Throws std::invalid_argument when `grids` is empty, a grid is null or empty,
// or a pose is not finite.
void MergeGrids(const std::vector<PlacedGrid>& grids, mrpt::maps::COccupancyGridMap2D* out);

// The pose of a map frame in the common frame from the robot's pose at its first scan in
// both: `start` in the common frame, `first` in its map frame (its trajectory's first
// row): start (+) first^-1.
Pose2D MapFramePose(const Pose2D& start, const Pose2D& first);

// The placed trajectories in the common frame, one per grid.
std::vector<std::vector<TrajectoryRow>> PlacedTrajectories(const std::vector<PlacedGrid>& grids);

// MergeGrids, written as `stem`.pgm + `stem`.yaml, `stem`.bt and `stem`.png (the
// trajectories drawn on it) with the writers of map_writers.h and picture.h.
void WriteMergedMap(const std::vector<PlacedGrid>& grids, const std::string& stem);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_MAP_MERGE_H_
