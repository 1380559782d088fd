#include "fogslam_io/simulator.h"

#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <sstream>
#include <stdexcept>

#include "fogslam_io/file_util.h"
#include "fogslam_io/geometry.h"

namespace fogslam_io {
namespace {

constexpr double kDeg = M_PI / 180.0;
// MRPT grid cells hold the probability of being free (see map_writers.h).
constexpr float kWall = 0.0f, kFree = 1.0f;
constexpr double kWallThicknessM = 0.15;
constexpr double kDoorWidthM = 1.2;
// World extent: the building is [0, 44] x [0, 24]; a 1 m unknown margin around it.
constexpr double kWorldW = 44.0, kWorldH = 24.0, kMargin = 1.0;

// Gaussians from a standard engine by Box-Muller, so the stream is the same with every
// standard library (std::normal_distribution's algorithm is unspecified).
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  double Uniform() {  // (0, 1]
    return (static_cast<double>(engine_() >> 11) + 1.0) * (1.0 / 9007199254740992.0);
  }
  double UniformIn(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // One of lo..hi (inclusive), each equally likely up to a bias below 2^-60.
  int IntIn(int lo, int hi) {
    return lo + static_cast<int>(engine_() % static_cast<uint64_t>(hi - lo + 1));
  }
  bool Chance(double p) { return Uniform() <= p; }
  double Gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(Uniform())), a = 2.0 * M_PI * Uniform();
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

struct Box {
  double x0, y0, x1, y1;
};

void Fill(mrpt::maps::COccupancyGridMap2D* g, const Box& b, float p) {
  const int cx0 = std::max(0, g->x2idx(b.x0)),
            cx1 = std::min<int>(g->getSizeX() - 1, g->x2idx(b.x1));
  const int cy0 = std::max(0, g->y2idx(b.y0)),
            cy1 = std::min<int>(g->getSizeY() - 1, g->y2idx(b.y1));
  for (int cy = cy0; cy <= cy1; ++cy)
    for (int cx = cx0; cx <= cx1; ++cx) {
      const double x = g->idx2x(cx), y = g->idx2y(cy);
      if (x >= b.x0 && x <= b.x1 && y >= b.y0 && y <= b.y1) g->setCell(cx, cy, p);
    }
}

void WallH(mrpt::maps::COccupancyGridMap2D* g, double x0, double x1, double y) {
  Fill(g,
       {x0 - kWallThicknessM / 2, y - kWallThicknessM / 2, x1 + kWallThicknessM / 2,
        y + kWallThicknessM / 2},
       kWall);
}
void WallV(mrpt::maps::COccupancyGridMap2D* g, double x, double y0, double y1) {
  Fill(g,
       {x - kWallThicknessM / 2, y0 - kWallThicknessM / 2, x + kWallThicknessM / 2,
        y1 + kWallThicknessM / 2},
       kWall);
}
// Doors are cut through a wall after all walls are drawn.
void DoorH(mrpt::maps::COccupancyGridMap2D* g, double xc, double y) {
  Fill(g, {xc - kDoorWidthM / 2, y - kWallThicknessM, xc + kDoorWidthM / 2, y + kWallThicknessM},
       kFree);
}
void DoorV(mrpt::maps::COccupancyGridMap2D* g, double x, double yc) {
  Fill(g, {x - kWallThicknessM, yc - kDoorWidthM / 2, x + kWallThicknessM, yc + kDoorWidthM / 2},
       kFree);
}

// The robot's route: start in the south corridor heading east, `laps` times round the
// ring (counter-clockwise), then optionally into the south-west inner room and out.
std::vector<Pose2D> Route(const SimulatorOptions& o) {
  std::vector<Pose2D> w;
  w.push_back({8.0, 5.0, 0.0});
  for (int lap = 0; lap < o.laps; ++lap) {
    for (const auto& p :
         std::vector<Pose2D>{{39, 5, 0}, {39, 19, 0}, {5, 19, 0}, {5, 5, 0}, {8, 5, 0}})
      w.push_back(p);
  }
  if (o.enter_room) {
    for (const auto& p : std::vector<Pose2D>{{10, 5, 0},
                                             {10, 8, 0},
                                             {12, 9.2, 0},
                                             {10, 10.3, 0},
                                             {8.3, 9.0, 0},
                                             {10, 7.8, 0},
                                             {10, 5, 0},
                                             {16, 5, 0}})
      w.push_back(p);
  }
  return w;
}

// Relation of scan j in the frame of scan i, from the truth.
Relation MakeRelation(const std::vector<TrajectoryRow>& truth, size_t i, size_t j) {
  Relation r;
  r.t1 = truth[i].ipc_timestamp;
  r.t2 = truth[j].ipc_timestamp;
  r.delta = Between(truth[i].pose, truth[j].pose);
  return r;
}

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), f, v);
  return buf;
}

// Random worlds.

// splitmix64: a world seed and the noise seed of the same value give unrelated streams.
uint64_t MixSeed(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

constexpr double kMinRouteM = 100.0, kMaxRouteM = 600.0;
constexpr double kMaxScans = 6000.0;
constexpr float kUnknown = 0.5f;

// Draws a plan into world->map and, for glass worlds, world->glass_view: walls and
// furniture into both, glass into the map only (free in the glass view). The building
// is [0, width] x [0, height] with a kMargin unknown border, as the office is.
class PlanBuilder {
 public:
  PlanBuilder(World* world, double width_m, double height_m, double resolution_m, bool glass)
      : world_(world) {
    world_->map = mrpt::maps::COccupancyGridMap2D(-kMargin, width_m + kMargin, -kMargin,
                                                  height_m + kMargin, resolution_m);
    world_->map.fill(kUnknown);
    world_->has_glass = glass;
    if (glass) world_->glass_view = world_->map;
    Set({0, 0, width_m, height_m}, kFree, kFree);
  }

  void Set(const Box& b, float map_value, float view_value) {
    Fill(&world_->map, b, map_value);
    if (world_->has_glass) Fill(&world_->glass_view, b, view_value);
  }
  void Solid(const Box& b) { Set(b, kWall, kWall); }
  void Free(const Box& b) { Set(b, kFree, kFree); }
  void Unknown(const Box& b) { Set(b, kUnknown, kUnknown); }
  // A wall of kWallThicknessM centred on y (x from x0 to x1) or on x.
  void WallH(double x0, double x1, double y, bool glass = false) {
    Set(HBox(x0, x1, y), kWall, glass ? kFree : kWall);
  }
  void WallV(double x, double y0, double y1, bool glass = false) {
    Set(VBox(x, y0, y1), kWall, glass ? kFree : kWall);
  }
  // The outer walls of a w x h plan with its corner at the origin.
  void OuterWalls(double w, double h) {
    WallH(0, w, 0);
    WallH(0, w, h);
    WallV(0, 0, h);
    WallV(w, 0, h);
  }
  // A gap of width_m centred on xc through a wall on y (or yc through a wall on x).
  void DoorH(double xc, double y, double width_m) {
    Free({xc - width_m / 2, y - kWallThicknessM, xc + width_m / 2, y + kWallThicknessM});
  }
  void DoorV(double x, double yc, double width_m) {
    Free({x - kWallThicknessM, yc - width_m / 2, x + kWallThicknessM, yc + width_m / 2});
  }

 private:
  static Box HBox(double x0, double x1, double y) {
    return {x0 - kWallThicknessM / 2, y - kWallThicknessM / 2, x1 + kWallThicknessM / 2,
            y + kWallThicknessM / 2};
  }
  static Box VBox(double x, double y0, double y1) {
    return {x - kWallThicknessM / 2, y0 - kWallThicknessM / 2, x + kWallThicknessM / 2,
            y1 + kWallThicknessM / 2};
  }
  World* world_;
};

// What a plan drew, for World::facts.
struct PlanStats {
  double width_m = 0, height_m = 0, loop_length_m = 0, corridor_width_m = 0;
  int blocks_x = 0, blocks_y = 0, rooms = 0, pillars = 0, glass_walls = 0, laps = 1;
  double glass_length_m = 0, route_length_m = 0;
};

double RouteLength(const std::vector<Pose2D>& route) {
  double length = 0.0;
  for (size_t i = 1; i < route.size(); ++i)
    length += std::hypot(route[i].x - route[i - 1].x, route[i].y - route[i - 1].y);
  return length;
}

// Appends p unless it repeats the last waypoint.
void Append(std::vector<Pose2D>* route, double x, double y) {
  if (!route->empty() && std::hypot(route->back().x - x, route->back().y - y) < 1e-9) return;
  route->push_back({x, y, 0.0});
}

// The corridor grid's route, over nodes (i, j) at (xs[i], ys[j]): from a start on the
// south corridor, `laps` times round the outer loop, then every inner north-south
// corridor (up one, along the edge, down the next), then every inner east-west one,
// then back to the start. Each leg runs along one corridor.
std::vector<Pose2D> GridRoute(const std::vector<double>& xs, const std::vector<double>& ys,
                              double start_x, int laps) {
  const int nx = static_cast<int>(xs.size()) - 1, ny = static_cast<int>(ys.size()) - 1;
  std::vector<Pose2D> route{{start_x, ys[0], 0.0}};
  int ci = 0, cj = 0;  // the current node, once the route reaches one
  auto go = [&](int i, int j) {
    if (i != ci && j != cj && route.size() > 1)
      throw std::logic_error("corridor route leg off the corridors");
    Append(&route, xs[i], ys[j]);
    ci = i;
    cj = j;
  };
  for (int lap = 0; lap < laps; ++lap) {
    go(nx, 0);
    go(nx, ny);
    go(0, ny);
    go(0, 0);
  }
  for (int i = 1; i < nx; ++i) {
    go(i, cj);
    go(i, cj == 0 ? ny : 0);
  }
  for (int j = 1; j < ny; ++j) {
    if (ci != 0 && ci != nx) go(2 * ci >= nx ? nx : 0, cj);  // along the edge to a side
    go(ci, j);
    go(ci == 0 ? nx : 0, j);
  }
  go(ci, 0);
  go(0, 0);
  Append(&route, start_x, ys[0]);
  return route;
}

// A door to cut through a room's front wall once every wall is drawn.
struct Door {
  bool along_x;  // the front wall runs along x (at y = front), else along y
  double centre, front, width;
};

// A row of rooms behind the corridor wall from `a` to `b` (along x when `along_x`, at
// y = `front`; along y at x = `front` otherwise), `depth` deep towards `inward` (+1 or
// -1): walls between rooms, a back wall, one door per room (appended to *doors, for the
// caller to cut last), furniture; each front glass with probability glass_p.
void RoomRow(PlanBuilder* plan, Rng* rng, bool along_x, double a, double b, double front,
             double depth, int inward, double glass_p, PlanStats* stats, std::vector<Door>* doors) {
  const double back = front + inward * depth;
  auto box = [&](double u0, double u1, double v0, double v1) {
    const double lo = std::min(v0, v1), hi = std::max(v0, v1);
    return along_x ? Box{u0, lo, u1, hi} : Box{lo, u0, hi, u1};
  };
  // Inside the walls: the front, the back and the walls at the row's ends stay.
  const double t = kWallThicknessM / 2;
  plan->Free(box(a + t, b - t, front + inward * t, back - inward * t));
  if (along_x)
    plan->WallH(a, b, back);
  else
    plan->WallV(back, a, b);
  double s = a;
  while (s < b - 1e-9) {
    double e = s + rng->UniformIn(3.0, 7.0);
    if (e > b - 3.0) e = b;  // the last room takes the rest
    ++stats->rooms;
    if (rng->Chance(glass_p)) {
      if (along_x)
        plan->WallH(s, e, front, true);
      else
        plan->WallV(front, s, e, true);
      ++stats->glass_walls;
      stats->glass_length_m += e - s;
    }
    if (e < b) {
      if (along_x)
        plan->WallV(e, std::min(front, back), std::max(front, back));
      else
        plan->WallH(std::min(front, back), std::max(front, back), e);
    }
    const double width = rng->UniformIn(0.9, 1.2);
    const double margin = 0.4 + width / 2;
    if (e - s > 2 * margin)
      doors->push_back({along_x, rng->UniformIn(s + margin, e - margin), front, width});
    // A table or cabinet away from the door's side of the room.
    const double fw = rng->UniformIn(0.6, 1.8), fd = rng->UniformIn(0.5, 1.0);
    if (rng->Chance(0.7) && e - s > fw + 0.8 && depth > fd + 1.4) {
      const double u = rng->UniformIn(s + 0.3, e - 0.3 - fw);
      const double v = back - inward * rng->UniformIn(0.3, depth - fd - 1.0);
      plan->Solid(box(u, u + fw, v, v - inward * fd));
    }
    s = e;
  }
}

// Pillars (or pilasters) of width_m standing depth_m out of the wall at `wall` (on y =
// wall running along x from a to b when along_x, else on x = wall along y), towards
// `inward` (+1 or -1), min_gap_m to max_gap_m apart. Returns how many.
int WallPillars(PlanBuilder* plan, Rng* rng, bool along_x, double a, double b, double wall,
                int inward, double width_m, double depth_m, double min_gap_m, double max_gap_m) {
  int n = 0;
  const double face = wall + inward * kWallThicknessM / 2;
  for (double u = a + rng->UniformIn(min_gap_m / 2, max_gap_m); u < b - 1.0;
       u += rng->UniformIn(min_gap_m, max_gap_m)) {
    const double v0 = std::min(face - inward * 0.05, face + inward * depth_m);
    const double v1 = std::max(face - inward * 0.05, face + inward * depth_m);
    plan->Solid(along_x ? Box{u - width_m / 2, v0, u + width_m / 2, v1}
                        : Box{v0, u - width_m / 2, v1, u + width_m / 2});
    ++n;
  }
  return n;
}

void CorridorPlan(Rng* rng, const SimulatorOptions& o, bool glass, World* w, PlanStats* st) {
  const double loop = rng->UniformIn(50.0, 400.0);
  const double f = rng->UniformIn(0.4, 0.65);
  const double cw = rng->UniformIn(1.6, 3.0);
  const double sum_w = f * loop / 2, sum_h = (1 - f) * loop / 2;
  int nx = rng->IntIn(1, std::clamp(static_cast<int>(sum_w / 12.0), 1, 3));
  int ny = rng->IntIn(1, std::clamp(static_cast<int>(sum_h / 12.0), 1, 2));
  const double start_off = 2.0;
  std::vector<double> xs, ys;
  std::vector<Pose2D> route;
  for (;;) {  // fewer blocks until the route fits
    xs.clear();
    ys.clear();
    for (int i = 0; i <= nx; ++i) xs.push_back(cw / 2 + i * sum_w / nx);
    for (int j = 0; j <= ny; ++j) ys.push_back(cw / 2 + j * sum_h / ny);
    st->laps = 1;
    route = GridRoute(xs, ys, xs[0] + start_off, 1);
    while (RouteLength(route) < kMinRouteM)
      route = GridRoute(xs, ys, xs[0] + start_off, ++st->laps);
    if (RouteLength(route) <= kMaxRouteM || (nx == 1 && ny == 1)) break;
    if (nx >= ny)
      --nx;
    else
      --ny;
  }
  st->blocks_x = nx;
  st->blocks_y = ny;
  st->corridor_width_m = cw;
  st->loop_length_m = 2 * (sum_w + sum_h);
  st->width_m = sum_w + cw;
  st->height_m = sum_h + cw;
  const double glass_p = glass ? rng->UniformIn(0.3, 0.6) : 0.0;
  PlanBuilder plan(w, st->width_m, st->height_m, o.resolution_m, glass);
  const double W = st->width_m, H = st->height_m;
  plan.OuterWalls(W, H);
  // Windows along the outer walls (glass worlds), then pillars standing out of them.
  if (glass) {
    for (int side = 0; side < 4; ++side) {
      const bool along_x = side < 2;
      const double len = along_x ? W : H, at = (side % 2 == 0) ? 0.0 : (along_x ? H : W);
      for (double u = rng->UniformIn(1.0, 4.0); u < len - 2.0; u += rng->UniformIn(1.0, 4.0)) {
        const double e = std::min(u + rng->UniformIn(2.0, 5.0), len - 1.0);
        if (rng->Chance(glass_p)) {
          if (along_x)
            plan.WallH(u, e, at, true);
          else
            plan.WallV(at, u, e, true);
          ++st->glass_walls;
          st->glass_length_m += e - u;
        }
        u = e;
      }
    }
  }
  st->pillars += WallPillars(&plan, rng, true, 0, W, 0, +1, 0.3, 0.25, 5, 15);
  st->pillars += WallPillars(&plan, rng, true, 0, W, H, -1, 0.3, 0.25, 5, 15);
  st->pillars += WallPillars(&plan, rng, false, 0, H, 0, +1, 0.3, 0.25, 5, 15);
  st->pillars += WallPillars(&plan, rng, false, 0, H, W, -1, 0.3, 0.25, 5, 15);
  // Blocks: the corridor walls round each, rooms along its sides, an unknown core.
  std::vector<Door> doors;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const double x0 = xs[i] + cw / 2, x1 = xs[i + 1] - cw / 2;
      const double y0 = ys[j] + cw / 2, y1 = ys[j + 1] - cw / 2;
      plan.Unknown({x0, y0, x1, y1});
      plan.WallH(x0, x1, y0);
      plan.WallH(x0, x1, y1);
      plan.WallV(x0, y0, y1);
      plan.WallV(x1, y0, y1);
      const double span = std::min(x1 - x0, y1 - y0);
      if (span < 6.0) continue;  // too small for rooms: a solid block
      const double d = std::min(rng->UniformIn(3.5, 6.0), span / 2);
      RoomRow(&plan, rng, true, x0, x1, y0, d, +1, glass_p, st, &doors);
      RoomRow(&plan, rng, true, x0, x1, y1, d, -1, glass_p, st, &doors);
      if (y1 - y0 - 2 * d >= 3.0) {
        RoomRow(&plan, rng, false, y0 + d, y1 - d, x0, d, +1, glass_p, st, &doors);
        RoomRow(&plan, rng, false, y0 + d, y1 - d, x1, d, -1, glass_p, st, &doors);
      }
    }
  }
  for (const Door& d : doors) {
    if (d.along_x)
      plan.DoorH(d.centre, d.front, d.width);
    else
      plan.DoorV(d.front, d.centre, d.width);
  }
  w->route = route;
}

double SegmentDistance(double px, double py, const Pose2D& a, const Pose2D& b) {
  const double dx = b.x - a.x, dy = b.y - a.y, l2 = dx * dx + dy * dy;
  const double t = l2 > 0 ? std::clamp(((px - a.x) * dx + (py - a.y) * dy) / l2, 0.0, 1.0) : 0.0;
  return std::hypot(px - (a.x + t * dx), py - (a.y + t * dy));
}

void HallPlan(Rng* rng, const SimulatorOptions& o, World* w, PlanStats* st) {
  const double h = rng->UniformIn(12.0, std::clamp(1.6 * o.max_range_m, 12.0, 40.0));
  const double wd = rng->UniformIn(h, std::min(60.0, 2.5 * h));
  const double off = rng->UniformIn(1.5, 3.0);
  st->width_m = wd;
  st->height_m = h;
  st->corridor_width_m = 0.0;
  st->loop_length_m = 2 * (wd + h - 4 * off);
  auto make_route = [&](int laps) {
    std::vector<Pose2D> r{{off + 2.0, off, 0.0}};
    for (int lap = 0; lap < laps; ++lap) {
      Append(&r, wd - off, off);
      Append(&r, wd - off, h - off);
      Append(&r, off, h - off);
      Append(&r, off, off);
    }
    Append(&r, off, h / 2);  // across the middle, then back along the south wall
    Append(&r, wd - off, h / 2);
    Append(&r, wd - off, off);
    Append(&r, off + 2.0, off);
    return r;
  };
  st->laps = 1;
  w->route = make_route(1);
  while (RouteLength(w->route) < kMinRouteM) w->route = make_route(++st->laps);
  PlanBuilder plan(w, wd, h, o.resolution_m, false);
  plan.WallH(0, wd, 0);
  plan.WallH(0, wd, h);
  plan.WallV(0, 0, h);
  plan.WallV(wd, 0, h);
  // Pilasters along the walls, shallower than the route's offset.
  const double pd = rng->UniformIn(0.2, 0.4);
  st->pillars += WallPillars(&plan, rng, true, 0, wd, 0, +1, 0.4, pd, 4, 10);
  st->pillars += WallPillars(&plan, rng, true, 0, wd, h, -1, 0.4, pd, 4, 10);
  st->pillars += WallPillars(&plan, rng, false, 0, h, 0, +1, 0.4, pd, 4, 10);
  st->pillars += WallPillars(&plan, rng, false, 0, h, wd, -1, 0.4, pd, 4, 10);
  // Free-standing pillars on a jittered lattice, none within 0.6 m of the route.
  const double spacing = rng->UniformIn(6.0, 12.0);
  for (double y = spacing / 2; y < h - 1.0; y += spacing) {
    for (double x = spacing / 2; x < wd - 1.0; x += spacing) {
      const double px = x + rng->UniformIn(-1.0, 1.0), py = y + rng->UniformIn(-1.0, 1.0);
      const double half = rng->UniformIn(0.3, 0.6) / 2;
      if (px < 1.0 || py < 1.0 || px > wd - 1.0 || py > h - 1.0) continue;
      bool clear = true;
      for (size_t k = 1; k < w->route.size() && clear; ++k)
        clear = SegmentDistance(px, py, w->route[k - 1], w->route[k]) > 0.6 + half * M_SQRT2;
      if (!clear) continue;
      plan.Solid({px - half, py - half, px + half, py + half});
      ++st->pillars;
    }
  }
}

void LongCorridorPlan(Rng* rng, const SimulatorOptions& o, World* w, PlanStats* st) {
  const double length = rng->UniformIn(30.0, 80.0), gap = rng->UniformIn(6.0, 12.0);
  const double cw = rng->UniformIn(1.6, 2.4);
  const std::vector<double> xs{cw / 2, cw / 2 + length}, ys{cw / 2, cw / 2 + gap};
  st->width_m = length + cw;
  st->height_m = gap + cw;
  st->corridor_width_m = cw;
  st->loop_length_m = 2 * (length + gap);
  st->blocks_x = st->blocks_y = 1;
  st->laps = 1;
  w->route = GridRoute(xs, ys, xs[0] + 2.0, 1);
  while (RouteLength(w->route) < kMinRouteM) w->route = GridRoute(xs, ys, xs[0] + 2.0, ++st->laps);
  PlanBuilder plan(w, st->width_m, st->height_m, o.resolution_m, false);
  const double W = st->width_m, H = st->height_m;
  plan.OuterWalls(W, H);
  plan.Unknown({cw, cw, W - cw, H - cw});
  plan.WallH(cw, W - cw, cw);
  plan.WallH(cw, W - cw, H - cw);
  plan.WallV(cw, cw, H - cw);
  plan.WallV(W - cw, cw, H - cw);
}

std::string Num(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::string SimulatorOptions::Validate() const {
  auto bad = [](const std::string& name, double v, const std::string& why) {
    std::ostringstream s;
    s << name << " = " << v << ": " << why;
    return s.str();
  };
  if (!(resolution_m >= 0.01 && resolution_m <= 0.5))
    return bad("resolution_m", resolution_m, "must be in [0.01, 0.5]");
  if (laps < 1 || laps > 20) return bad("laps", laps, "must be in [1, 20]");
  if (!(speed_mps > 0.0 && speed_mps <= 3.0))
    return bad("speed_mps", speed_mps, "must be in (0, 3]");
  if (!(max_turn_rate_radps > 0.0 && max_turn_rate_radps <= 6.0))
    return bad("max_turn_rate_radps", max_turn_rate_radps, "must be in (0, 6]");
  if (!(scan_rate_hz >= 0.5 && scan_rate_hz <= 50.0))
    return bad("scan_rate_hz", scan_rate_hz, "must be in [0.5, 50]");
  if (beams < 2 || beams > 2000) return bad("beams", beams, "must be in [2, 2000]");
  if (!(fov_deg >= 10.0 && fov_deg <= 360.0))
    return bad("fov_deg", fov_deg, "must be in [10, 360]");
  if (!(max_range_m >= 1.0 && max_range_m <= 200.0))
    return bad("max_range_m", max_range_m, "must be in [1, 200]");
  if (!(range_noise_m >= 0.0 && range_noise_m <= 1.0))
    return bad("range_noise_m", range_noise_m, "must be in [0, 1]");
  if (!(std::fabs(laser_offset_x_m) <= 0.5))
    return bad("laser_offset_x_m", laser_offset_x_m, "must be in [-0.5, 0.5]");
  if (!(std::fabs(odom_drift_trans) <= 0.5))
    return bad("odom_drift_trans", odom_drift_trans, "must be in [-0.5, 0.5]");
  if (!(std::fabs(odom_drift_rot) <= 0.5))
    return bad("odom_drift_rot", odom_drift_rot, "must be in [-0.5, 0.5]");
  if (!(std::fabs(odom_drift_curvature_deg_per_m) <= 10.0))
    return bad("odom_drift_curvature_deg_per_m", odom_drift_curvature_deg_per_m,
               "must be in [-10, 10]");
  if (!(odom_noise_trans >= 0.0 && odom_noise_trans <= 0.5))
    return bad("odom_noise_trans", odom_noise_trans, "must be in [0, 0.5]");
  if (!(odom_noise_rot >= 0.0 && odom_noise_rot <= 0.5))
    return bad("odom_noise_rot", odom_noise_rot, "must be in [0, 0.5]");
  if (!(odom_noise_rot_deg_per_m >= 0.0 && odom_noise_rot_deg_per_m <= 10.0))
    return bad("odom_noise_rot_deg_per_m", odom_noise_rot_deg_per_m, "must be in [0, 10]");
  if (!(start_time_s >= 0.0 && start_time_s < 1e10))
    return bad("start_time_s", start_time_s, "must be in [0, 1e10)");
  return "";
}

const char* ToString(WorldKind kind) {
  switch (kind) {
    case WorldKind::kOffice:
      return "office";
    case WorldKind::kCorridors:
      return "corridors";
    case WorldKind::kHall:
      return "hall";
    case WorldKind::kLongCorridor:
      return "long_corridor";
    case WorldKind::kGlass:
      return "glass";
  }
  return "?";
}

World OfficeWorld(const SimulatorOptions& o) {
  World w;
  w.kind = WorldKind::kOffice;
  w.map = BuildOfficeWorld(o.resolution_m);
  w.route = Route(o);
  w.facts = {{"world", "office"},
             {"kind", "office"},
             {"width_m", Num(kWorldW, 1)},
             {"height_m", Num(kWorldH, 1)},
             {"loop_length_m", Num(2 * (34.0 + 14.0), 1)},
             {"laps", std::to_string(o.laps)},
             {"enter_room", o.enter_room ? "1" : "0"},
             {"route_length_m", Num(RouteLength(w.route), 1)}};
  return w;
}

World DrawRandomWorld(uint64_t world_seed, SimulatorOptions* robot) {
  Rng rng(MixSeed(world_seed));
  SimulatorOptions& o = *robot;
  // The robot first: the hall's size depends on its laser's range.
  static const int kBeams[] = {180, 361, 720};
  static const double kFovDeg[] = {180.0, 240.0, 270.0};
  o.beams = kBeams[rng.IntIn(0, 2)];
  o.fov_deg = kFovDeg[rng.IntIn(0, 2)];
  o.max_range_m = std::round(10.0 * 8.0 * std::pow(10.0, rng.Uniform())) / 10.0;
  o.range_noise_m = rng.UniformIn(0.005, 0.03);
  o.laser_offset_x_m = rng.UniformIn(0.0, 0.3);
  o.speed_mps = rng.UniformIn(0.3, 1.0);
  o.scan_rate_hz = rng.UniformIn(5.0, 10.0);
  o.odom_drift_trans = rng.UniformIn(-0.05, 0.05);
  o.odom_drift_rot = rng.UniformIn(-0.05, 0.05);
  o.odom_drift_curvature_deg_per_m = rng.UniformIn(-1.0, 1.0);
  o.odom_noise_trans = rng.UniformIn(0.005, 0.05);
  o.odom_noise_rot = rng.UniformIn(0.005, 0.05);
  o.odom_noise_rot_deg_per_m = rng.UniformIn(0.05, 0.5);

  static const WorldKind kKinds[] = {WorldKind::kCorridors, WorldKind::kHall,
                                     WorldKind::kLongCorridor, WorldKind::kGlass};
  World w;
  w.kind = kKinds[rng.IntIn(0, 3)];
  PlanStats st;
  switch (w.kind) {
    case WorldKind::kCorridors:
    case WorldKind::kGlass:
      CorridorPlan(&rng, o, w.kind == WorldKind::kGlass, &w, &st);
      break;
    case WorldKind::kHall:
      HallPlan(&rng, o, &w, &st);
      break;
    case WorldKind::kLongCorridor:
      LongCorridorPlan(&rng, o, &w, &st);
      break;
    case WorldKind::kOffice:
      throw std::logic_error("the office is not a random world");
  }
  // Start facing the first waypoint.
  w.route[0].theta = std::atan2(w.route[1].y - w.route[0].y, w.route[1].x - w.route[0].x);
  st.route_length_m = RouteLength(w.route);
  // At most kMaxScans scans: a slower scan rate first, then a faster robot.
  if (st.route_length_m * o.scan_rate_hz / o.speed_mps > kMaxScans) {
    o.scan_rate_hz = std::max(5.0, kMaxScans * o.speed_mps / st.route_length_m);
    o.speed_mps = std::max(o.speed_mps, st.route_length_m * o.scan_rate_hz / kMaxScans);
  }
  w.facts = {{"world", "random"},
             {"world_seed", std::to_string(world_seed)},
             {"kind", ToString(w.kind)},
             {"width_m", Num(st.width_m, 1)},
             {"height_m", Num(st.height_m, 1)},
             {"loop_length_m", Num(st.loop_length_m, 1)},
             {"blocks", std::to_string(st.blocks_x) + "x" + std::to_string(st.blocks_y)},
             {"corridor_width_m", Num(st.corridor_width_m, 2)},
             {"rooms", std::to_string(st.rooms)},
             {"pillars", std::to_string(st.pillars)},
             {"glass_walls", std::to_string(st.glass_walls)},
             {"glass_length_m", Num(st.glass_length_m, 1)},
             {"laps", std::to_string(st.laps)},
             {"route_length_m", Num(st.route_length_m, 1)}};
  return w;
}

mrpt::maps::COccupancyGridMap2D BuildOfficeWorld(double res) {
  mrpt::maps::COccupancyGridMap2D g(-kMargin, kWorldW + kMargin, -kMargin, kWorldH + kMargin, res);
  g.fill(0.5f);
  Fill(&g, {0, 0, kWorldW, kWorldH}, kFree);
  // Outer walls.
  WallH(&g, 0, kWorldW, 0);
  WallH(&g, 0, kWorldW, kWorldH);
  WallV(&g, 0, 0, kWorldH);
  WallV(&g, kWorldW, 0, kWorldH);
  // Ring corridor between [4,40]x[4,20] and [6,38]x[6,18]; its outer boundary runs on
  // to the outer walls to close off the side rooms.
  WallH(&g, 0, kWorldW, 4);
  WallH(&g, 0, kWorldW, 20);
  WallV(&g, 4, 4, 20);
  WallV(&g, 40, 4, 20);
  WallH(&g, 6, 38, 6);
  WallH(&g, 6, 38, 18);
  WallV(&g, 6, 6, 18);
  WallV(&g, 38, 6, 18);
  // Inner rooms: 4 x 2 of 8 m x 6 m.
  for (double x : {14.0, 22.0, 30.0}) WallV(&g, x, 6, 18);
  WallH(&g, 6, 38, 12);
  // Outer rooms: four south, four north, two west, two east.
  for (double x : {12.0, 22.0, 32.0}) {
    WallV(&g, x, 0, 4);
    WallV(&g, x, 20, 24);
  }
  WallH(&g, 0, 4, 12);
  WallH(&g, 40, 44, 12);
  // Doors.
  for (double x : {10.0, 18.0, 26.0, 34.0}) {
    DoorH(&g, x, 6);
    DoorH(&g, x, 18);
  }
  for (double x : {8.0, 17.0, 27.0, 36.0}) {
    DoorH(&g, x, 4);
    DoorH(&g, x, 20);
  }
  for (double y : {8.0, 16.0}) {
    DoorV(&g, 4, y);
    DoorV(&g, 40, y);
  }
  // Pillars standing 0.3 m out of the corridor's outer walls: features along otherwise
  // featureless corridors.
  for (double x : {13.0, 24.5, 31.0}) Fill(&g, {x - 0.15, 4.0, x + 0.15, 4.3}, kWall);
  for (double x : {11.5, 21.0, 33.5}) Fill(&g, {x - 0.15, 19.7, x + 0.15, 20.0}, kWall);
  for (double y : {10.0, 14.5}) Fill(&g, {39.7, y - 0.15, 40.0, y + 0.15}, kWall);
  Fill(&g, {4.0, 11.0, 4.3, 11.3}, kWall);
  // Furniture: a table and a cabinet in every inner room, tables in the outer rooms.
  for (double x0 : {6.0, 14.0, 22.0, 30.0}) {
    Fill(&g, {x0 + 1.0, 10.0, x0 + 2.6, 10.8}, kWall);   // south row table
    Fill(&g, {x0 + 6.5, 11.4, x0 + 7.8, 11.85}, kWall);  // south row cabinet
    Fill(&g, {x0 + 4.5, 13.2, x0 + 6.1, 14.0}, kWall);   // north row table
    Fill(&g, {x0 + 0.2, 16.0, x0 + 0.65, 17.5}, kWall);  // north row cabinet
  }
  for (double x0 : {1.0, 14.0, 24.0, 34.0}) {
    Fill(&g, {x0 + 1.0, 1.0, x0 + 2.2, 2.0}, kWall);
    Fill(&g, {x0 + 3.0, 22.0, x0 + 4.2, 23.0}, kWall);
  }
  Fill(&g, {1.0, 6.0, 2.0, 7.0}, kWall);
  Fill(&g, {42.0, 17.0, 43.0, 18.0}, kWall);
  return g;
}

SimulatedRun Simulate(const SimulatorOptions& o) { return Simulate(o, OfficeWorld(o)); }

SimulatedRun Simulate(const SimulatorOptions& o, const World& w) {
  if (const std::string err = o.Validate(); !err.empty())
    throw std::invalid_argument("simulator option " + err);
  if (w.route.size() < 2) throw std::invalid_argument("world route needs at least 2 waypoints");
  const auto& world = w.map;
  const auto& route = w.route;
  Rng rng(o.seed);
  SimulatedRun run;

  // The laser: beam i at -fov/2 + i * step, the CARMEN convention. MRPT spreads N beams
  // evenly over its aperture centred on the sensor's yaw, so give it an aperture of
  // (N-1) steps and yaw the sensor to the middle beam's bearing: -step/2 for an even
  // count, 0 for an odd one.
  const double fov = M_PI * (o.fov_deg / 180.0);
  const bool even = o.beams % 2 == 0;
  const double step = even ? fov / o.beams : fov / (o.beams - 1);
  mrpt::obs::CObservation2DRangeScan obs;
  obs.aperture = static_cast<float>((o.beams - 1) * step);
  obs.rightToLeft = true;
  obs.maxRange = static_cast<float>(o.max_range_m);
  obs.sensorPose = mrpt::poses::CPose3D(o.laser_offset_x_m, 0, 0, even ? -step / 2 : 0.0, 0, 0);

  // Finer ray steps than MRPT's default (0.8 cells), so ranges are quantised to 1 cm
  // rather than 4 cm. (A process-wide static; restored below.) MRPT 2.5 counts its
  // range limit in steps of one cell, not in ray steps, so a ray would stop at
  // max_range * step: ask for max_range / step and cut at max_range ourselves below,
  // which is right whether or not a later MRPT fixes that.
  constexpr double kRayStepCells = 0.2;
  const double saved_step = mrpt::maps::COccupancyGridMap2D::RAYTRACE_STEP_SIZE_IN_CELL_UNITS;
  mrpt::maps::COccupancyGridMap2D::RAYTRACE_STEP_SIZE_IN_CELL_UNITS = kRayStepCells;
  obs.maxRange = static_cast<float>(o.max_range_m / kRayStepCells + 1.0);
  struct Restore {
    double v;
    ~Restore() { mrpt::maps::COccupancyGridMap2D::RAYTRACE_STEP_SIZE_IN_CELL_UNITS = v; }
  } restore{saved_step};
  mrpt::obs::CObservation2DRangeScan glass_obs = obs;  // the same laser in the glass view

  const int substeps = 10;
  const double dt = 1.0 / (o.scan_rate_hz * substeps);
  Pose2D truth{route[0].x, route[0].y, route[0].theta};
  Pose2D odom{0.0, 0.0, 0.0};  // odometry starts at its own origin, as real robots do
  Pose2D prev_truth = truth;
  size_t target = 1;
  const double max_time_s = 7200.0;
  for (long k = 0;; ++k) {
    const double t = k / o.scan_rate_hz;
    if (t > max_time_s) throw std::logic_error("simulated robot did not finish its route");
    if (k > 0) {
      // Odometry for the interval since the previous scan.
      const Pose2D d = Between(prev_truth, truth);
      const double dist = std::hypot(d.x, d.y);
      Pose2D m;
      m.x = d.x * (1.0 + o.odom_drift_trans) + rng.Gaussian() * o.odom_noise_trans * dist;
      m.y = d.y * (1.0 + o.odom_drift_trans) + rng.Gaussian() * o.odom_noise_trans * dist;
      m.theta =
          d.theta * (1.0 + o.odom_drift_rot) + o.odom_drift_curvature_deg_per_m * kDeg * dist +
          rng.Gaussian() *
              (o.odom_noise_rot * std::fabs(d.theta) + o.odom_noise_rot_deg_per_m * kDeg * dist);
      odom = Compose(odom, m);
      run.path_length_m += dist;
    }
    prev_truth = truth;

    const mrpt::poses::CPose2D at(truth.x, truth.y, truth.theta);
    world.laserScanSimulator(obs, at, 0.6f, o.beams, 0.0f);
    if (w.has_glass) w.glass_view.laserScanSimulator(glass_obs, at, 0.6f, o.beams, 0.0f);
    LaserScan scan;
    scan.ipc_timestamp = o.start_time_s + t;
    scan.odom = odom;
    scan.laser_offset = {o.laser_offset_x_m, 0.0, 0.0};
    scan.angle_min_rad = -fov / 2;
    scan.angle_increment_rad = step;
    scan.max_range_m = o.max_range_m;
    scan.ranges_m.resize(o.beams);
    scan.valid.resize(o.beams);
    scan.source = "sim#" + std::to_string(k);
    for (int i = 0; i < o.beams; ++i) {
      double r = obs.getScanRange(i);
      bool hit = obs.getScanRangeValidity(i) && r < o.max_range_m;
      // Glass: the beam got further with the glass taken out, so it ended on glass.
      if (hit && w.has_glass &&
          (!glass_obs.getScanRangeValidity(i) || glass_obs.getScanRange(i) > r + 0.05)) {
        hit = false;
        ++run.glass_beams;
      }
      if (hit) {
        r += rng.Gaussian() * o.range_noise_m;
        // Stay a hit: strictly below the max range once printed with 3 decimals.
        r = std::min(std::max(r, 0.001), o.max_range_m - 0.01);
      } else {
        r = o.max_range_m;
        ++run.max_range_beams;
      }
      scan.ranges_m[i] = static_cast<float>(r);
      scan.valid[i] = hit ? 1 : 0;
    }
    run.scans.push_back(std::move(scan));
    run.truth.push_back({o.start_time_s + t, truth});
    if (target >= route.size()) break;

    // Drive to the next scan: turn towards the waypoint, slow down for sharp turns and
    // on arrival, so the robot turns on the spot at corners and passes doors straight.
    for (int s = 0; s < substeps && target < route.size(); ++s) {
      const double dx = route[target].x - truth.x, dy = route[target].y - truth.y;
      const double dist = std::hypot(dx, dy);
      if (dist < 0.1) {
        ++target;
        continue;
      }
      const double err = NormalizeAngle(std::atan2(dy, dx) - truth.theta);
      const double w = std::clamp(2.0 * err, -o.max_turn_rate_radps, o.max_turn_rate_radps);
      double v = std::fabs(err) > 30 * kDeg ? 0.0 : o.speed_mps * std::cos(err);
      v = std::min(v, 0.2 + dist);
      truth.x += v * dt * std::cos(truth.theta + 0.5 * w * dt);
      truth.y += v * dt * std::sin(truth.theta + 0.5 * w * dt);
      truth.theta = NormalizeAngle(truth.theta + w * dt);
    }
  }

  // Relations, as Kümmerle's are made: between scans about 1 m or 0.5 rad apart along the
  // path (and each anchor to the one after next), plus, for every anchor, every earlier
  // anchor at least 30 s before it within 2 m and 45 deg (loop closures).
  std::vector<size_t> anchors{0};
  double travelled = 0.0, turned = 0.0;
  for (size_t i = 1; i < run.truth.size(); ++i) {
    const Pose2D d = Between(run.truth[i - 1].pose, run.truth[i].pose);
    travelled += std::hypot(d.x, d.y);
    turned += std::fabs(d.theta);
    if (travelled >= 1.0 || turned >= 0.5) {
      anchors.push_back(i);
      travelled = turned = 0.0;
    }
  }
  for (size_t a = 0; a + 1 < anchors.size(); ++a) {
    run.relations.push_back(MakeRelation(run.truth, anchors[a], anchors[a + 1]));
    if (a + 2 < anchors.size())
      run.relations.push_back(MakeRelation(run.truth, anchors[a], anchors[a + 2]));
  }
  for (size_t b = 0; b < anchors.size(); ++b) {
    const auto& pb = run.truth[anchors[b]];
    for (size_t a = 0; a < b; ++a) {
      const auto& pa = run.truth[anchors[a]];
      if (pb.ipc_timestamp - pa.ipc_timestamp < 30.0) break;  // anchors are in time order
      const double dist = std::hypot(pa.pose.x - pb.pose.x, pa.pose.y - pb.pose.y);
      if (dist < 2.0 && std::fabs(NormalizeAngle(pa.pose.theta - pb.pose.theta)) < 45 * kDeg)
        run.relations.push_back(MakeRelation(run.truth, anchors[a], anchors[b]));
    }
  }
  return run;
}

namespace {

// Writes the five files of WriteSimulation; a random world's header lists its facts.
void WriteRunFiles(const SimulatedRun& run, const SimulatorOptions& o,
                   const mrpt::maps::COccupancyGridMap2D& world,
                   const std::vector<std::pair<std::string, std::string>>* facts,
                   const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create directory (" + ec.message() + ")");
  const double t0 = o.start_time_s;
  std::string out;
  if (facts == nullptr) {
    out = "# CARMEN Logfile written by fogslam simulate (built-in office world)\n";
  } else {
    out = "# CARMEN Logfile written by fogslam simulate (random world)\n";
    for (const auto& [key, value] : *facts) out += "# world " + key + " " + value + "\n";
  }
  char header[1024];
  std::snprintf(header, sizeof(header),
                "# seed %llu laps %d scan_rate_hz %g speed_mps %g range_noise_m %g\n"
                "# odom_drift_trans %g odom_drift_rot %g odom_drift_curvature_deg_per_m %g\n"
                "# odom_noise_trans %g odom_noise_rot %g odom_noise_rot_deg_per_m %g\n"
                "# message_name [message contents] ipc_timestamp ipc_hostname logger_timestamp\n"
                "# message formats defined: PARAM FLASER\n"
                "# PARAM param_name param_value\n"
                "# FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta\n",
                static_cast<unsigned long long>(o.seed), o.laps, o.scan_rate_hz, o.speed_mps,
                o.range_noise_m, o.odom_drift_trans, o.odom_drift_rot,
                o.odom_drift_curvature_deg_per_m, o.odom_noise_trans, o.odom_noise_rot,
                o.odom_noise_rot_deg_per_m);
  out += header;
  out += Fmt("PARAM robot_frontlaser_offset %.3f", o.laser_offset_x_m) +
         Fmt(" %.6f nohost 0.000000\n", t0);
  out +=
      Fmt("PARAM robot_front_laser_max %.3f", o.max_range_m) + Fmt(" %.6f nohost 0.000000\n", t0);
  // FLASER has no field of view: readers assume 180 degrees unless told.
  if (o.fov_deg != 180.0)
    out += Fmt("PARAM laser_front_laser_fov %.6g", o.fov_deg) + Fmt(" %.6f nohost 0.000000\n", t0);
  std::string line;
  char buf[64];
  for (const auto& s : run.scans) {
    line = "FLASER " + std::to_string(s.ranges_m.size());
    for (size_t i = 0; i < s.ranges_m.size(); ++i) {
      std::snprintf(buf, sizeof(buf), " %.3f", s.valid[i] ? s.ranges_m[i] : s.max_range_m);
      line += buf;
    }
    const Pose2D laser = Compose(s.odom, s.laser_offset);
    std::snprintf(buf, sizeof(buf), " %.6f %.6f %.6f", laser.x, laser.y, laser.theta);
    line += buf;
    std::snprintf(buf, sizeof(buf), " %.6f %.6f %.6f", s.odom.x, s.odom.y, s.odom.theta);
    line += buf;
    std::snprintf(buf, sizeof(buf), " %.6f nohost %.6f\n", s.ipc_timestamp, s.ipc_timestamp - t0);
    line += buf;
    out += line;
  }
  WriteFileAtomically(dir + "/sim.clf", out);
  WriteTrajectory(run.truth, dir + "/truth.txt");
  WriteRelations(run.relations, dir + "/sim.relations");
  WriteMapPgmYaml(world, dir + "/world");
}

}  // namespace

void WriteSimulation(const SimulatedRun& run, const SimulatorOptions& o,
                     const mrpt::maps::COccupancyGridMap2D& world, const std::string& dir) {
  WriteRunFiles(run, o, world, nullptr, dir);
}

void WriteSimulation(const SimulatedRun& run, const SimulatorOptions& o, const World& world,
                     const std::string& dir) {
  const auto facts = WorldFacts(run, o, world);
  WriteRunFiles(run, o, world.map, world.kind == WorldKind::kOffice ? nullptr : &facts, dir);
  std::string text;
  for (const auto& [key, value] : facts) text += key + " " + value + "\n";
  WriteFileAtomically(dir + "/world.txt", text);
}

std::vector<std::pair<std::string, std::string>> WorldFacts(const SimulatedRun& run,
                                                            const SimulatorOptions& o,
                                                            const World& world) {
  auto facts = world.facts;
  size_t loop_closures = 0;
  for (const auto& r : run.relations) loop_closures += r.t2 - r.t1 >= 30.0;
  const std::vector<std::pair<std::string, std::string>> robot = {
      {"beams", std::to_string(o.beams)},
      {"fov_deg", Num(o.fov_deg, 1)},
      {"max_range_m", Num(o.max_range_m, 1)},
      {"range_noise_m", Num(o.range_noise_m, 4)},
      {"laser_offset_x_m", Num(o.laser_offset_x_m, 3)},
      {"speed_mps", Num(o.speed_mps, 3)},
      {"scan_rate_hz", Num(o.scan_rate_hz, 3)},
      {"odom_drift_trans", Num(o.odom_drift_trans, 4)},
      {"odom_drift_rot", Num(o.odom_drift_rot, 4)},
      {"odom_drift_curvature_deg_per_m", Num(o.odom_drift_curvature_deg_per_m, 4)},
      {"odom_noise_trans", Num(o.odom_noise_trans, 4)},
      {"odom_noise_rot", Num(o.odom_noise_rot, 4)},
      {"odom_noise_rot_deg_per_m", Num(o.odom_noise_rot_deg_per_m, 4)},
      {"seed", std::to_string(o.seed)},
      {"scans", std::to_string(run.scans.size())},
      {"path_length_m", Num(run.path_length_m, 1)},
      {"no_return_beams", std::to_string(run.max_range_beams)},
      {"glass_beams", std::to_string(run.glass_beams)},
      {"relations", std::to_string(run.relations.size())},
      {"loop_closure_relations", std::to_string(loop_closures)}};
  facts.insert(facts.end(), robot.begin(), robot.end());
  return facts;
}

std::string DescribeWorld(const SimulatorOptions& o, const World& world) {
  auto fact = [&](const std::string& key) {
    for (const auto& [k, v] : world.facts)
      if (k == key) return v;
    return std::string("?");
  };
  char buf[512];
  std::string where = ToString(world.kind);
  if (world.kind != WorldKind::kOffice) where += " (world seed " + fact("world_seed") + ")";
  std::string plan =
      fact("width_m") + " m x " + fact("height_m") + " m, loop " + fact("loop_length_m") + " m";
  if (world.kind == WorldKind::kCorridors || world.kind == WorldKind::kGlass)
    plan += ", " + fact("blocks") + " blocks";
  if (world.kind == WorldKind::kGlass) plan += ", " + fact("glass_length_m") + " m of glass";
  std::snprintf(buf, sizeof(buf),
                "%s: %s, route %s m; laser %d beams over %.0f deg, %.1f m; %.2f m/s, %.1f Hz; "
                "odometry scale %+.1f %%, turn %+.1f %%, drift %+.2f deg/m",
                where.c_str(), plan.c_str(), fact("route_length_m").c_str(), o.beams, o.fov_deg,
                o.max_range_m, o.speed_mps, o.scan_rate_hz, 100 * o.odom_drift_trans,
                100 * o.odom_drift_rot, o.odom_drift_curvature_deg_per_m);
  return buf;
}

}  // namespace fogslam_io
