#include "fogslam_rbpf/scan_matcher.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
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
    // Branch-free: whether a kernel cell is occupied follows the walls irregularly, so
    // a branch on it mispredicts. Every cell's distance is computed and the free ones
    // are masked to +inf; the minimum is the same value the branching loop finds.
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double m = kInf;
    for (int cy = y0; cy <= y1; ++cy) {
      const Cell* row = t->cells() + (cy & kTileMask) * kTileSize;
      const double ry = cy + 0.5 - uy;
      for (int cx = x0; cx <= x1; ++cx) {
        const Cell& cell = row[cx & kTileMask];
        const double mx = cx + 0.5 + cell.MeanX() - ux, my = cy + 0.5 + cell.MeanY() - uy;
        const double d2 = mx * mx + my * my;
        const double cand = cell.OccupiedQ(thr) ? d2 : kInf;
        m = cand < m ? cand : m;
      }
      (void)ry;
    }
    if (m == kInf) return -1.0;
    best = m;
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

constexpr int kWindowSize = 8;  // MatchWindows' windows: kWindowSize^2 cells, one bit each

// NearestMeanD2 through the beam's window (kernels up to kWindowSize cells wide): the
// same value, from cells prepared once per step. `shape` is the kernel's mask at offset 0.
constexpr double kOutsideWindow = -2.0;

// Returns kOutsideWindow when `hold` keeps the window from moving to a kernel outside it.
inline double WindowNearestMeanD2(MatchWindows::Window* w, const TiledGrid& map, double hx,
                                  double hy, int k, int thr, uint64_t shape, bool hold) {
  const double inv_res = 1.0 / map.resolution();
  const double ux = hx * inv_res, uy = hy * inv_res;
  const int ihx = static_cast<int>(std::floor(ux)), ihy = static_cast<int>(std::floor(uy));
  const int span = 2 * k + 1, slack = kWindowSize - span;
  int ox = ihx - k - w->x0, oy = ihy - k - w->y0;
  if (w->valid == 0 || static_cast<unsigned>(ox) > static_cast<unsigned>(slack) ||
      static_cast<unsigned>(oy) > static_cast<unsigned>(slack)) {
    if (hold) return kOutsideWindow;
    // Move the window so that the kernel sits in its middle.
    w->x0 = ihx - k - slack / 2;
    w->y0 = ihy - k - slack / 2;
    w->valid = 0;
    ox = oy = slack / 2;
  }
  const uint64_t need = shape << (oy * kWindowSize + ox);
  for (uint64_t missing = need & ~w->valid; missing != 0; missing &= missing - 1) {
    const int bit = __builtin_ctzll(missing);
    const int cx = w->x0 + (bit % kWindowSize), cy = w->y0 + (bit / kWindowSize);
    const Cell& cell = map.At(cx, cy);
    if (cell.OccupiedQ(thr)) {
      // The same operations, in the same order, as NearestMeanD2's "cx + 0.5 + MeanX".
      w->p[bit][0] = cx + 0.5 + cell.MeanX();
      w->p[bit][1] = cy + 0.5 + cell.MeanY();
    } else {
      w->p[bit][0] = std::numeric_limits<double>::infinity();  // d2 = +inf: never the nearest
      w->p[bit][1] = 0.0;
    }
  }
  w->valid |= need;
  double m = std::numeric_limits<double>::infinity();
  for (int r = 0; r < span; ++r) {
    const double(*p)[2] = w->p + (oy + r) * kWindowSize + ox;
    for (int c = 0; c < span; ++c) {
      const double mx = p[c][0] - ux, my = p[c][1] - uy;
      const double d2 = mx * mx + my * my;
      m = d2 < m ? d2 : m;
    }
  }
  return m == std::numeric_limits<double>::infinity() ? -1.0
                                                      : m * map.resolution() * map.resolution();
}

inline uint64_t KernelShape(int k) {
  uint64_t shape = 0;
  for (int r = 0; r <= 2 * k; ++r)
    for (int c = 0; c <= 2 * k; ++c) shape |= uint64_t{1} << (r * kWindowSize + c);
  return shape;
}

template <bool kCheckFree, bool kScore, bool kLikelihood>
ScanFit Evaluate(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                 const FilterOptions& o, MatchWindows* windows) {
  ScanFit fit;
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const double inv_score_sigma = 1.0 / o.score_sigma_m2;
  const double inv_lik_sigma = 1.0 / o.likelihood_sigma_m2;
  const double no_hit = o.null_likelihood * inv_lik_sigma;
  const int k = o.kernel_size;
  const int thr = static_cast<int>(std::lround(o.occupancy_threshold * 1024.0));
  // Windows serve kernels that fit them; the free-cell check reads outside the kernel.
  if (kCheckFree || 2 * k + 1 > kWindowSize) windows = nullptr;
  const uint64_t shape = windows ? KernelShape(k) : 0;
  for (size_t i = 0; i < scan.beams.size(); ++i) {
    const auto& b = scan.beams[i];
    if (kLikelihood ? !b.use_in_likelihood : !b.use_in_match) continue;
    const double hx = pose.x + c * b.ex - s * b.ey, hy = pose.y + s * b.ex + c * b.ey;
    int dfx = 0, dfy = 0;
    if (kCheckFree) {
      const double fx = pose.x + c * b.fx - s * b.fy, fy = pose.y + s * b.fx + c * b.fy;
      dfx = map.WorldToCell(fx) - map.WorldToCell(hx);
      dfy = map.WorldToCell(fy) - map.WorldToCell(hy);
    }
    MatchWindows::Window* w = windows ? windows->ForBeam(i) : nullptr;
    double d2 =
        w ? WindowNearestMeanD2(w, map, hx, hy, k, thr, shape, windows->hold) : kOutsideWindow;
    if (d2 == kOutsideWindow) d2 = NearestMeanD2<kCheckFree>(map, hx, hy, dfx, dfy, k, thr);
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
                 const FilterOptions& o, MatchWindows* w) {
  return o.free_cell_check ? Evaluate<true, kScore, kLikelihood>(map, scan, pose, o, w)
                           : Evaluate<false, kScore, kLikelihood>(map, scan, pose, o, w);
}

}  // namespace

void MatchWindows::Reset(const PreparedScan& scan) {
  hold = false;
  slot_.assign(scan.beams.size(), -1);
  size_t n = 0;
  for (size_t i = 0; i < scan.beams.size(); ++i) {
    if (scan.beams[i].use_in_match || scan.beams[i].use_in_likelihood)
      slot_[i] = static_cast<int>(n++);
  }
  if (windows_.size() < n) windows_.resize(n);
  for (size_t i = 0; i < n; ++i) windows_[i].valid = 0;
}

ScanFit EvaluateScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                     const FilterOptions& o, MatchWindows* w) {
  return Dispatch<true, true>(map, scan, pose, o, w);
}

double ScoreScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                 const FilterOptions& o, MatchWindows* w) {
  return Dispatch<true, false>(map, scan, pose, o, w).score;
}

double ScanLogLikelihood(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                         const FilterOptions& o, MatchWindows* w) {
  return Dispatch<false, true>(map, scan, pose, o, w).log_likelihood;
}

namespace {

// Scores hill climbing already computed, by bit-identical pose: a move that steps back
// to an earlier pose (about one in eleven) reads its score instead of recomputing it
// (ScoreScan is a function of the pose, so the value is the same).
class ScoreCache {
 public:
  ScoreCache() { entries_.reserve(64); }
  double Score(const TiledGrid& map, const PreparedScan& scan, const Pose2D& p,
               const FilterOptions& o, MatchWindows* w) {
    for (const Entry& e : entries_) {
      if (std::memcmp(&e.pose, &p, sizeof(Pose2D)) == 0) return e.score;
    }
    const double sc = ScoreScan(map, scan, p, o, w);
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
                 const FilterOptions& o, ScanFit* fit_out, MatchWindows* w) {
  ScoreCache cache;
  Pose2D current = start;
  double current_score = cache.Score(map, scan, current, o, w);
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
      // The translations stay within a cell or so of the current pose, whose cells the
      // windows hold; the rotations move far endpoints far, once: those that leave their
      // window are read from the map.
      if (w) w->hold = move >= 4;
      const double sc = cache.Score(map, scan, p, o, w);
      if (w) w->hold = false;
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
  if (fit_out) *fit_out = EvaluateScan(map, scan, current, o, w);
  return current;
}

Pose2D MatchScanWide(const TiledGrid& map, const PreparedScan& scan, const Pose2D& start,
                     const FilterOptions& o, ScanFit* fit_out, MatchWindows* w) {
  ScanFit fit;
  Pose2D best = MatchScan(map, scan, start, o, &fit, w);
  if (o.wide_match_score_fraction <= 0.0) {
    if (fit_out) *fit_out = fit;
    return best;
  }
  int match_beams = 0;
  for (const auto& b : scan.beams) match_beams += b.use_in_match;
  // The plain match's score on the same footing as the candidates' (ScoreScan).
  double best_score = ScoreScan(map, scan, best, o, w);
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
    const Pose2D m = MatchScan(map, scan, starts[c].pose, o, &f, w);
    const double sc = ScoreScan(map, scan, m, o, w);
    if (sc > best_score) {
      best_score = sc;
      best = m;
      fit = f;
    }
  }
  if (fit_out) *fit_out = fit;
  return best;
}

namespace {

inline int FloorDiv(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

}  // namespace

Pose2D SearchLoopClosure(const TiledGrid& map, const PreparedScan& scan, const Pose2D& center,
                         const FilterOptions& o, ScanFit* fit_out, double* score_out) {
  // The hits the coarse stage uses, base frame, and the farthest of them.
  std::vector<double> pts;
  double rmax = 0.0;
  for (const auto& b : scan.beams) {
    if (!b.use_in_match) continue;
    const double r = std::hypot(b.ex, b.ey);
    if (r > o.loop_search_max_range_m) continue;
    pts.push_back(b.ex);
    pts.push_back(b.ey);
    rmax = std::max(rmax, r);
  }
  if (pts.empty()) {
    if (fit_out) *fit_out = EvaluateScan(map, scan, center, o);
    if (score_out) *score_out = ScoreScan(map, scan, center, o);
    return center;
  }
  const int npts = static_cast<int>(pts.size() / 2);
  const int f =
      std::max(1, static_cast<int>(std::lround(o.loop_search_coarse_m / map.resolution())));
  const double cell = f * map.resolution();
  const int nl = static_cast<int>(std::floor(o.loop_search_linear_m / cell + 1e-9));
  int na = 0;
  double da = 0.0;
  if (o.loop_search_angular_rad > 0.0 && rmax > 0.0) {
    na = static_cast<int>(std::ceil(o.loop_search_angular_rad * rmax / cell - 1e-9));
    da = o.loop_search_angular_rad / na;
  }
  // The coarse grid: every cell the endpoints can reach at any searched pose.
  double bx0 = center.x, bx1 = center.x, by0 = center.y, by1 = center.y;
  {
    const double c = std::cos(center.theta), s = std::sin(center.theta);
    for (int q = 0; q < npts; ++q) {
      const double wx = center.x + c * pts[2 * q] - s * pts[2 * q + 1];
      const double wy = center.y + s * pts[2 * q] + c * pts[2 * q + 1];
      bx0 = std::min(bx0, wx);
      bx1 = std::max(bx1, wx);
      by0 = std::min(by0, wy);
      by1 = std::max(by1, wy);
    }
  }
  const double grow = nl * cell + rmax * o.loop_search_angular_rad + 3.0 * cell;
  const int gx0 = FloorDiv(map.WorldToCell(bx0 - grow), f);
  const int gy0 = FloorDiv(map.WorldToCell(by0 - grow), f);
  const int gw = FloorDiv(map.WorldToCell(bx1 + grow), f) - gx0 + 1;
  const int gh = FloorDiv(map.WorldToCell(by1 + grow), f) - gy0 + 1;
  std::vector<uint8_t> occ(static_cast<size_t>(gw) * gh, 0);
  const int thr = static_cast<int>(std::lround(o.occupancy_threshold * 1024.0));
  {
    const int fx0 = gx0 * f, fy0 = gy0 * f, fx1 = (gx0 + gw) * f - 1, fy1 = (gy0 + gh) * f - 1;
    const int tx0 = std::max(fx0 >> kTileShift, map.tile_x0());
    const int ty0 = std::max(fy0 >> kTileShift, map.tile_y0());
    const int tx1 = std::min(fx1 >> kTileShift, map.tile_x0() + map.tiles_w() - 1);
    const int ty1 = std::min(fy1 >> kTileShift, map.tile_y0() + map.tiles_h() - 1);
    for (int ty = ty0; ty <= ty1; ++ty) {
      for (int tx = tx0; tx <= tx1; ++tx) {
        const Tile* t = map.tile_slot(tx - map.tile_x0(), ty - map.tile_y0()).get();
        if (!t) continue;
        for (int ly = 0; ly < kTileSize; ++ly) {
          const int iy = ty * kTileSize + ly;
          if (iy < fy0 || iy > fy1) continue;
          uint8_t* row = &occ[static_cast<size_t>(FloorDiv(iy, f) - gy0) * gw];
          const Cell* cells = t->cells() + ly * kTileSize;
          for (int lx = 0; lx < kTileSize; ++lx) {
            const int ix = tx * kTileSize + lx;
            if (ix < fx0 || ix > fx1 || !cells[lx].OccupiedQ(thr)) continue;
            row[FloorDiv(ix, f) - gx0] = 1;
          }
        }
      }
    }
  }
  // 2 on an occupied coarse cell, 1 next to one.
  std::vector<uint8_t> g(occ.size(), 0);
  for (int y = 1; y + 1 < gh; ++y) {
    for (int x = 1; x + 1 < gw; ++x) {
      if (!occ[static_cast<size_t>(y) * gw + x]) continue;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          uint8_t& v = g[static_cast<size_t>(y + dy) * gw + x + dx];
          v = std::max<uint8_t>(v, 1);
        }
    }
  }
  for (size_t q = 0; q < occ.size(); ++q)
    if (occ[q]) g[q] = 2;
  // Coarse scores, [k][j][i] for heading k - na, translation (i - nl, j - nl) cells.
  const int side = 2 * nl + 1, nk = 2 * na + 1;
  std::vector<int32_t> scores(static_cast<size_t>(nk) * side * side, 0);
  for (int k = 0; k < nk; ++k) {
    const double th = center.theta + (k - na) * da;
    const double c = std::cos(th), s = std::sin(th);
    int32_t* acc = &scores[static_cast<size_t>(k) * side * side];
    for (int q = 0; q < npts; ++q) {
      const double wx = center.x + c * pts[2 * q] - s * pts[2 * q + 1];
      const double wy = center.y + s * pts[2 * q] + c * pts[2 * q + 1];
      const int bx = FloorDiv(map.WorldToCell(wx), f) - gx0 - nl;
      const int by = FloorDiv(map.WorldToCell(wy), f) - gy0 - nl;
      if (bx < 0 || by < 0 || bx + side > gw || by + side > gh) continue;  // not reached
      for (int j = 0; j < side; ++j) {
        const uint8_t* row = &g[static_cast<size_t>(by + j) * gw + bx];
        int32_t* a = acc + j * side;
        for (int i = 0; i < side; ++i) a[i] += row[i];
      }
    }
  }
  // The best distinct coarse poses (first in index order on ties), each refined on a
  // finer grid, then climbed.
  Pose2D best = center;
  double best_score = -1.0;
  ScanFit best_fit;
  for (int cand = 0; cand < o.loop_search_candidates; ++cand) {
    size_t arg = 0;
    int32_t top = -1;
    for (size_t q = 0; q < scores.size(); ++q) {
      if (scores[q] > top) {
        top = scores[q];
        arg = q;
      }
    }
    if (top <= 0) break;
    const int k = static_cast<int>(arg / (side * side));
    const int j = static_cast<int>((arg / side) % side), i = static_cast<int>(arg % side);
    for (int kk = std::max(0, k - 2); kk <= std::min(nk - 1, k + 2); ++kk)
      for (int jj = std::max(0, j - 2); jj <= std::min(side - 1, j + 2); ++jj)
        for (int ii = std::max(0, i - 2); ii <= std::min(side - 1, i + 2); ++ii)
          scores[(static_cast<size_t>(kk) * side + jj) * side + ii] = -1;
    const Pose2D coarse{center.x + (i - nl) * cell, center.y + (j - nl) * cell,
                        center.theta + (k - na) * da};
    Pose2D start = coarse;
    double start_score = -1.0;
    const double fine = 0.25 * cell;
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -2; dj <= 2; ++dj)
        for (int di = -2; di <= 2; ++di) {
          const Pose2D p{coarse.x + di * fine, coarse.y + dj * fine, coarse.theta + dk * 0.5 * da};
          const double sc = ScoreScan(map, scan, p, o);
          if (sc > start_score) {
            start_score = sc;
            start = p;
          }
        }
    ScanFit f_fit;
    const Pose2D m = MatchScan(map, scan, start, o, &f_fit);
    const double sc = ScoreScan(map, scan, m, o);
    if (sc > best_score) {
      best_score = sc;
      best = m;
      best_fit = f_fit;
    }
  }
  if (best_score < 0.0) {
    best_fit = EvaluateScan(map, scan, center, o);
    best_score = ScoreScan(map, scan, center, o);
  }
  if (fit_out) *fit_out = best_fit;
  if (score_out) *score_out = best_score;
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
      // Each step moves x and y by at most one cell, so the next `room` + 1 cells lie in
      // this tile: visit them without looking the tile up.
      const int lx = x & kTileMask, ly = y & kTileMask;
      const int room = std::min(sx > 0 ? kTileMask - lx : lx, sy > 0 ? kTileMask - ly : ly);
      for (int q = 0; q <= room && (x != ex || y != ey); ++q) {
        cells[(y & kTileMask) * kTileSize + (x & kTileMask)].Visit();
        // The same steps as "if (e2 >= dy) {err += dy; x += sx;} if (e2 <= dx) {err +=
        // dx; y += sy;}", with masks instead of branches (the two tests alternate
        // irregularly along a slanted beam and mispredict; GCC turns selects back into
        // branches here).
        const int e2 = 2 * err;
        const int mask_x = -static_cast<int>(e2 >= dy), mask_y = -static_cast<int>(e2 <= dx);
        err += (dy & mask_x) + (dx & mask_y);
        x += sx & mask_x;
        y += sy & mask_y;
      }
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
