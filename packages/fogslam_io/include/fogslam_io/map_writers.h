#ifndef FOGSLAM_IO_MAP_WRITERS_H_
#define FOGSLAM_IO_MAP_WRITERS_H_

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <string>
#include <vector>

#include "fogslam_io/types.h"

namespace fogslam_io {

// How a grid cell is classified by every writer here. NB: MRPT's
// COccupancyGridMap2D::getCell() returns the probability that the cell is FREE (1 free,
// 0 occupied, 0.5 unobserved: a ray passes cells above its threshold, and inserting a
// scan raises the cells along each beam). With occupancy p = 1 - getCell(), the rule is
// map_server's own when it loads the PGM back: p > kOccupiedThresh occupied,
// p < kFreeThresh free, anything else unknown.
constexpr double kOccupiedThresh = 0.65;
constexpr double kFreeThresh = 0.196;
enum class CellClass { kFree, kUnknown, kOccupied };
CellClass ClassifyCell(float mrpt_cell_value);

// Writes `stem`.pgm and `stem`.yaml in map_server format (trinary: occupied 0, free 254,
// unknown 205; occupied_thresh 0.65, free_thresh 0.196, negate 0). Row 0 of the image
// is the grid's top row (largest y); origin is the grid's (x_min, y_min, 0); `image`
// names the PGM relative to the YAML. Files are written to a temporary name and
// renamed, so nothing half-written is left on failure.
// Throws std::runtime_error naming the file on failure.
void WriteMapPgmYaml(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& stem);

// Writes an OctoMap .bt: every known cell of the grid becomes a column of voxels from
// z = 0 to `height_m` (occupied cells occupied, free cells free, unknown cells left
// out), at the grid resolution. The column has max(1, round(height_m / resolution))
// voxels. Written to a temporary name and renamed. Throws std::runtime_error naming the
// file on failure, std::invalid_argument when height_m <= 0 or not finite.
void WriteOctomapBt(const mrpt::maps::COccupancyGridMap2D& grid, const std::string& path,
                    double height_m = 2.0);

// A trajectory row: one processed scan.
struct TrajectoryRow {
  double ipc_timestamp = 0.0;
  Pose2D pose;
};

// Writes "ipc_timestamp x y theta" lines (%.6f timestamp, %.6f poses), temp + rename.
// Throws std::runtime_error naming the file on failure, std::invalid_argument on a
// non-finite value.
void WriteTrajectory(const std::vector<TrajectoryRow>& rows, const std::string& path);

// Reads what WriteTrajectory writes (also ground-truth files of the same format).
// Blank lines and lines starting with '#' are skipped. Throws LogError (file, line,
// what) on a malformed line or when the file cannot be opened.
std::vector<TrajectoryRow> ReadTrajectory(const std::string& path);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_MAP_WRITERS_H_
