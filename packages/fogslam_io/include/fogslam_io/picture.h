#ifndef FOGSLAM_IO_PICTURE_H_
#define FOGSLAM_IO_PICTURE_H_

#include <mrpt/maps/COccupancyGridMap2D.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fogslam_io/evaluator.h"
#include "fogslam_io/map_writers.h"

// PNG pictures of runs: the map with its trajectory, the relation errors on the map, and
// error-over-time plots. Encoded by mrpt::img::CImage (OpenCV's PNG codec, libpng). Every
// writer needs a path ending in ".png", writes a temporary file beside it and renames it
// into place, so `path` is either the whole picture or untouched; failures throw
// std::runtime_error naming the file.

namespace fogslam_io {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
};

// map.png's colours: the cells as map.pgm has them (grey levels 0 / 254 / 205 on all
// three channels), the trajectory in a colour no cell has.
constexpr Rgb kOccupiedRgb{0, 0, 0};
constexpr Rgb kFreeRgb{254, 254, 254};
constexpr Rgb kUnknownRgb{205, 205, 205};
constexpr Rgb kTrajectoryRgb{230, 30, 30};

// The best particle's map and trajectory as one picture: one pixel per grid cell, row 0
// the top of the map (largest y), as in map.pgm; the trajectory's positions joined by
// one-pixel lines in kTrajectoryRgb (the parts outside the grid are clipped).
void WriteMapPng(const mrpt::maps::COccupancyGridMap2D& grid,
                 const std::vector<TrajectoryRow>& trajectory, const std::string& path);
// The same with several trajectories (several robots' on their merged map), each its own
// line.
void WriteMapPngTrajectories(const mrpt::maps::COccupancyGridMap2D& grid,
                 const std::vector<std::vector<TrajectoryRow>>& trajectories,
                 const std::string& path);

// A map as map.pgm + map.yaml describe it (map_server format, as WriteMapPgmYaml writes
// it): the PGM's grey levels and where its pixels lie.
struct MapImage {
  int width = 0, height = 0;
  std::vector<uint8_t> grey;  // row-major, row 0 the top of the map
  double resolution_m = 0.0;
  double origin_x_m = 0.0, origin_y_m = 0.0;  // the bottom-left pixel's corner
};
// Reads `yaml_path` (image, resolution, origin) and the binary PGM (P5, maxval 255) it
// names, relative to the YAML's folder. Throws LogError naming the file and what is wrong.
MapImage ReadMapYaml(const std::string& yaml_path);

// The colour of an error `value` on a scale from 0 (green) through yellow to `scale_max`
// and beyond (red).
Rgb ErrorColour(double value, double scale_max);

// The relation errors on the map: the trajectory (processed scans, thin, grey-blue), then
// every relation as a line from its pose a to its pose b (the poses the evaluation used)
// coloured by its translational error with ErrorColour, the scale ending at the 95th
// percentile of the errors (at least 1 mm). Relations are drawn in increasing error, so
// the worst stay visible. One pixel per map cell, and beneath the map a white strip of
// kLegendStripPx rows with the colour scale.
constexpr int kLegendStripPx = 16;
void WriteRelationErrorPng(const MapImage& map, const EvalResult& result, const std::string& path);

// One panel of a plot: y against x, drawn as points joined by lines in x order.
struct PlotPanel {
  std::string y_label;  // with its unit, e.g. "translational error (m)"
  std::vector<double> x, y;
};
// Panels stacked above each other, sharing the x axis (`x_label`, with its unit) and the
// x range; each panel's y axis runs from 0 to its largest value; `title` on top.
// Throws std::invalid_argument when a panel's x and y differ in length or all are empty.
void WritePlotPng(const std::string& title, const std::string& x_label,
                  const std::vector<PlotPanel>& panels, const std::string& path);

// `fogslam eval --plot`: the translational (m) and rotational (deg) error of every
// relation against its t_a, in seconds since the log's first scan; `title` names the log.
void WriteRelationErrorPlot(const EvalResult& result, const std::string& title,
                            const std::string& path);

}  // namespace fogslam_io

#endif  // FOGSLAM_IO_PICTURE_H_
