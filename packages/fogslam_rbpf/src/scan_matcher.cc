#include "fogslam_rbpf/scan_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

namespace fogslam_rbpf {

PreparedScan PrepareScan(const fogslam_io::LaserScan& scan, const FilterOptions& o) {
  PreparedScan p;
  p.laser_offset = scan.laser_offset;
  p.timestamp = scan.ipc_timestamp;
  const double c0 = std::cos(scan.laser_offset.theta), s0 = std::sin(scan.laser_offset.theta);
  int hit_index = 0;
  p.beams.reserve(scan.ranges_m.size());
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    const bool valid = i < scan.valid.size() ? scan.valid[i] != 0 : true;
    double r = scan.ranges_m[i];
    if (!std::isfinite(r) || r <= 0.0) {
      if (!o.no_return_clears) continue;
      r = o.usable_range_m;
    }
    bool hit = valid;
    if (!valid) {
      if (!o.no_return_clears) continue;
      r = o.usable_range_m;
    }
    if (r > o.usable_range_m) {
      r = o.usable_range_m;
      hit = false;
    }
    const double a = scan.angle_min_rad + i * scan.angle_increment_rad;
    const double lx = std::cos(a), ly = std::sin(a);
    // Beam direction and endpoint in the base frame.
    const double dx = c0 * lx - s0 * ly, dy = s0 * lx + c0 * ly;
    PreparedScan::Beam b;
    b.ex = scan.laser_offset.x + r * dx;
    b.ey = scan.laser_offset.y + r * dy;
    b.fx = b.ex - o.resolution_m * dx;
    b.fy = b.ey - o.resolution_m * dy;
    b.hit = hit;
    b.use_in_match = false;
    b.use_in_likelihood = false;
    if (hit) {
      b.use_in_match = (hit_index % (o.beam_skip + 1)) == 0;
      b.use_in_likelihood = (hit_index % (o.likelihood_beam_skip + 1)) == 0;
      ++hit_index;
    }
    p.beams.push_back(b);
  }
  int n = 0;
  for (const auto& b : p.beams) {
    if (!b.use_in_match) continue;
    p.centroid_x += b.ex;
    p.centroid_y += b.ey;
    ++n;
  }
  if (n > 0) {
    p.centroid_x /= n;
    p.centroid_y /= n;
  }
  return p;
}

namespace {

// exp(-x) for x >= 0, deterministic and cheaper than std::exp: exp(-x) = 2^-n * exp(-r)
// with r in [0, ln 2), exp(-r) by a degree-7 Taylor polynomial (relative error < 2e-7).
inline double FastExpNeg(double x) {
  if (x > 700.0) return 0.0;
  const double kLn2 = 0.6931471805599453;
  const int n = static_cast<int>(x * (1.0 / kLn2));
  const double r = x - n * kLn2;
  double p =
      1.0 -
      r * (1.0 -
           r * (0.5 - r * (1.0 / 6 -
                           r * (1.0 / 24 - r * (1.0 / 120 - r * (1.0 / 720 - r * (1.0 / 5040)))))));
  // Scores see x < ln 2 (n = 0) almost always: skip the libm call (same value).
  return n == 0 ? p : std::ldexp(p, -n);
}

// The nearest occupied cell mean within the kernel around the endpoint (hx, hy);
// returns the squared distance, or a negative value when none is found.
template <bool kCheckFree>
inline double NearestMeanD2(const TiledGrid& map, double hx, double hy, int dfx, int dfy, int k,
                            int thr) {
  const double inv_res = 1.0 / map.resolution();
  // Work in cell units: the cell (i, j) spans [i, i+1) x [j, j+1).
  const double ux = hx * inv_res, uy = hy * inv_res;
  const int ihx = static_cast<int>(std::floor(ux)), ihy = static_cast<int>(std::floor(uy));
  double best = -1.0;
  const int x0 = ihx - k, x1 = ihx + k, y0 = ihy - k, y1 = ihy + k;
  if (!kCheckFree && (x0 >> kTileShift) == (x1 >> kTileShift) &&
      (y0 >> kTileShift) == (y1 >> kTileShift)) {
    // Fast path: the whole kernel lies in one tile.
    const int tx = (x0 >> kTileShift) - map.tile_x0(), ty = (y0 >> kTileShift) - map.tile_y0();
    if (static_cast<unsigned>(tx) >= static_cast<unsigned>(map.tiles_w()) ||
        static_cast<unsigned>(ty) >= static_cast<unsigned>(map.tiles_h())) {
      return -1.0;
    }
    const Tile* t = map.tile_slot(tx, ty).get();
    if (!t) return -1.0;
    for (int cy = y0; cy <= y1; ++cy) {
      const Cell* row = t->cells() + (cy & kTileMask) * kTileSize;
      for (int cx = x0; cx <= x1; ++cx) {
        const Cell& cell = row[cx & kTileMask];
        if (!cell.OccupiedQ(thr)) continue;
        const double mx = cx + 0.5 + cell.MeanX() - ux, my = cy + 0.5 + cell.MeanY() - uy;
        const double d2 = mx * mx + my * my;
        if (best < 0.0 || d2 < best) best = d2;
      }
    }
  } else {
    for (int cy = y0; cy <= y1; ++cy) {
      for (int cx = x0; cx <= x1; ++cx) {
        const Cell& cell = map.At(cx, cy);
        if (!cell.OccupiedQ(thr)) continue;
        if (kCheckFree && map.At(cx + dfx, cy + dfy).OccupiedQ(thr)) continue;
        const double mx = cx + 0.5 + cell.MeanX() - ux, my = cy + 0.5 + cell.MeanY() - uy;
        const double d2 = mx * mx + my * my;
        if (best < 0.0 || d2 < best) best = d2;
      }
    }
  }
  return best < 0.0 ? -1.0 : best * map.resolution() * map.resolution();
}

template <bool kCheckFree, bool kScore, bool kLikelihood>
ScanFit Evaluate(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                 const FilterOptions& o) {
  ScanFit fit;
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const double inv_score_sigma = 1.0 / o.score_sigma_m2;
  const double inv_lik_sigma = 1.0 / o.likelihood_sigma_m2;
  const double no_hit = o.null_likelihood * inv_lik_sigma;
  const int k = o.kernel_size;
  const int thr = static_cast<int>(std::lround(o.occupancy_threshold * 1024.0));
  for (const auto& b : scan.beams) {
    if (kLikelihood ? !b.use_in_likelihood : !b.use_in_match) continue;
    const double hx = pose.x + c * b.ex - s * b.ey, hy = pose.y + s * b.ex + c * b.ey;
    int dfx = 0, dfy = 0;
    if (kCheckFree) {
      const double fx = pose.x + c * b.fx - s * b.fy, fy = pose.y + s * b.fx + c * b.fy;
      dfx = map.WorldToCell(fx) - map.WorldToCell(hx);
      dfy = map.WorldToCell(fy) - map.WorldToCell(hy);
    }
    const double d2 = NearestMeanD2<kCheckFree>(map, hx, hy, dfx, dfy, k, thr);
    if (d2 >= 0.0) {
      if (kScore) fit.score += FastExpNeg(d2 * inv_score_sigma);
      if (kLikelihood) fit.log_likelihood += -d2 * inv_lik_sigma;
      ++fit.matched_beams;
    } else if (kLikelihood) {
      fit.log_likelihood += no_hit;
    }
  }
  return fit;
}

template <bool kScore, bool kLikelihood>
ScanFit Dispatch(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                 const FilterOptions& o) {
  return o.free_cell_check ? Evaluate<true, kScore, kLikelihood>(map, scan, pose, o)
                           : Evaluate<false, kScore, kLikelihood>(map, scan, pose, o);
}

}  // namespace

ScanFit EvaluateScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                     const FilterOptions& o) {
  return Dispatch<true, true>(map, scan, pose, o);
}

double ScoreScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                 const FilterOptions& o) {
  return Dispatch<true, false>(map, scan, pose, o).score;
}

double ScanLogLikelihood(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                         const FilterOptions& o) {
  return Dispatch<false, true>(map, scan, pose, o).log_likelihood;
}

namespace {

// Scores hill climbing already computed, by bit-identical pose: a move that steps back
// to an earlier pose (about one in eleven) reads its score instead of recomputing it
// (ScoreScan is a function of the pose, so the value is the same).
class ScoreCache {
 public:
  ScoreCache() { entries_.reserve(64); }
  double Score(const TiledGrid& map, const PreparedScan& scan, const Pose2D& p,
               const FilterOptions& o) {
    for (const Entry& e : entries_) {
      if (std::memcmp(&e.pose, &p, sizeof(Pose2D)) == 0) return e.score;
    }
    const double sc = ScoreScan(map, scan, p, o);
    if (entries_.size() < kMaxEntries) entries_.push_back({p, sc});
    return sc;
  }

 private:
  static constexpr size_t kMaxEntries = 256;
  struct Entry {
    Pose2D pose;
    double score;
  };
  std::vector<Entry> entries_;
};

}  // namespace

Pose2D MatchScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& start,
                 const FilterOptions& o, ScanFit* fit_out) {
  ScoreCache cache;
  Pose2D current = start;
  double current_score = cache.Score(map, scan, current, o);
  double ldelta = o.match_linear_step_m, adelta = o.match_angular_step_rad;
  int refinement = 0;
  double best_score = -1.0;
  int iterations = 0;
  do {
    if (best_score >= current_score) {
      ++refinement;
      ldelta *= 0.5;
      adelta *= 0.5;
    }
    best_score = current_score;
    Pose2D best_local = current;
    double best_local_score = current_score;
    const double cc = std::cos(current.theta), cs = std::sin(current.theta);
    const double gx = current.x + cc * scan.centroid_x - cs * scan.centroid_y;
    const double gy = current.y + cs * scan.centroid_x + cc * scan.centroid_y;
    for (int move = 0; move < 8; ++move) {
      Pose2D p = current;
      switch (move) {
        case 0:
          p.x += ldelta;
          break;
        case 1:
          p.x -= ldelta;
          break;
        case 2:
          p.y -= ldelta;
          break;
        case 3:
          p.y += ldelta;
          break;
        case 4:
          p.theta += adelta;
          break;
        case 5:
          p.theta -= adelta;
          break;
        default: {
          // Rotate by +-adelta about the centroid g: p' = g + R(d) (p - g).
          const double d = move == 6 ? adelta : -adelta;
          const double rc = std::cos(d), rs = std::sin(d);
          const double vx = current.x - gx, vy = current.y - gy;
          p.x = gx + rc * vx - rs * vy;
          p.y = gy + rs * vx + rc * vy;
          p.theta += d;
          break;
        }
      }
      const double sc = cache.Score(map, scan, p, o);
      if (sc > best_local_score) {
        best_local_score = sc;
        best_local = p;
      }
    }
    current = best_local;
    current_score = best_local_score;
  } while ((current_score > best_score || refinement < o.match_refinements) &&
           ++iterations < o.match_max_iterations);
  current.theta = std::atan2(std::sin(current.theta), std::cos(current.theta));
  if (fit_out) *fit_out = EvaluateScan(map, scan, current, o);
  return current;
}

Pose2D MatchScanWide(const TiledGrid& map, const PreparedScan& scan, const Pose2D& start,
                     const FilterOptions& o, ScanFit* fit_out) {
  ScanFit fit;
  Pose2D best = MatchScan(map, scan, start, o, &fit);
  if (o.wide_match_score_fraction <= 0.0) {
    if (fit_out) *fit_out = fit;
    return best;
  }
  int match_beams = 0;
  for (const auto& b : scan.beams) match_beams += b.use_in_match;
  // The plain match's score on the same footing as the candidates' (ScoreScan).
  double best_score = ScoreScan(map, scan, best, o);
  if (match_beams == 0 || best_score >= o.wide_match_score_fraction * match_beams) {
    if (fit_out) *fit_out = fit;
    return best;
  }
  // Score every start; climb from the best few (stable order: ties keep the earlier).
  struct Start {
    Pose2D pose;
    double score;
  };
  std::vector<Start> starts;
  const int ka = o.wide_match_angular_steps;
  for (int k = -ka; k <= ka; ++k)
    for (int j = -1; j <= 1; ++j)
      for (int i = -1; i <= 1; ++i) {
        if (i == 0 && j == 0 && k == 0) continue;  // the plain match's start
        Pose2D p{start.x + i * o.wide_match_linear_m, start.y + j * o.wide_match_linear_m,
                 start.theta + k * o.wide_match_angular_rad};
        starts.push_back({p, ScoreScan(map, scan, p, o)});
      }
  std::stable_sort(starts.begin(), starts.end(),
                   [](const Start& a, const Start& b) { return a.score > b.score; });
  const int climbs = std::min<int>(o.wide_match_climbs, static_cast<int>(starts.size()));
  for (int c = 0; c < climbs; ++c) {
    ScanFit f;
    const Pose2D m = MatchScan(map, scan, starts[c].pose, o, &f);
    const double sc = ScoreScan(map, scan, m, o);
    if (sc > best_score) {
      best_score = sc;
      best = m;
      fit = f;
    }
  }
  if (fit_out) *fit_out = fit;
  return best;
}

void InsertScan(const PreparedScan& scan, const Pose2D& pose, TiledGrid* map) {
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const double res = map->resolution();
  const double ox = pose.x + c * scan.laser_offset.x - s * scan.laser_offset.y;
  const double oy = pose.y + s * scan.laser_offset.x + c * scan.laser_offset.y;
  const int iox = map->WorldToCell(ox), ioy = map->WorldToCell(oy);
  // Reserve the bounding box once, so the tile vector does not reallocate per ray.
  int x0 = iox, x1 = iox, y0 = ioy, y1 = ioy;
  std::vector<int> ends(scan.beams.size() * 2);
  std::vector<double> hits(scan.beams.size() * 2);
  for (size_t i = 0; i < scan.beams.size(); ++i) {
    const auto& b = scan.beams[i];
    const double hx = pose.x + c * b.ex - s * b.ey, hy = pose.y + s * b.ex + c * b.ey;
    hits[2 * i] = hx;
    hits[2 * i + 1] = hy;
    ends[2 * i] = map->WorldToCell(hx);
    ends[2 * i + 1] = map->WorldToCell(hy);
    x0 = std::min(x0, ends[2 * i]);
    x1 = std::max(x1, ends[2 * i]);
    y0 = std::min(y0, ends[2 * i + 1]);
    y1 = std::max(y1, ends[2 * i + 1]);
  }
  map->Reserve(x0, y0, x1, y1);
  for (size_t i = 0; i < scan.beams.size(); ++i) {
    const int ex = ends[2 * i], ey = ends[2 * i + 1];
    // Bresenham from the laser cell to the endpoint cell; the endpoint excluded.
    int x = iox, y = ioy;
    const int dx = std::abs(ex - x), dy = -std::abs(ey - y);
    const int sx = x < ex ? 1 : -1, sy = y < ey ? 1 : -1;
    int err = dx + dy;
    int cur_tx = std::numeric_limits<int>::min(), cur_ty = 0;
    Cell* cells = nullptr;  // the current tile's, its hash invalidated once per tile
    while (x != ex || y != ey) {
      const int tx = x >> kTileShift, ty = y >> kTileShift;
      if (tx != cur_tx || ty != cur_ty) {
        cells = map->MutableTile(tx, ty)->mutable_cells();
        cur_tx = tx;
        cur_ty = ty;
      }
      cells[(y & kTileMask) * kTileSize + (x & kTileMask)].Visit();
      // The same steps as "if (e2 >= dy) {err += dy; x += sx;} if (e2 <= dx) {err += dx;
      // y += sy;}", written so the compiler selects instead of branching (the two tests
      // alternate irregularly along a slanted beam and mispredict).
      const int e2 = 2 * err;
      const bool step_x = e2 >= dy, step_y = e2 <= dx;
      err += (step_x ? dy : 0) + (step_y ? dx : 0);
      x += step_x ? sx : 0;
      y += step_y ? sy : 0;
    }
    Cell& cell = map->MutableAt(ex, ey);
    if (scan.beams[i].hit) {
      cell.Hit(hits[2 * i] / res - (ex + 0.5), hits[2 * i + 1] / res - (ey + 0.5));
    } else {
      cell.Visit();
    }
  }
}

}  // namespace fogslam_rbpf
