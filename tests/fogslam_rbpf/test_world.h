// A small analytic world for the filter's unit tests: axis-aligned and slanted wall
// segments, ray-cast exactly, so tests know the truth without any other component.
#ifndef FOGSLAM_TESTS_RBPF_TEST_WORLD_H_
#define FOGSLAM_TESTS_RBPF_TEST_WORLD_H_

#include <cmath>
#include <limits>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/types.h"
#include "fogslam_rbpf/random.h"
#include "fogslam_rbpf/tiled_grid.h"

namespace fogslam_rbpf_test {

struct Segment {
  double x0, y0, x1, y1;
};

// A 12 m x 8 m room with an inner wall, a pillar and a slanted wall: enough structure
// to constrain x, y and theta everywhere inside.
// Walls are shifted off the 5 cm cell boundaries (an exact ray-cast onto a boundary
// splits the hits of one wall over two cells, which real data never does).
inline std::vector<Segment> RoomWorld() {
  std::vector<Segment> w = {
      {-6, -4, 6, -4}, {6, -4, 6, 4},  {6, 4, -6, 4},       {-6, 4, -6, -4},
      {-2, -4, -2, 0}, {2, 1, 4, 1},   {4, 1, 4, 1.5},      {4, 1.5, 2, 1.5},
      {2, 1.5, 2, 1},  {3, -4, 6, -1}, {-6, 2.5, -4, 4},
  };
  for (auto& s : w) {
    s.x0 += 0.0123;
    s.x1 += 0.0123;
    s.y0 += 0.0271;
    s.y1 += 0.0271;
  }
  return w;
}

// Ray-cast a 180-beam, 180-degree scan from the laser at `laser_pose`; beams that hit
// nothing within max_range are "no return". Hits get Gaussian range noise of
// `noise_m` (deterministic: keyed by the pose), as a real laser has; noise-free hits on
// one-cell-thin walls are an artificial worst case for a counting grid.
inline fogslam_io::LaserScan CastScan(const std::vector<Segment>& world,
                                      const fogslam_io::Pose2D& base_pose,
                                      double max_range = 20.0, int beams = 180,
                                      double noise_m = 0.01) {
  fogslam_rbpf::CounterRng rng(99, static_cast<uint64_t>(std::llround(base_pose.x * 1e4) + (1 << 20)),
                               static_cast<uint64_t>(std::llround(base_pose.y * 1e4 + base_pose.theta * 1e8) + (1LL << 40)));
  fogslam_io::LaserScan s;
  s.odom = base_pose;
  s.angle_min_rad = -M_PI / 2;
  s.angle_increment_rad = M_PI / beams;
  s.max_range_m = max_range;
  for (int i = 0; i < beams; ++i) {
    const double a = base_pose.theta + s.angle_min_rad + i * s.angle_increment_rad;
    const double dx = std::cos(a), dy = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    for (const auto& w : world) {
      const double ex = w.x1 - w.x0, ey = w.y1 - w.y0;
      const double den = dx * ey - dy * ex;
      if (std::fabs(den) < 1e-12) continue;
      const double qx = w.x0 - base_pose.x, qy = w.y0 - base_pose.y;
      const double t = (qx * ey - qy * ex) / den;
      const double u = (qx * dy - qy * dx) / den;
      if (t > 1e-9 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
    }
    const bool hit = best < max_range;
    if (hit) best += noise_m * rng.Gaussian();
    s.ranges_m.push_back(static_cast<float>(hit ? best : max_range));
    s.valid.push_back(hit ? 1 : 0);
  }
  return s;
}

// The walls rasterised straight into a grid: every wall cell a certain hit holding its
// points' true mean. Isolates matching from insertion.
inline fogslam_rbpf::TiledGrid ExactMap(double resolution_m) {
  fogslam_rbpf::TiledGrid map(resolution_m);
  for (const auto& w : RoomWorld()) {
    const double len = std::hypot(w.x1 - w.x0, w.y1 - w.y0);
    for (double t = 0; t <= len; t += 0.005) {
      const double x = w.x0 + (w.x1 - w.x0) * t / len, y = w.y0 + (w.y1 - w.y0) * t / len;
      const int ix = map.WorldToCell(x), iy = map.WorldToCell(y);
      map.MutableAt(ix, iy).Hit((x - map.CellCenter(ix)) / resolution_m,
                                (y - map.CellCenter(iy)) / resolution_m);
    }
  }
  return map;
}

// A loop through the room that never crosses a wall: straight legs at 0.1 m per scan
// and turns on the spot at 0.2 rad per scan. Odometry over-reads distance by 5 % and
// drifts 1 degree per metre, so uncorrected it ends decimetres off.
struct Drive {
  std::vector<fogslam_io::LaserScan> scans;
  std::vector<fogslam_io::Pose2D> truth;
};

inline Drive MakeDrive() {
  Drive d;
  const auto world = RoomWorld();
  const double pts[][2] = {{-1, -3}, {1.5, -3}, {1.5, 3}, {-4, 3}, {-4, 1}, {-1, 1}, {-1, -3}};
  std::vector<fogslam_io::Pose2D> path;
  double heading = 0.0;
  for (size_t k = 0; k + 1 < sizeof(pts) / sizeof(pts[0]); ++k) {
    const double ax = pts[k][0], ay = pts[k][1], bx = pts[k + 1][0], by = pts[k + 1][1];
    const double target = std::atan2(by - ay, bx - ax);
    double turn = fogslam_io::NormalizeAngle(target - heading);
    while (std::fabs(turn) > 1e-9) {
      const double step = std::max(-0.2, std::min(0.2, turn));
      heading = fogslam_io::NormalizeAngle(heading + step);
      turn -= step;
      path.push_back({ax, ay, heading});
    }
    const double len = std::hypot(bx - ax, by - ay);
    const int n = static_cast<int>(std::round(len / 0.1));
    for (int i = 0; i < n; ++i) {
      path.push_back({ax + (bx - ax) * i / n, ay + (by - ay) * i / n, heading});
    }
  }
  fogslam_io::Pose2D odom = path[0];
  double t = 1000.0;
  for (size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {
      fogslam_io::Pose2D inc = fogslam_io::Between(path[i - 1], path[i]);
      const double dist = std::hypot(inc.x, inc.y);
      inc.x *= 1.05;
      inc.y *= 1.05;
      inc.theta += 0.0175 * dist;
      odom = fogslam_io::Compose(odom, inc);
    }
    fogslam_io::LaserScan s = CastScan(world, path[i]);
    s.odom = odom;
    s.ipc_timestamp = (t += 0.2);
    d.scans.push_back(s);
    d.truth.push_back(path[i]);
  }
  return d;
}

}  // namespace fogslam_rbpf_test

#endif  // FOGSLAM_TESTS_RBPF_TEST_WORLD_H_
