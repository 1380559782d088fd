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

SimulatedRun Simulate(const SimulatorOptions& o) {
  if (const std::string err = o.Validate(); !err.empty())
    throw std::invalid_argument("simulator option " + err);
  const auto world = BuildOfficeWorld(o.resolution_m);
  const auto route = Route(o);
  Rng rng(o.seed);
  SimulatedRun run;

  // The laser: beam i at -90 deg + i * step, the CARMEN convention. MRPT spreads N beams
  // evenly over its aperture centred on the sensor's yaw, so give it an aperture of
  // (N-1) steps and yaw the sensor by -step/2.
  const double step = (o.beams % 2 == 0) ? M_PI / o.beams : M_PI / (o.beams - 1);
  mrpt::obs::CObservation2DRangeScan obs;
  obs.aperture = static_cast<float>((o.beams - 1) * step);
  obs.rightToLeft = true;
  obs.maxRange = static_cast<float>(o.max_range_m);
  obs.sensorPose = mrpt::poses::CPose3D(o.laser_offset_x_m, 0, 0, -step / 2, 0, 0);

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

  const int substeps = 10;
  const double dt = 1.0 / (o.scan_rate_hz * substeps);
  Pose2D truth{route[0].x, route[0].y, 0.0};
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

    world.laserScanSimulator(obs, mrpt::poses::CPose2D(truth.x, truth.y, truth.theta), 0.6f,
                             o.beams, 0.0f);
    LaserScan scan;
    scan.ipc_timestamp = o.start_time_s + t;
    scan.odom = odom;
    scan.laser_offset = {o.laser_offset_x_m, 0.0, 0.0};
    scan.angle_min_rad = -M_PI / 2;
    scan.angle_increment_rad = step;
    scan.max_range_m = o.max_range_m;
    scan.ranges_m.resize(o.beams);
    scan.valid.resize(o.beams);
    scan.source = "sim#" + std::to_string(k);
    for (int i = 0; i < o.beams; ++i) {
      double r = obs.getScanRange(i);
      const bool hit = obs.getScanRangeValidity(i) && r < o.max_range_m;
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

void WriteSimulation(const SimulatedRun& run, const SimulatorOptions& o,
                     const mrpt::maps::COccupancyGridMap2D& world, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create directory (" + ec.message() + ")");
  const double t0 = o.start_time_s;
  char header[1024];
  std::snprintf(header, sizeof(header),
                "# CARMEN Logfile written by fogslam simulate (built-in office world)\n"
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
  std::string out = header;
  out += Fmt("PARAM robot_frontlaser_offset %.3f", o.laser_offset_x_m) +
         Fmt(" %.6f nohost 0.000000\n", t0);
  out +=
      Fmt("PARAM robot_front_laser_max %.3f", o.max_range_m) + Fmt(" %.6f nohost 0.000000\n", t0);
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

}  // namespace fogslam_io
