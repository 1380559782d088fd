#include "fogslam_rbpf/scan_matcher.h"

#include <algorithm>
#include <cmath>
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
    if (hit) {
      b.use_in_match = (hit_index % (o.beam_skip + 1)) == 0;
      ++hit_index;
    }
    p.beams.push_back(b);
  }
  return p;
}

ScanFit EvaluateScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& pose,
                     const FilterOptions& o) {
  ScanFit fit;
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const double res = map.resolution();
  const double inv_score_sigma = 1.0 / o.score_sigma_m2;
  const double inv_lik_sigma = 1.0 / o.likelihood_sigma_m2;
  const double no_hit = o.null_likelihood * inv_lik_sigma;
  const int k = o.kernel_size;
  const double thr = o.occupancy_threshold;
  for (const auto& b : scan.beams) {
    if (!b.use_in_match) continue;
    const double hx = pose.x + c * b.ex - s * b.ey, hy = pose.y + s * b.ex + c * b.ey;
    const double fx = pose.x + c * b.fx - s * b.fy, fy = pose.y + s * b.fx + c * b.fy;
    const int ihx = map.WorldToCell(hx), ihy = map.WorldToCell(hy);
    const int dfx = map.WorldToCell(fx) - ihx, dfy = map.WorldToCell(fy) - ihy;
    double best = std::numeric_limits<double>::max();
    bool found = false;
    for (int yy = -k; yy <= k; ++yy) {
      for (int xx = -k; xx <= k; ++xx) {
        const int cx = ihx + xx, cy = ihy + yy;
        const Cell& cell = map.At(cx, cy);
        // occupied: hits/visits > thr (never-visited cells have visits == 0)
        if (!(cell.hits > thr * cell.visits) || cell.hits == 0) continue;
        const Cell& fcell = map.At(cx + dfx, cy + dfy);
        if (fcell.visits != 0 && fcell.hits > thr * fcell.visits) continue;
        const double mx = (cx + 0.5) * res + cell.sum_dx / cell.hits;
        const double my = (cy + 0.5) * res + cell.sum_dy / cell.hits;
        const double d2 = (hx - mx) * (hx - mx) + (hy - my) * (hy - my);
        if (d2 < best) best = d2;
        found = true;
      }
    }
    if (found) {
      fit.score += std::exp(-best * inv_score_sigma);
      fit.log_likelihood += -best * inv_lik_sigma;
      ++fit.matched_beams;
    } else {
      fit.log_likelihood += no_hit;
    }
  }
  return fit;
}

Pose2D MatchScan(const TiledGrid& map, const PreparedScan& scan, const Pose2D& start,
                 const FilterOptions& o, ScanFit* fit_out) {
  Pose2D current = start;
  ScanFit current_fit = EvaluateScan(map, scan, current, o);
  double ldelta = o.match_linear_step_m, adelta = o.match_angular_step_rad;
  int refinement = 0;
  double best_score = -1.0;
  int iterations = 0;
  do {
    if (best_score >= current_fit.score) {
      ++refinement;
      ldelta *= 0.5;
      adelta *= 0.5;
    }
    best_score = current_fit.score;
    Pose2D best_local = current;
    ScanFit best_local_fit = current_fit;
    for (int move = 0; move < 6; ++move) {
      Pose2D p = current;
      switch (move) {
        case 0: p.x += ldelta; break;
        case 1: p.x -= ldelta; break;
        case 2: p.y -= ldelta; break;
        case 3: p.y += ldelta; break;
        case 4: p.theta += adelta; break;
        default: p.theta -= adelta; break;
      }
      const ScanFit f = EvaluateScan(map, scan, p, o);
      if (f.score > best_local_fit.score) {
        best_local_fit = f;
        best_local = p;
      }
    }
    current = best_local;
    current_fit = best_local_fit;
  } while ((current_fit.score > best_score || refinement < o.match_refinements) &&
           ++iterations < o.match_max_iterations);
  current.theta = std::atan2(std::sin(current.theta), std::cos(current.theta));
  if (fit_out) *fit_out = current_fit;
  return current;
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
    Tile* tile = nullptr;
    while (x != ex || y != ey) {
      const int tx = x >> kTileShift, ty = y >> kTileShift;
      if (tx != cur_tx || ty != cur_ty) {
        tile = map->MutableTile(tx, ty);
        cur_tx = tx;
        cur_ty = ty;
      }
      Cell& cell = tile->mutable_at(x & kTileMask, y & kTileMask);
      if (cell.visits < 0xffff) ++cell.visits;
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y += sy;
      }
    }
    Cell& cell = map->MutableAt(ex, ey);
    if (scan.beams[i].hit) {
      if (cell.visits < 0xffff && cell.hits < 0xffff) {
        ++cell.visits;
        ++cell.hits;
        cell.sum_dx += static_cast<float>(hits[2 * i] - (ex + 0.5) * res);
        cell.sum_dy += static_cast<float>(hits[2 * i + 1] - (ey + 0.5) * res);
      }
    } else if (cell.visits < 0xffff) {
      ++cell.visits;
    }
  }
}

}  // namespace fogslam_rbpf
