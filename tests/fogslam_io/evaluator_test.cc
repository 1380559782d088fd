#include "fogslam_io/evaluator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <tuple>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "fogslam_io/simulator.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::RunFogslam;
using fogslam_test::RunShell;
using fogslam_test::TempDir;

constexpr double kDeg = M_PI / 180.0;

// Ten scans on a curve; odometry = truth seen from a drifted start, so odometry
// increments are exact.
struct Toy {
  std::vector<ScanOdometry> scans;
  std::vector<Pose2D> truth;
};
Toy MakeToy() {
  Toy t;
  Pose2D p{1.0, 2.0, 0.3};
  const Pose2D odom_origin{-4.0, 7.0, 1.1};
  for (int i = 0; i < 10; ++i) {
    t.truth.push_back(p);
    t.scans.push_back({100.0 + 0.2 * i, Compose(odom_origin, p)});
    p = Compose(p, {0.4, 0.05 * i, 0.1 * (i % 3) - 0.05});
  }
  return t;
}

Relation Rel(const Toy& t, int a, int b, const Pose2D& perturb = {}) {
  Relation r;
  r.t1 = t.scans[a].ipc_timestamp;
  r.t2 = t.scans[b].ipc_timestamp;
  r.delta = Compose(Between(t.truth[a], t.truth[b]), perturb);
  return r;
}

TEST(EvaluatorTest, TruthGivesZeroAndPerturbedRelationsGiveTheirOffset) {
  const Toy t = MakeToy();
  std::vector<Relation> exact, off;
  const Pose2D eps{0.3, 0.4, 10 * kDeg};  // |xy| = 0.5 m, 10 deg
  for (int a = 0; a < 9; ++a) {
    exact.push_back(Rel(t, a, a + 1));
    off.push_back(Rel(t, a, 9 - a / 2, eps));
  }
  const auto e0 = EvaluateRelations(t.scans, t.truth, exact);
  EXPECT_EQ(e0.relations, 9u);
  EXPECT_NEAR(e0.trans_mean_m, 0.0, 1e-12);
  EXPECT_NEAR(e0.rot_mean_deg, 0.0, 1e-9);
  // δ* = δ ⊕ ε: e = δ*⁻¹ ⊕ δ = ε⁻¹, so every relation is off by exactly |ε|.
  const auto e1 = EvaluateRelations(t.scans, t.truth, off);
  EXPECT_NEAR(e1.trans_mean_m, 0.5, 1e-12);
  EXPECT_NEAR(e1.trans_std_m, 0.0, 1e-12);
  EXPECT_NEAR(e1.rot_mean_deg, 10.0, 1e-9);
  EXPECT_NEAR(e1.rot_std_deg, 0.0, 1e-9);
  // Half exact, half off: mean |ε|/2 and *population* std |ε|/2 (sample std would be
  // larger by sqrt(n/(n-1))).
  std::vector<Relation> mixed;
  for (int a = 0; a < 4; ++a) {
    mixed.push_back(Rel(t, a, a + 2));
    mixed.push_back(Rel(t, a, a + 3, eps));
  }
  const auto e2 = EvaluateRelations(t.scans, t.truth, mixed);
  EXPECT_NEAR(e2.trans_mean_m, 0.25, 1e-12);
  EXPECT_NEAR(e2.trans_std_m, 0.25, 1e-12);
  EXPECT_NEAR(e2.rot_mean_deg, 5.0, 1e-9);
  EXPECT_NEAR(e2.rot_std_deg, 5.0, 1e-9);
  EXPECT_NEAR(e2.trans_max_m, 0.5, 1e-12);
}

TEST(EvaluatorTest, RigidTransformGivesZeroScaleGivesKnownError) {
  const Toy t = MakeToy();
  std::vector<Relation> rels;
  for (int a = 0; a < 10; ++a)
    for (int b = a + 1; b < 10; b += 2) rels.push_back(Rel(t, a, b));
  const Pose2D g{5.0, -3.0, 2.0};
  std::vector<Pose2D> moved, scaled;
  const double k = 1.1;
  double mean_len = 0.0;
  for (const auto& p : t.truth) {
    moved.push_back(Compose(g, p));
    scaled.push_back({k * p.x, k * p.y, p.theta});
  }
  for (const auto& r : rels) mean_len += std::hypot(r.delta.x, r.delta.y) / rels.size();
  const auto e = EvaluateRelations(t.scans, moved, rels);
  EXPECT_NEAR(e.trans_mean_m, 0.0, 1e-12);
  EXPECT_NEAR(e.rot_mean_deg, 0.0, 1e-9);
  // Scaling positions by k scales every relation's translation by k: error (k-1)|δ|.
  const auto s = EvaluateRelations(t.scans, scaled, rels);
  EXPECT_NEAR(s.trans_mean_m, (k - 1) * mean_len, 1e-12);
  EXPECT_NEAR(s.rot_mean_deg, 0.0, 1e-9);
}

TEST(EvaluatorTest, UnprocessedScansAreCompletedFromOdometry) {
  const Toy t = MakeToy();
  // Only scans 3 and 7 processed, with poses that are deliberately not the truth.
  const Pose2D x3{10.0, 0.0, 0.5}, x7{-2.0, 4.0, -1.0};
  const std::vector<TrajectoryRow> traj = {{t.scans[3].ipc_timestamp + 5e-5, x3},
                                           {t.scans[7].ipc_timestamp - 5e-5, x7}};
  size_t first = 99;
  const auto poses = CompleteTrajectory(t.scans, traj, &first);
  EXPECT_EQ(first, 3u);
  ASSERT_EQ(poses.size(), 10u);
  for (int s = 0; s < 10; ++s) {
    const int p = s < 3 ? 3 : s < 7 ? 3 : 7;  // before the first: from the first
    const Pose2D base = p == 3 ? x3 : x7;
    const Pose2D want = Compose(base, Between(t.scans[p].odom, t.scans[s].odom));
    EXPECT_NEAR(poses[s].x, want.x, 1e-12) << s;
    EXPECT_NEAR(poses[s].y, want.y, 1e-12) << s;
    EXPECT_NEAR(NormalizeAngle(poses[s].theta - want.theta), 0.0, 1e-12) << s;
  }
  // Exact odometry: relations among scans 3..6 (all completed from scan 3) are exact
  // whatever x3 is.
  const auto e = EvaluateRelations(t.scans, poses, {Rel(t, 3, 6), Rel(t, 4, 5), Rel(t, 0, 2)});
  EXPECT_NEAR(e.trans_mean_m, 0.0, 1e-9);

  EXPECT_THROW(CompleteTrajectory(t.scans, {{555.0, {}}}, nullptr), std::invalid_argument);
  EXPECT_THROW(CompleteTrajectory(t.scans, {}, nullptr), std::invalid_argument);
  EXPECT_THROW(CompleteTrajectory(t.scans, {traj[0], traj[0]}, nullptr), std::invalid_argument);
}

TEST(EvaluatorTest, RelationRowsNameTheirScansAndWhereEachEndCameFrom) {
  const Toy t = MakeToy();
  const Pose2D x3{10.0, 0.0, 0.5}, x7{-2.0, 4.0, -1.0};
  const std::vector<TrajectoryRow> traj = {{t.scans[3].ipc_timestamp, x3},
                                           {t.scans[7].ipc_timestamp, x7}};
  std::vector<bool> processed;
  const auto poses = CompleteTrajectory(t.scans, traj, nullptr, &processed);
  ASSERT_EQ(processed.size(), 10u);
  for (int s = 0; s < 10; ++s) EXPECT_EQ(processed[s], s == 3 || s == 7) << s;
  const auto e = EvaluateRelations(t.scans, poses,
                                   {Rel(t, 3, 7), Rel(t, 4, 5, {0.3, -0.4, 0.0}), Rel(t, 7, 8)});
  ASSERT_EQ(e.rows.size(), 3u);
  EXPECT_EQ(e.rows[1].scan_a, 4u);
  EXPECT_EQ(e.rows[1].scan_b, 5u);
  EXPECT_NEAR(e.rows[1].trans_err_m, 0.5, 1e-9);  // |(0.3, -0.4)|, exact odometry 4..5
  EXPECT_DOUBLE_EQ(e.rows[0].trans_err_m, e.trans_m[0]);
  const Pose2D want = Between(x3, x7);
  EXPECT_NEAR(e.rows[0].estimate.x, want.x, 1e-12);
  EXPECT_NEAR(e.rows[0].estimate.y, want.y, 1e-12);
  const std::string csv = RelationsCsv(e, processed);
  std::istringstream in(csv);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 4u) << csv;
  EXPECT_EQ(lines[0],
            "t_a,t_b,dx,dy,dtheta,est_dx,est_dy,est_dtheta,trans_err_m,rot_err_deg,a_from,b_from");
  EXPECT_EQ(lines[1].rfind("100.600000,101.400000,", 0), 0u) << lines[1];
  EXPECT_NE(lines[1].find(",scan,scan"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find(",0.500000000,0.000000000,odometry,odometry"), std::string::npos)
      << lines[2];
  EXPECT_NE(lines[3].find(",scan,odometry"), std::string::npos) << lines[3];
  EXPECT_THROW(RelationsCsv(e, {true, false}), std::invalid_argument);
}

TEST(EvaluatorTest, RelationTimestampsNotInTheLogAreNamed) {
  const Toy t = MakeToy();
  Relation bad = Rel(t, 1, 2);
  bad.t2 = 123.456789;
  bad.line = 17;
  try {
    EvaluateRelations(t.scans, t.truth, {Rel(t, 0, 1), bad});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line 17: 123.456789"), std::string::npos) << e.what();
  }
  EXPECT_THROW(EvaluateRelations(t.scans, t.truth, {}), std::invalid_argument);
}

TEST(EvaluatorTest, AteAfterRigidAlignment) {
  std::vector<TrajectoryRow> truth = {
      {1, {0, 0, 0}}, {2, {1, 0, 0}}, {3, {1, 1, 0}}, {4, {3, 2, 0}}};
  std::vector<TrajectoryRow> moved;
  const Pose2D g{-7.0, 2.0, 2.5};
  for (const auto& r : truth) moved.push_back({r.ipc_timestamp, Compose(g, r.pose)});
  EXPECT_NEAR(ComputeAte(moved, truth).rmse_m, 0.0, 1e-12);
  // Two poses 1 m apart estimated 2 m apart: aligned residuals 0.5 m each.
  const auto a = ComputeAte({{1, {0, 0, 0}}, {2, {0, 2, 0}}}, {{1, {5, 5, 0}}, {2, {6, 5, 0}}});
  EXPECT_NEAR(a.rmse_m, 0.5, 1e-12);
  EXPECT_THROW(ComputeAte({{9, {}}}, truth), std::invalid_argument);
}

TEST(EvaluatorTest, ReadRelationsNamesBadLines) {
  TempDir dir;
  std::ofstream(dir / "r.relations") << "# c\n1 2 0.1 0.2 0 0 0 0.3\n1 2 0.1 0.2 0 0 0\n";
  try {
    ReadRelations(dir / "r.relations");
    FAIL();
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("r.relations:3: expected 8 numbers"), std::string::npos)
        << e.what();
  }
  std::ofstream(dir / "ok.relations") << "1.5 2.5 0.1 0.2 0 0 0 0.3\n";
  const auto r = ReadRelations(dir / "ok.relations");
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].line, 1);
  EXPECT_DOUBLE_EQ(r[0].delta.theta, 0.3);
}

// --- the command line, on the simulated world -------------------------------------

double JsonField(const std::string& json, const std::string& key) {
  const auto pos = json.find("\"" + key + "\":");
  if (pos == std::string::npos) {
    ADD_FAILURE() << "no " << key << " in " << json;
    return NAN;
  }
  return std::strtod(json.c_str() + pos + key.size() + 3, nullptr);
}

// Odometry-only trajectory: the scans passing a 1 m / 0.5 rad gate (the first scan
// included), each at its odometry pose.
size_t WriteGatedOdometry(const std::string& log, const std::string& out) {
  auto reader = OpenLog(log);
  LaserScan s;
  std::vector<TrajectoryRow> rows;
  while (reader->Next(&s)) {
    if (!rows.empty()) {
      const Pose2D d = Between(rows.back().pose, s.odom);
      if (std::hypot(d.x, d.y) < 1.0 && std::fabs(d.theta) < 0.5) continue;
    }
    rows.push_back({s.ipc_timestamp, s.odom});
  }
  WriteTrajectory(rows, out);
  return rows.size();
}

std::string PythonEval(const std::string& args) {
  const char* src = std::getenv("FOGSLAM_SOURCE_DIR");
  const auto r = RunShell("/usr/bin/python3 " + std::string(src ? src : ".") +
                          "/tools/eval_relations.py " + args);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return r.output;
}

// A --relations-out file: header check, then one row of fields per relation.
struct CsvRows {
  std::vector<std::vector<double>> numbers;  // the 10 numeric columns
  std::vector<std::string> from_a, from_b;
};
CsvRows ReadRelationsCsv(const std::string& path) {
  CsvRows out;
  std::ifstream in(path);
  std::string line;
  EXPECT_TRUE(std::getline(in, line)) << path;
  EXPECT_EQ(line,
            "t_a,t_b,dx,dy,dtheta,est_dx,est_dy,est_dtheta,trans_err_m,rot_err_deg,a_from,b_from");
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string field;
    while (std::getline(ss, field, ',')) f.push_back(field);
    if (f.size() != 12u) {
      ADD_FAILURE() << path << ": " << line;
      continue;
    }
    std::vector<double> v;
    for (int i = 0; i < 10; ++i) v.push_back(std::stod(f[i]));
    out.numbers.push_back(v);
    out.from_a.push_back(f[10]);
    out.from_b.push_back(f[11]);
  }
  return out;
}

// Mean and population std of CSV column `col`: must equal what eval printed.
void ExpectCsvMatchesSummary(const CsvRows& csv, const std::string& json) {
  ASSERT_EQ(static_cast<double>(csv.numbers.size()), JsonField(json, "relations"));
  for (const auto& [col, mean_key, std_key] :
       {std::tuple<int, const char*, const char*>{8, "trans_mean_m", "trans_std_m"},
        {9, "rot_mean_deg", "rot_std_deg"}}) {
    double sum = 0.0, ss = 0.0;
    for (const auto& r : csv.numbers) sum += r[col];
    const double mean = sum / csv.numbers.size();
    for (const auto& r : csv.numbers) ss += (r[col] - mean) * (r[col] - mean);
    EXPECT_NEAR(mean, JsonField(json, mean_key), 1e-8) << mean_key;
    EXPECT_NEAR(std::sqrt(ss / csv.numbers.size()), JsonField(json, std_key), 1e-8) << std_key;
  }
  // Each row's errors follow from its own relation and estimate columns.
  for (const auto& r : csv.numbers) {
    const Pose2D e = Between({r[2], r[3], r[4]}, {r[5], r[6], r[7]});
    ASSERT_NEAR(std::hypot(e.x, e.y), r[8], 1e-7);
    ASSERT_NEAR(std::fabs(NormalizeAngle(e.theta)) / kDeg, r[9], 1e-5);
  }
}

// python_args: what the Python needs to read the log as `fogslam eval` does with the
// shipped config it chooses ([reader] section).
void ExpectAgreement(const std::string& log, const std::string& traj, const std::string& rel,
                     const std::string& truth = "", const std::string& python_args = "") {
  TempDir out;
  std::string args = "--log " + log + " --traj " + traj + " --relations " + rel + " --json";
  if (!truth.empty()) args += " --truth " + truth;
  const auto ours = RunFogslam("eval " + args + " --relations-out " + (out / "ours.csv"));
  ASSERT_EQ(ours.exit_code, 0) << ours.output;
  const std::string theirs =
      PythonEval(args + python_args + " --relations-out " + (out / "theirs.csv"));
  // Per relation: the same rows, in the same order, with the same ends from odometry.
  const CsvRows a = ReadRelationsCsv(out / "ours.csv"), b = ReadRelationsCsv(out / "theirs.csv");
  ExpectCsvMatchesSummary(a, ours.output);
  ExpectCsvMatchesSummary(b, theirs);
  ASSERT_EQ(a.numbers.size(), b.numbers.size());
  size_t from_odometry = 0;
  for (size_t i = 0; i < a.numbers.size(); ++i) {
    EXPECT_EQ(a.from_a[i], b.from_a[i]) << "row " << i + 1;
    EXPECT_EQ(a.from_b[i], b.from_b[i]) << "row " << i + 1;
    from_odometry += (a.from_a[i] == "odometry") + (a.from_b[i] == "odometry");
    for (int c = 0; c < 10; ++c) {
      // Angles: the same up to wrapping at ±π.
      const double d = (c == 4 || c == 7) ? NormalizeAngle(a.numbers[i][c] - b.numbers[i][c])
                                          : a.numbers[i][c] - b.numbers[i][c];
      ASSERT_NEAR(d, 0.0, c == 9 ? 1e-4 : 1e-6) << "row " << i + 1 << " column " << c + 1;
    }
  }
  EXPECT_GT(from_odometry, 0u) << "gated trajectories skip scans";

  std::vector<std::string> keys = {"relations", "trans_mean_m", "trans_std_m", "rot_mean_deg",
                                   "rot_std_deg"};
  if (!truth.empty()) keys.push_back("ate_rmse_m");
  for (const auto& k : keys)
    EXPECT_NEAR(JsonField(ours.output, k), JsonField(theirs, k), 1e-3)
        << k << "\nfogslam: " << ours.output << "python: " << theirs;
  std::cout << log << ": " << ours.output;
}

class SimWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    const auto r = RunFogslam("simulate --out " + dir_->path() + " --seed 5");
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string P(const std::string& f) { return (*dir_) / f; }
  static TempDir* dir_;
};
TempDir* SimWorld::dir_ = nullptr;

TEST_F(SimWorld, TruthAsTrajectoryGivesZero) {
  const auto r =
      RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("truth.txt") + " --relations " +
                 P("sim.relations") + " --truth " + P("truth.txt") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << "exactly one line";
  EXPECT_EQ(r.output.rfind("{\"relations\":", 0), 0u) << r.output;
  // %.6f files: errors at the rounding level only.
  EXPECT_LT(JsonField(r.output, "trans_mean_m"), 1e-5);
  EXPECT_LT(JsonField(r.output, "rot_mean_deg"), 1e-3);
  EXPECT_LT(JsonField(r.output, "ate_rmse_m"), 1e-5);
  EXPECT_GT(JsonField(r.output, "relations"), 200);
}

TEST_F(SimWorld, OdometryOnlyHasErrorAndAgreesWithPython) {
  ASSERT_GT(WriteGatedOdometry(P("sim.clf"), P("odom.txt")), 80u);
  const auto r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("odom.txt") +
                            " --relations " + P("sim.relations") + " --truth " + P("truth.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::cout << r.output;
  const auto j =
      RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("odom.txt") + " --relations " +
                 P("sim.relations") + " --truth " + P("truth.txt") + " --json");
  EXPECT_GT(JsonField(j.output, "trans_mean_m"), 0.05) << "drifting odometry must show error";
  EXPECT_GT(JsonField(j.output, "ate_rmse_m"), 0.3);
  ExpectAgreement(P("sim.clf"), P("odom.txt"), P("sim.relations"), P("truth.txt"));
}

TEST_F(SimWorld, RobotLaserLinesGiveTheSameResultAsFlaser) {
  // The same log as ROBOTLASER1 lines (with and without turn_axis): both evaluators must
  // read the odometry and timestamps from the other field layout.
  std::ifstream in(P("sim.clf"));
  std::ofstream out(P("robotlaser.clf"));
  std::string line;
  int k = 0;
  while (std::getline(in, line)) {
    if (line.rfind("FLASER ", 0) != 0) {
      out << line << "\n";
      continue;
    }
    std::istringstream tok(line);
    std::string word;
    std::vector<std::string> f;
    while (tok >> word) f.push_back(word);
    const size_t n = std::stoul(f[1]);
    out << "ROBOTLASER1 0 -1.570796 3.141593 0.017453 30.0 0.01 0 " << n;
    for (size_t i = 0; i < n; ++i) out << " " << f[2 + i];
    out << " 0";                                                // no remissions
    for (size_t i = 0; i < 6; ++i) out << " " << f[2 + n + i];  // laser pose, robot pose
    out << " 0.5 0.0 0.3 0.3" << (k++ % 2 ? " 0.0" : "");       // tv rv safety [turn_axis]
    out << " " << f[2 + n + 6] << " " << f[2 + n + 7] << " " << f[2 + n + 8] << "\n";
  }
  out.close();
  WriteGatedOdometry(P("sim.clf"), P("odom_rl.txt"));
  const std::string rest =
      " --traj " + P("odom_rl.txt") + " --relations " + P("sim.relations") + " --json";
  const auto flaser = RunFogslam("eval --log " + P("sim.clf") + rest);
  const auto robotlaser = RunFogslam("eval --log " + P("robotlaser.clf") + rest);
  ASSERT_EQ(flaser.exit_code, 0) << flaser.output;
  ASSERT_EQ(robotlaser.exit_code, 0) << robotlaser.output;
  const std::string py_flaser = PythonEval("--log " + P("sim.clf") + rest);
  const std::string py_robotlaser = PythonEval("--log " + P("robotlaser.clf") + rest);
  for (const char* key :
       {"relations", "trans_mean_m", "trans_std_m", "rot_mean_deg", "rot_std_deg"}) {
    EXPECT_NEAR(JsonField(robotlaser.output, key), JsonField(flaser.output, key), 1e-9) << key;
    EXPECT_NEAR(JsonField(py_robotlaser, key), JsonField(py_flaser, key), 1e-9) << key;
    EXPECT_NEAR(JsonField(py_robotlaser, key), JsonField(flaser.output, key), 1e-3) << key;
  }
}

TEST_F(SimWorld, BadInputGivesClearErrors) {
  std::ofstream(P("bogus.relations")) << "1700000000.000000 1700000099.123400 1 0 0 0 0 0\n";
  auto r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("truth.txt") + " --relations " +
                      P("bogus.relations"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("1700000099.123400"), std::string::npos) << r.output;
  // A failed eval leaves no per-relation file behind, not even the temp file.
  r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("truth.txt") + " --relations " +
                 P("bogus.relations") + " --relations-out " + P("bad.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_FALSE(std::filesystem::exists(P("bad.csv")));
  EXPECT_FALSE(std::filesystem::exists(P("bad.csv") + ".tmp"));
  // An unwritable destination is an error naming it.
  r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("truth.txt") + " --relations " +
                 P("sim.relations") + " --relations-out " + P("no_such_dir/r.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("no_such_dir/r.csv"), std::string::npos) << r.output;
  std::ofstream(P("bogus.traj")) << "1700000000.000000 0 0 0\n1600000000.5 0 0 0\n";
  r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("bogus.traj") + " --relations " +
                 P("sim.relations"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("1600000000.500000 matches no scan"), std::string::npos) << r.output;
  r = RunFogslam("eval --log " + P("missing.clf") + " --traj " + P("truth.txt") + " --relations " +
                 P("sim.relations"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("missing.clf"), std::string::npos) << r.output;
  r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("nothing.txt") + " --relations " +
                 P("sim.relations"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("nothing.txt"), std::string::npos) << r.output;
  r = RunFogslam("eval --log " + P("sim.clf") + " --traj " + P("truth.txt") + " --relations " +
                 P("sim.relations") + " --frobnicate");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown flag '--frobnicate'"), std::string::npos) << r.output;
  r = RunFogslam("eval --log " + P("sim.clf"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("missing required flag"), std::string::npos) << r.output;
}

TEST_F(SimWorld, RelationsOutHasOneRowPerRelationWithThePrintedMeanAndStd) {
  const auto help = RunFogslam("eval --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.output.find("--relations-out"), std::string::npos) << help.output;
  WriteGatedOdometry(P("sim.clf"), P("odom_csv.txt"));
  const std::string args = "eval --log " + P("sim.clf") + " --traj " + P("odom_csv.txt") +
                           " --relations " + P("sim.relations");
  const auto r = RunFogslam(args + " --json --relations-out " + P("rel.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_FALSE(std::filesystem::exists(P("rel.csv") + ".tmp"));
  const CsvRows csv = ReadRelationsCsv(P("rel.csv"));
  ExpectCsvMatchesSummary(csv, r.output);
  // The relations file's timestamps and deltas, in its order.
  const auto rels = ReadRelations(P("sim.relations"));
  ASSERT_EQ(csv.numbers.size(), rels.size());
  size_t scan = 0, odometry = 0;
  for (size_t i = 0; i < rels.size(); ++i) {
    EXPECT_NEAR(csv.numbers[i][0], rels[i].t1, 1e-6) << i;
    EXPECT_NEAR(csv.numbers[i][1], rels[i].t2, 1e-6) << i;
    EXPECT_NEAR(csv.numbers[i][2], rels[i].delta.x, 1e-9) << i;
    for (const auto* f : {&csv.from_a[i], &csv.from_b[i]}) {
      ASSERT_TRUE(*f == "scan" || *f == "odometry") << *f;
      (*f == "scan" ? scan : odometry)++;
    }
  }
  EXPECT_GT(scan, 0u);
  EXPECT_GT(odometry, 0u);
  // The text output's rounded mean is the same number.
  const auto text = RunFogslam(args + " --relations-out " + P("rel2.csv"));
  ASSERT_EQ(text.exit_code, 0) << text.output;
  char want[64];
  std::snprintf(want, sizeof(want), "translational error: %.4f +- %.4f m",
                JsonField(r.output, "trans_mean_m"), JsonField(r.output, "trans_std_m"));
  EXPECT_NE(text.output.find(want), std::string::npos) << text.output;
}

// --- agreement with tools/eval_relations.py on the shared logs ----------------------

void AgreeOnDataset(const std::string& log, const std::string& rel,
                    const std::string& python_args = "") {
  TempDir dir;
  const size_t rows = WriteGatedOdometry(log, dir / "odom.txt");
  EXPECT_GT(rows, 100u);
  ExpectAgreement(log, dir / "odom.txt", rel, "", python_args);
  // A trajectory that is not the odometry (a growing drift applied to each processed
  // pose), so completing the skipped scans really composes x_p with odometry increments.
  auto traj = ReadTrajectory(dir / "odom.txt");
  for (size_t i = 0; i < traj.size(); ++i)
    traj[i].pose = Compose({0.01 * i, -0.02 * i, 0.003 * i}, traj[i].pose);
  WriteTrajectory(traj, dir / "drifted.txt");
  ExpectAgreement(log, dir / "drifted.txt", rel, "", python_args);
}

TEST(EvalAgreementTest, Intel) {
  FOGSLAM_REQUIRE_DATASET(log, "intel.clf.gz");
  FOGSLAM_REQUIRE_DATASET(rel, "intel.relations");
  AgreeOnDataset(log, rel);
}
TEST(EvalAgreementTest, Aces) {
  FOGSLAM_REQUIRE_DATASET(log, "aces.clf.bz2");
  FOGSLAM_REQUIRE_DATASET(rel, "aces.relations");
  AgreeOnDataset(log, rel);
}
TEST(EvalAgreementTest, Fr079) {
  FOGSLAM_REQUIRE_DATASET(log, "fr079.clf.gz");
  FOGSLAM_REQUIRE_DATASET(rel, "fr079.relations");
  // fr079.ini's [reader] odometry_lead_s; both read its reversing steps turned round.
  AgreeOnDataset(log, rel, " --odometry-lead-s 0.1");
}
TEST(EvalAgreementTest, MitKillian) {
  FOGSLAM_REQUIRE_DATASET(log, "mit-killian.reconstructed.clf.gz");
  FOGSLAM_REQUIRE_DATASET(rel, "mit-killian.relations");
  // mit-killian.ini's [reader] odometry_lead_s, which `fogslam eval` applies by default.
  AgreeOnDataset(log, rel, " --odometry-lead-s 0.63");
}

}  // namespace
}  // namespace fogslam_io
