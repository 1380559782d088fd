#ifndef FOGSLAM_IO_MAP_WRITERS_H_
#define FOGSLAM_IO_MAP_WRITERS_H_

#include <string>
#include <vector>

#include <mrpt/maps/COccupancyGridMap2D.h>

#include "fogslam_io/types.h"

namespace fogslam_io {

// Writes `stem`.pgm and `stem`.yaml in map_server format (trinary: occupied 0, free 254,
// unknown 205; occupied_thresh 0.65, free_thresh 0.196, negate 0). Files are written to
// a temporary name and renamed, so nothing half-written is left on failure.
// Throws std::runtime_error naming the file on failure.
void WriteMapPgmYaml(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& stem);

// Writes an OctoMap .bt: every known cell of the grid becomes a column of voxels from
// z = 0 to `height_m` (occupied cells occupied, free cells free), at the grid resolution.
void WriteOctomapBt(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& path,
                    double height_m = 2.0);

// A trajectory row: one processed scan.
struct TrajectoryRow {
  double ipc_timestamp = 0.0;
  Pose2D pose;
};

// Writes "ipc_timestamp x y theta" lines (%.6f timestamp, %.6f poses).
void WriteTrajectory(const std::vector<TrajectoryRow>& rows, const std::string& path);

// Reads what WriteTrajectory writes. Throws LogError on a malformed line.
std::vector<TrajectoryRow> ReadTrajectory(const std::string& path);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_MAP_WRITERS_H_
