#ifndef FOGSLAM_RBPF_SCAN_MATCHER_H_
#define FOGSLAM_RBPF_SCAN_MATCHER_H_

#include <cstdint>
#include <vector>

#include "fogslam_io/types.h"
#include "fogslam_rbpf/options.h"
#include "fogslam_rbpf/tiled_grid.h"

namespace fogslam_rbpf {

using fogslam_io::Pose2D;

// A scan reduced to what matching and insertion need, in the robot base frame.
// Prepared once per scan and shared (read-only) by every particle.
struct PreparedScan {
  struct Beam {
    double ex, ey;           // endpoint (clipped to the usable range), base frame
    double fx, fy;           // a point one cell before the endpoint along the beam
    bool hit;                // a real return within the usable range
    bool use_in_match;       // a hit not skipped by beam_skip (hill climbing's score)
    bool use_in_likelihood;  // a hit not skipped by likelihood_beam_skip
  };
  Pose2D laser_offset;  // laser origin in the base frame
  std::vector<Beam> beams;
  // Centroid of the matching endpoints, base frame: the matcher also rotates about it,
  // which a far wall constrains independently of a lateral shift.
  double centroid_x = 0.0, centroid_y = 0.0;
  double timestamp = 0.0;
};

// Builds a PreparedScan (drops beams that are neither hits nor clearing beams).
PreparedScan PrepareScan(const fogslam_io::LaserScan& scan, const FilterOptions& options);

// A memo of the matcher's map reads for one particle's step: one scan against one map
// that does not change meanwhile (hill climbing, the proposal's poses and the weight read
// the same cells dozens of times). For every beam it keeps an 8 x 8-cell window of the map
// around the beam's latest endpoint, each cell's occupied-mean position prepared on first
// use; an endpoint whose kernel leaves the window moves the window there. The functions
// below give the same values, bit for bit, with or without it. Reset() it before each use
// with another scan or after the map was written. Not thread-safe: one per thread.
class MatchWindows {
 public:
  // Forgets every window and sizes itself for `scan`'s beams.
  void Reset(const PreparedScan& scan);

  // While set, the windows stay where they are and a read outside one goes to the map
  // (hill climbing's rotations: far endpoints move far, once, and would only evict cells
  // the next translations read again).
  bool hold = false;

  // Internal to the matcher.
  struct Window {
    int x0 = 0, y0 = 0;  // the window's lowest cell; valid == 0: not placed yet
    uint64_t valid = 0;  // bit (8 * row + column): px/py of that cell prepared
    double p[64][2];     // occupied: (cell + 0.5) + mean offset, cells; free: (+inf, 0)
  };
  Window* ForBeam(size_t beam) {
    return beam < slot_.size() && slot_[beam] >= 0 ? &windows_[slot_[beam]] : nullptr;
  }

 private:
  std::vector<int> slot_;  // beam index -> window (or -1: the beam is never read)
  std::vector<Window> windows_;
};

// GMapping's score and likelihood of a scan at `pose` in `map` (the likelihood over
// the use_in_likelihood beams, the score over the use_in_match beams; EvaluateScan,
// which gives both, uses the likelihood's beams for both): for every such beam, the nearest
// occupied cell mean within the kernel whose cell one step back along the beam is not occupied;
// score += exp(-d^2/score_sigma), log_likelihood += -d^2/likelihood_sigma (or
// null_likelihood/likelihood_sigma when none is found).
struct ScanFit {
  double score = 0.0;
  double log_likelihood = 0.0;
  int matched_beams = 0;
};
ScanFit EvaluateScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                     const FilterOptions& options, MatchWindows* windows = nullptr);

// The score alone (what hill climbing maximises) and the log-likelihood alone (what the
// proposal and the weights use); each equals the matching field of EvaluateScan.
double ScoreScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                 const FilterOptions& options, MatchWindows* windows = nullptr);
double ScanLogLikelihood(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                         const FilterOptions& options, MatchWindows* windows = nullptr);

// Hill climbing from `start` (GMapping's optimiser: six moves, step halving after
// each non-improving round, match_refinements halvings), plus two rotations about the
// scan centroid, which follow the valley where heading and lateral offset trade off. Returns the
// best pose and its fit in *fit.
Pose2D MatchScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& start,
                 const FilterOptions& options, ScanFit* fit, MatchWindows* windows = nullptr);

// MatchScan from `start`; when its score is below wide_match_score_fraction times the
// number of matching beams, also the wide search of FilterOptions (a grid of starts
// around `start`, hill climbing from the best few). Returns the best-scoring match
// (ties: the plain match, then the earlier start). Deterministic: a function of its
// arguments only.
Pose2D MatchScanWide(const TiledGrid& map, const PreparedScan& scan, const Pose2D& start,
                     const FilterOptions& options, ScanFit* fit, MatchWindows* windows = nullptr);

// The loop-closure search of FilterOptions (loop_search_*) around `center`, whatever
// loop_search_linear_m is: the coarse-grid search, a finer grid (steps of a quarter coarse
// cell and half a heading step) around each of the best loop_search_candidates distinct
// coarse poses, hill climbing from the best of each, and the best climb by ScoreScan.
// Returns that pose, its fit in *fit and its ScoreScan in *score (center itself when no
// hit is within loop_search_max_range_m). Deterministic: a function of its arguments.
Pose2D SearchLoopClosure(const TiledGrid& map, const PreparedScan& scan, const Pose2D& center,
                         const FilterOptions& options, ScanFit* fit, double* score);

// Inserts the scan seen from `pose` into the map (GMapping's counting model: cells
// along each beam are visited, the endpoint cell of a hit is hit).
void InsertScan(const PreparedScan& scan, const Pose2D& pose, TiledGrid* map);

}  // namespace fogslam_rbpf

#endif  // FOGSLAM_RBPF_SCAN_MATCHER_H_
