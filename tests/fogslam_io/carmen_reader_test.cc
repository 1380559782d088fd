// CARMEN reader: the shared logs, compression variants, PARAM/ROBOTLASER1 handling,
// no-return marking and malformed input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "fogslam_io/log_reader.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::RunShell;
using fogslam_test::TempDir;

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

std::vector<LaserScan> ReadAll(const std::string& path, const ReaderOptions& options = {},
                               LogInfo* info = nullptr) {
  auto reader = OpenLog(path, options);
  std::vector<LaserScan> scans;
  LaserScan scan;
  while (reader->Next(&scan)) scans.push_back(scan);
  if (info != nullptr) *info = reader->info();
  return scans;
}

// Reads `path` to its end, collecting the reader's warnings.
std::vector<LaserScan> ReadWarning(const std::string& path, std::vector<std::string>* warnings,
                                   LogInfo* info) {
  ReaderOptions options;
  options.on_warning = [warnings](const std::string& w) { warnings->push_back(w); };
  return ReadAll(path, options, info);
}

long CountScans(const std::string& path) {
  auto reader = OpenLog(path);
  LaserScan scan;
  long n = 0;
  while (reader->Next(&scan)) ++n;
  return n;
}

// Everything but `source` (which names the file) must be equal.
void ExpectSameStream(const std::string& a, const std::string& b) {
  auto ra = OpenLog(a);
  auto rb = OpenLog(b);
  LaserScan sa, sb;
  long n = 0;
  while (true) {
    const bool more_a = ra->Next(&sa);
    const bool more_b = rb->Next(&sb);
    ASSERT_EQ(more_a, more_b) << "streams differ in length after " << n << " scans";
    if (!more_a) break;
    ++n;
    ASSERT_EQ(sa.ipc_timestamp, sb.ipc_timestamp) << n;
    ASSERT_EQ(sa.odom.x, sb.odom.x) << n;
    ASSERT_EQ(sa.odom.y, sb.odom.y) << n;
    ASSERT_EQ(sa.odom.theta, sb.odom.theta) << n;
    ASSERT_EQ(sa.laser_offset.x, sb.laser_offset.x) << n;
    ASSERT_EQ(sa.angle_min_rad, sb.angle_min_rad) << n;
    ASSERT_EQ(sa.angle_increment_rad, sb.angle_increment_rad) << n;
    ASSERT_EQ(sa.max_range_m, sb.max_range_m) << n;
    ASSERT_EQ(sa.ranges_m, sb.ranges_m) << n;
    ASSERT_EQ(sa.valid, sb.valid) << n;
  }
  EXPECT_GT(n, 0);
  EXPECT_EQ(ra->info().header, rb->info().header);
}

// Expects OpenLog+reading `path` to fail with a LogError at `line` whose text contains
// `fragment`.
void ExpectLogError(const std::string& path, long line, const std::string& fragment) {
  try {
    ReadAll(path);
    ADD_FAILURE() << "no LogError for " << path;
  } catch (const LogError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_EQ(e.line(), line) << e.what();
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path + ":" + std::to_string(line) + ": ", 0), 0u) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

std::string Ranges(int n, double value) {
  std::string s;
  for (int i = 0; i < n; ++i) s += " " + std::to_string(value);
  return s;
}

// --- The shared logs: counts from SOURCES.md -----------------------------------------

TEST(CarmenReaderDatasets, IntelScanCountAndFirstScan) {
  FOGSLAM_REQUIRE_DATASET(path, "intel.clf.gz");
  auto reader = OpenLog(path);
  LaserScan scan;
  ASSERT_TRUE(reader->Next(&scan));
  // Line 13: FLASER 180 1.07 1.07 ... 976052857.337530 nohost 0.000246 (first FLASER).
  EXPECT_EQ(scan.source, path + ":13");
  EXPECT_EQ(scan.ranges_m.size(), 180u);
  EXPECT_FLOAT_EQ(scan.ranges_m[0], 1.07f);
  EXPECT_DOUBLE_EQ(scan.ipc_timestamp, 976052857.337530);
  EXPECT_DOUBLE_EQ(scan.angle_min_rad, -M_PI / 2);
  EXPECT_DOUBLE_EQ(scan.angle_increment_rad, M_PI / 180);
  EXPECT_EQ(reader->info().format, "carmen");
  EXPECT_TRUE(reader->info().has_front_laser_offset);
  EXPECT_EQ(reader->info().front_laser_offset.x, 0.0);
  EXPECT_EQ(reader->info().front_laser_max_m, 0.0);  // intel has no robot_front_laser_max
  EXPECT_EQ(reader->info().max_range_source, MaxRangeSource::kDefault);
  EXPECT_EQ(scan.max_range_m, kDefaultNoReturnRangeM);
  // The 9 leading comment lines, in order.
  const std::string& header = reader->info().header;
  EXPECT_EQ(header.rfind("# message_name [message contents] ipc_timestamp", 0), 0u) << header;
  EXPECT_NE(header.find("# NMEA-GGA utc"), std::string::npos);
  long lines = 0;
  for (char c : header) lines += c == '\n';
  EXPECT_EQ(lines, 9);

  long scans = 0, no_returns = 0, at_8183 = 0;
  do {
    ++scans;
    for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
      if (!scan.valid[i]) ++no_returns;
      if (scan.ranges_m[i] == 81.83f) {
        ++at_8183;
        EXPECT_EQ(scan.valid[i], 0) << scan.source << " beam " << i;
      }
    }
  } while (reader->Next(&scan));
  EXPECT_EQ(scans, 13631);
  EXPECT_EQ(at_8183, 68313);  // SOURCES.md: 81.83 = no return; counted with awk
  EXPECT_EQ(no_returns, at_8183);
  EXPECT_EQ(reader->info().odometry_readings, 26915);
}

TEST(CarmenReaderDatasets, AcesScanCountAndNoReturnAt50) {
  FOGSLAM_REQUIRE_DATASET(path, "aces.clf.gz");
  auto reader = OpenLog(path);
  LaserScan scan;
  long scans = 0, no_returns = 0, at_50 = 0;
  while (reader->Next(&scan)) {
    ++scans;
    for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
      no_returns += !scan.valid[i];
      if (scan.ranges_m[i] == 50.0f) ++at_50;
      if (scan.ranges_m[i] == 49.91f) EXPECT_EQ(scan.valid[i], 1);  // a genuine hit
    }
  }
  EXPECT_EQ(scans, 7374);
  EXPECT_EQ(at_50, 11139);
  EXPECT_EQ(no_returns, 11139);
  EXPECT_EQ(reader->info().odometry_readings, 7375);
}

TEST(CarmenReaderDatasets, Fr079ParamOffsetAndMaxRange) {
  FOGSLAM_REQUIRE_DATASET(path, "fr079.clf.bz2");
  auto reader = OpenLog(path);
  LaserScan scan;
  ASSERT_TRUE(reader->Next(&scan));
  const LogInfo& info = reader->info();
  EXPECT_TRUE(info.has_front_laser_offset);
  EXPECT_EQ(info.front_laser_offset.x, -0.04);
  EXPECT_EQ(info.front_laser_offset.y, 0.0);
  EXPECT_EQ(info.front_laser_max_m, 80.99);
  EXPECT_EQ(info.max_range_m, 80.99);
  EXPECT_EQ(info.max_range_source, MaxRangeSource::kLog);
  EXPECT_EQ(scan.max_range_m, 80.99);
  // The laser pose in every FLASER line is odom (+) (-0.04, 0, 0): the stated offset.
  EXPECT_EQ(scan.laser_offset.x, -0.04);
  EXPECT_EQ(scan.laser_offset.y, 0.0);
  EXPECT_EQ(scan.laser_offset.theta, 0.0);
  EXPECT_EQ(scan.ranges_m.size(), 360u);
  EXPECT_DOUBLE_EQ(scan.angle_increment_rad, M_PI / 360);
  long scans = 0, no_returns = 0, at_8191 = 0;
  bool offset_constant = true;
  do {
    ++scans;
    offset_constant &= scan.laser_offset.x == -0.04 && scan.laser_offset.y == 0.0;
    for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
      no_returns += !scan.valid[i];
      at_8191 += scan.ranges_m[i] == 81.91f;
    }
  } while (reader->Next(&scan));
  EXPECT_EQ(scans, 4934);
  EXPECT_TRUE(offset_constant);
  EXPECT_EQ(reader->info().laser_pose_mismatches, 0);
  // Its pose ignores reversing (tv < 0 while the pose advances, first at line 2256).
  EXPECT_EQ(reader->info().odometry_reversals, 505);  // ODOM lines with tv < 0 from there
  EXPECT_EQ(at_8191, 36881);
  EXPECT_EQ(no_returns, at_8191);
}

TEST(CarmenReaderDatasets, Fr079MaxRangeOptionOverridesParam) {
  FOGSLAM_REQUIRE_DATASET(path, "fr079.clf.gz");
  ReaderOptions options;
  options.max_range_m = 10.0;
  auto reader = OpenLog(path, options);
  LaserScan scan;
  ASSERT_TRUE(reader->Next(&scan));
  EXPECT_EQ(scan.max_range_m, 10.0);
  EXPECT_EQ(reader->info().max_range_source, MaxRangeSource::kOption);
  EXPECT_EQ(reader->info().front_laser_max_m, 80.99);  // still reported
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) {
    EXPECT_EQ(scan.valid[i], scan.ranges_m[i] < 10.0f ? 1 : 0) << i;
  }
}

TEST(CarmenReaderDatasets, KillianScanCount) {
  FOGSLAM_REQUIRE_DATASET(path, "mit-killian.reconstructed.clf.gz");
  LogInfo info;
  EXPECT_EQ(CountScans(path), 17480);
  auto reader = OpenLog(path);
  LaserScan scan;
  ASSERT_TRUE(reader->Next(&scan));
  EXPECT_FALSE(reader->info().has_front_laser_offset);
  EXPECT_EQ(scan.laser_offset.x, 0.0);  // laser pose == odometry pose on every line
  EXPECT_EQ(reader->info().header.rfind("# mit-killian", 0), 0u);
}

// --- Compression: the same stream whatever the container -----------------------------

TEST(CarmenReaderCompression, GzBz2AndPlainGiveIdenticalStreams) {
  FOGSLAM_REQUIRE_DATASET(gz, "intel.clf.gz");
  FOGSLAM_REQUIRE_DATASET(bz2, "intel.clf.bz2");
  TempDir dir;
  const std::string plain = dir / "intel.clf";
  ASSERT_EQ(RunShell("zcat '" + gz + "' > '" + plain + "'").exit_code, 0);
  ExpectSameStream(gz, bz2);
  ExpectSameStream(gz, plain);
}

TEST(CarmenReaderCompression, DetectedByMagicBytesNotByName) {
  FOGSLAM_REQUIRE_DATASET(gz, "aces.clf.gz");
  TempDir dir;
  const std::string plain = dir / "aces.clf";
  const std::string gz_named_plain = dir / "aces-gz.log";
  const std::string bz2_named_gz = dir / "aces-bz2.clf.gz";
  ASSERT_EQ(RunShell("zcat '" + gz + "' > '" + plain + "' && cp '" + gz + "' '" + gz_named_plain +
                     "' && bzip2 -c '" + plain + "' > '" + bz2_named_gz + "'")
                .exit_code,
            0);
  ExpectSameStream(plain, gz_named_plain);
  ExpectSameStream(plain, bz2_named_gz);
}

TEST(CarmenReaderCompression, ConcatenatedStreamsAndCrlf) {
  FOGSLAM_REQUIRE_DATASET(gz, "intel.clf.gz");
  TempDir dir;
  const std::string plain = dir / "part.clf";
  const std::string crlf = dir / "crlf.clf";
  const std::string multi_bz2 = dir / "multi.clf.bz2";
  const std::string multi_gz = dir / "multi.clf.gz";
  // Two compressed streams back to back (what pbzip2 and `cat a.gz b.gz` produce).
  ASSERT_EQ(RunShell("cd '" + dir.path() + "' && zcat '" + gz +
                     "' | head -n 3000 > part.clf"
                     " && head -n 1500 part.clf > a && tail -n +1501 part.clf > b"
                     " && bzip2 -c a > multi.clf.bz2 && bzip2 -c b >> multi.clf.bz2"
                     " && gzip -c a > multi.clf.gz && gzip -c b >> multi.clf.gz"
                     " && sed 's/$/\\r/' part.clf > crlf.clf")
                .exit_code,
            0);
  EXPECT_EQ(CountScans(plain), CountScans(multi_bz2));
  ExpectSameStream(plain, multi_bz2);
  ExpectSameStream(plain, multi_gz);
  ExpectSameStream(plain, crlf);
}

// A compressed log that ends early (a recording that crashed) is read up to the cut,
// with one warning naming the line; the scans before it are the full log's.
TEST(CarmenReaderCompression, TruncatedCompressedFilesAreReadUpToTheCut) {
  FOGSLAM_REQUIRE_DATASET(gz, "aces.clf.gz");
  FOGSLAM_REQUIRE_DATASET(bz2, "aces.clf.bz2");
  TempDir dir;
  const std::string cut_gz = dir / "cut.clf.gz";
  const std::string cut_bz2 = dir / "cut.clf.bz2";
  ASSERT_EQ(RunShell("head -c 300000 '" + gz + "' > '" + cut_gz + "' && head -c 600000 '" + bz2 +
                     "' > '" + cut_bz2 + "'")
                .exit_code,
            0);
  const std::vector<LaserScan> full = ReadAll(gz);
  for (const std::string& path : {cut_gz, cut_bz2}) {
    std::vector<std::string> warnings;
    LogInfo info;
    const std::vector<LaserScan> scans = ReadWarning(path, &warnings, &info);
    ASSERT_GT(scans.size(), 10u) << path;
    ASSERT_LT(scans.size(), full.size()) << path;
    for (size_t i = 0; i < scans.size(); ++i) {
      ASSERT_EQ(scans[i].ipc_timestamp, full[i].ipc_timestamp) << path << " scan " << i;
      ASSERT_EQ(scans[i].ranges_m, full[i].ranges_m) << path << " scan " << i;
    }
    ASSERT_EQ(warnings.size(), 1u) << path;
    EXPECT_GT(info.cut_off_line, 0) << path;
    EXPECT_EQ(warnings[0].rfind(path + ":" + std::to_string(info.cut_off_line) + ": ", 0), 0u)
        << warnings[0];
    EXPECT_NE(warnings[0].find("ends early"), std::string::npos) << warnings[0];
  }
  // Corrupt data (not a clean cut) stays an error.
  const std::string bad_gz = dir / "bad.clf.gz";
  ASSERT_EQ(RunShell("cp '" + gz + "' '" + bad_gz + "' && head -c 4096 /dev/zero | dd of='" +
                     bad_gz + "' bs=1 seek=200000 conv=notrunc status=none")
                .exit_code,
            0);
  EXPECT_THROW(ReadAll(bad_gz), LogError);
}

// --- Synthetic logs: message handling ------------------------------------------------

constexpr char kHeader[] =
    "# CARMEN Logfile\n"
    "# file format is one message per line\n";

TEST(CarmenReader, ParamsRobotLaserOdomAndHeader) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  // Laser 0.1 m ahead of the base: laser pose = odom (+) (0.1, 0, 0).
  const double ox = 1.0, oy = 2.0, ot = M_PI / 2;
  const std::string laser_pose =
      std::to_string(ox) + " " + std::to_string(oy + 0.1) + " " + std::to_string(ot);
  const std::string odom_pose =
      std::to_string(ox) + " " + std::to_string(oy) + " " + std::to_string(ot);
  WriteFile(path, std::string(kHeader) +
                      "PARAM robot_frontlaser_offset 0.1 nohost 0\n"
                      "PARAM robot_front_laser_max 30.0 12.5 host 0.1\n"
                      "PARAM laser_front_laser_dev /dev/ttyUSB0 12.5 host 0.1\n"
                      "# a comment after the first message is not header\n"
                      "ODOM 1 2 0.5 0 0 0 100.0 host 0.0\n"
                      "SYNC tag 100.0 host 0.0\n"
                      "FLASER 4 1.0 30.0 31.0 2.0 " +
                      laser_pose + " " + odom_pose +
                      " 100.5 host 0.5\n"
                      "\n"
                      "FLASER 3 1 2 3 " +
                      laser_pose + " " + odom_pose +
                      " 100.6 host 0.6\n"
                      "ROBOTLASER1 0 -1.5 3.0 0.75 5.0 0.01 0 5 1 2 5 6 7 0 " +
                      laser_pose + " " + odom_pose +
                      " 0 0 0.5 0.5 0.0 101.0 host 1.0\n"
                      "ROBOTLASER1 0 -1.5 3.0 1.5 5.0 0.01 0 3 1 2 9 2 0.5 0.5 " +
                      laser_pose + " " + odom_pose + " 0 0 0.5 0.5 101.5 host 1.5\n");
  std::vector<OdometryReading> odometry;
  ReaderOptions options;
  options.on_odometry = [&](const OdometryReading& r) { odometry.push_back(r); };
  LogInfo info;
  const auto scans = ReadAll(path, options, &info);
  ASSERT_EQ(scans.size(), 4u);
  EXPECT_EQ(info.header, kHeader);
  EXPECT_EQ(info.front_laser_offset.x, 0.1);
  EXPECT_EQ(info.front_laser_max_m, 30.0);
  ASSERT_EQ(odometry.size(), 1u);
  EXPECT_EQ(odometry[0].ipc_timestamp, 100.0);
  EXPECT_EQ(odometry[0].pose.theta, 0.5);
  EXPECT_EQ(info.odometry_readings, 1);

  const LaserScan& f = scans[0];
  EXPECT_EQ(f.source, path + ":9");
  EXPECT_EQ(f.ipc_timestamp, 100.5);
  EXPECT_EQ(f.odom.x, ox);
  EXPECT_EQ(f.odom.y, oy);
  EXPECT_NEAR(f.odom.theta, ot, 1e-6);
  EXPECT_EQ(f.laser_offset.x, 0.1);  // snapped to the PARAM value exactly
  EXPECT_EQ(f.laser_offset.y, 0.0);
  EXPECT_EQ(f.max_range_m, 30.0);
  EXPECT_EQ(f.valid, (std::vector<uint8_t>{1, 0, 0, 1}));
  EXPECT_DOUBLE_EQ(f.angle_increment_rad, M_PI / 4);
  // Odd beam count: both ends of the 180 degrees included.
  EXPECT_EQ(scans[1].source, path + ":11");
  EXPECT_DOUBLE_EQ(scans[1].angle_increment_rad, M_PI / 2);
  EXPECT_DOUBLE_EQ(scans[1].angle_min_rad, -M_PI / 2);

  // ROBOTLASER1: own geometry and max range; remissions skipped; with/without turn_axis.
  const LaserScan& r = scans[2];
  EXPECT_EQ(r.ranges_m, (std::vector<float>{1, 2, 5, 6, 7}));
  EXPECT_EQ(r.valid, (std::vector<uint8_t>{1, 1, 0, 0, 0}));
  EXPECT_EQ(r.angle_min_rad, -1.5);
  EXPECT_EQ(r.angle_increment_rad, 0.75);
  EXPECT_EQ(r.max_range_m, 5.0);
  EXPECT_EQ(r.ipc_timestamp, 101.0);
  EXPECT_EQ(r.laser_offset.x, 0.1);
  EXPECT_EQ(scans[3].ranges_m, (std::vector<float>{1, 2, 9}));
  EXPECT_EQ(scans[3].ipc_timestamp, 101.5);
  EXPECT_EQ(scans[3].valid, (std::vector<uint8_t>{1, 1, 0}));
}

TEST(CarmenReader, NoReturnReadingsStayInRangesButAreMarked) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  WriteFile(path, "FLASER 8 1.5 81.83 0.0 -1.0 nan inf 49.99 50.0 0 0 0 0 0 0 1.0 host 0\n");
  const auto scans = ReadAll(path);
  ASSERT_EQ(scans.size(), 1u);
  const LaserScan& s = scans[0];
  ASSERT_EQ(s.ranges_m.size(), 8u);
  EXPECT_FLOAT_EQ(s.ranges_m[1], 81.83f);  // kept as read
  EXPECT_TRUE(std::isnan(s.ranges_m[4]));
  EXPECT_EQ(s.max_range_m, kDefaultNoReturnRangeM);
  EXPECT_EQ(s.valid, (std::vector<uint8_t>{1, 0, 0, 0, 0, 0, 1, 0}));

  ReaderOptions options;
  options.max_range_m = 90.0;
  const auto wide = ReadAll(path, options);
  EXPECT_EQ(wide[0].valid, (std::vector<uint8_t>{1, 1, 0, 0, 0, 0, 1, 1}));
}

TEST(CarmenReader, SideAndAngularOffsetParams) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  // Laser at base (+) (0.2, 0.1, 0.3); base at (0, 0, 0). Laser pose printed to 6 digits.
  WriteFile(path,
            "PARAM robot_frontlaser_offset 0.2 nohost 0\n"
            "PARAM robot_frontlaser_side_offset 0.1 nohost 0\n"
            "PARAM robot_frontlaser_angular_offset 0.3 nohost 0\n"
            "FLASER 2 1 1 0.200000 0.100000 0.300000 0 0 0 1.0 host 0\n");
  LogInfo info;
  const auto scans = ReadAll(path, {}, &info);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_EQ(info.front_laser_offset.x, 0.2);
  EXPECT_EQ(info.front_laser_offset.y, 0.1);
  EXPECT_EQ(info.front_laser_offset.theta, 0.3);
  EXPECT_EQ(scans[0].laser_offset.x, 0.2);
  EXPECT_EQ(scans[0].laser_offset.y, 0.1);
  EXPECT_EQ(scans[0].laser_offset.theta, 0.3);
}

TEST(CarmenReader, FieldOfViewParamSetsTheFlaserBeamAngles) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  // 180 degrees until PARAM laser_front_laser_fov says otherwise; from then on beam 0 at
  // -fov/2, step fov/n (even n) or fov/(n-1) (odd n).
  WriteFile(path,
            "FLASER 4 1 1 1 1 0 0 0 0 0 0 1.0 host 0\n"
            "PARAM laser_front_laser_fov 270 nohost 0\n"
            "FLASER 4 1 1 1 1 0 0 0 0 0 0 2.0 host 0\n"
            "FLASER 5 1 1 1 1 1 0 0 0 0 0 0 3.0 host 0\n");
  LogInfo info;
  const auto scans = ReadAll(path, {}, &info);
  ASSERT_EQ(scans.size(), 3u);
  EXPECT_EQ(scans[0].angle_min_rad, -M_PI / 2);
  EXPECT_EQ(scans[0].angle_increment_rad, M_PI / 4);
  const double fov = 1.5 * M_PI;
  EXPECT_DOUBLE_EQ(info.front_laser_fov_rad, fov);
  EXPECT_DOUBLE_EQ(scans[1].angle_min_rad, -fov / 2);
  EXPECT_DOUBLE_EQ(scans[1].angle_increment_rad, fov / 4);
  EXPECT_DOUBLE_EQ(scans[2].angle_min_rad, -fov / 2);
  EXPECT_DOUBLE_EQ(scans[2].angle_increment_rad, fov / 4);  // 5 beams: both ends included
  // Without the PARAM a log says nothing about its field of view.
  const std::string plain = dir / "plain.clf";
  WriteFile(plain, "FLASER 2 1 1 0 0 0 0 0 0 1.0 host 0\n");
  ReadAll(plain, {}, &info);
  EXPECT_EQ(info.front_laser_fov_rad, 0.0);
}

TEST(CarmenReader, LaserPoseDisagreeingWithParamKeepsTheLinesOwnOffset) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  // Laser 0.25 m to the left of the base, rotated by 0.5 rad; the log states nothing.
  WriteFile(path, "FLASER 2 1 1 3.0 2.25 0.5 3.0 2.0 0.0 1.0 host 0\n");
  const auto scans = ReadAll(path);
  ASSERT_EQ(scans.size(), 1u);
  EXPECT_NEAR(scans[0].laser_offset.x, 0.0, 1e-12);
  EXPECT_NEAR(scans[0].laser_offset.y, 0.25, 1e-12);
  EXPECT_NEAR(scans[0].laser_offset.theta, 0.5, 1e-12);
  LogInfo info;
  ReadAll(path, {}, &info);
  EXPECT_EQ(info.laser_pose_mismatches, 1);
}

// --- Malformed input: LogError naming file and line ----------------------------------

TEST(CarmenReaderErrors, WrongFieldCount) {
  TempDir dir;
  const std::string path = dir / "bad.clf";
  WriteFile(path, std::string(kHeader) +
                      "FLASER 3 1 2 3 0 0 0 0 0 0 1.0 host 0\n"
                      "FLASER 3 1 2 0 0 0 0 0 0 1.0 host 0\n");
  ExpectLogError(path, 4, "expected 14 fields");
}

TEST(CarmenReader, OdometryLeadRetimesTheOdometry) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  // Scans every 0.5 s; odometry x = t, theta turns 0.4 rad per 0.5 s and wraps past pi;
  // the laser pose is 0.1 m ahead of the odometry pose on every line.
  std::string text;
  for (int k = 0; k < 8; ++k) {
    const double t = 0.5 * k;
    const double theta = std::remainder(2.9 + 0.8 * t, 2.0 * M_PI);
    char line[256];
    std::snprintf(line, sizeof(line), "FLASER 2 1 1 %.6f %.6f %.6f %.6f 0 %.6f %.3f host 0\n",
                  t + 0.1 * std::cos(theta), 0.1 * std::sin(theta), theta, t, theta, 100.0 + t);
    text += line;
  }
  WriteFile(path, text);
  const auto plain = ReadAll(path);
  ReaderOptions options;
  options.odometry_lead_s = 1.2;
  const auto retimed = ReadAll(path, options);
  ASSERT_EQ(plain.size(), 8u);
  ASSERT_EQ(retimed.size(), 8u);
  for (size_t k = 0; k < 8; ++k) {
    const double t = 0.5 * k;
    EXPECT_EQ(retimed[k].ipc_timestamp, plain[k].ipc_timestamp) << k;
    EXPECT_NEAR(retimed[k].laser_offset.x, 0.1, 1e-5) << k;
    EXPECT_NEAR(plain[k].odom.x, t, 1e-9) << k;
    // The odometry at t - 1.2 s (the first scan's before t = 1.2 s).
    const double when = std::max(0.0, t - 1.2);
    EXPECT_NEAR(retimed[k].odom.x, when, 1e-6) << k;
    EXPECT_NEAR(retimed[k].odom.y, 0.0, 1e-12) << k;
    const double theta = std::remainder(2.9 + 0.8 * when, 2.0 * M_PI);
    EXPECT_NEAR(std::remainder(retimed[k].odom.theta - theta, 2.0 * M_PI), 0.0, 1e-5) << k;
  }
}

// A base driving 1 m forward along heading 0.5 rad, then 1 m backwards; ODOM lines every
// 0.1 s with tv = +-0.5 m/s, each scan line repeating the previous ODOM line's pose. With
// `unsigned_pose` the log's pose keeps advancing while it reverses (as Freiburg 079's
// does), else it goes back as it should.
std::string ReversingLog(bool unsigned_pose) {
  std::string text;
  const double theta = 0.5;
  double s_prev = 0.0;
  for (int k = 0; k <= 40; ++k) {
    const bool back = k > 20;
    const double travelled = 0.05 * k;                    // what the wheels' speed integrates
    const double s = back && !unsigned_pose ? 2.0 - travelled : travelled;  // along the heading
    char line[256];
    std::snprintf(line, sizeof(line), "ODOM %.6f %.6f %.6f %.3f 0 0 %.3f host 0\n",
                  s * std::cos(theta), s * std::sin(theta), theta, back ? -0.5 : 0.5, 0.1 * k);
    text += line;
    std::snprintf(line, sizeof(line),
                  "FLASER 2 1 1 %.6f %.6f %.6f %.6f %.6f %.6f %.3f host 0\n", s_prev * std::cos(theta),
                  s_prev * std::sin(theta), theta, s_prev * std::cos(theta), s_prev * std::sin(theta),
                  theta, 0.1 * k + 0.05);
    text += line;
    s_prev = s;
  }
  return text;
}

TEST(CarmenReader, PoseThatIgnoresReversingIsTurnedRoundByTheVelocitysSign) {
  TempDir dir;
  const std::string path = dir / "unsigned.clf";
  WriteFile(path, ReversingLog(true));
  std::vector<std::string> warnings;
  std::vector<OdometryReading> odometry;
  ReaderOptions options;
  options.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  options.on_odometry = [&](const OdometryReading& o) { odometry.push_back(o); };
  LogInfo info;
  const auto scans = ReadAll(path, options, &info);
  ASSERT_EQ(scans.size(), 41u);
  // Up to the turn as written; then back along the heading, to the start.
  for (size_t k = 0; k < scans.size(); ++k) {
    const double along = k <= 21 ? 0.05 * (k == 0 ? 0 : k - 1) : 2.0 - 0.05 * (k - 1);
    EXPECT_NEAR(scans[k].odom.x, along * std::cos(0.5), 1e-5) << k;
    EXPECT_NEAR(scans[k].odom.y, along * std::sin(0.5), 1e-5) << k;
    EXPECT_NEAR(scans[k].odom.theta, 0.5, 1e-9) << k;
  }
  ASSERT_EQ(odometry.size(), 41u);
  EXPECT_NEAR(odometry.back().pose.x, 0.0, 1e-5);
  EXPECT_NEAR(odometry.back().pose.y, 0.0, 1e-5);
  EXPECT_EQ(info.odometry_reversals, 20);  // the ODOM steps while reversing
  ASSERT_EQ(warnings.size(), 1u);
  // The first ODOM line that reverses is the log's 43rd line.
  EXPECT_NE(warnings[0].find("unsigned.clf:43: the odometry pose moves forward"), std::string::npos)
      << warnings[0];
}

TEST(CarmenReader, RobotLaserLogsTakeTheSignFromTheirOwnVelocity) {
  // ROBOTLASER1 lines only (no ODOM): 1 m forward, then 1 m back with tv = -0.5 m/s while
  // the written pose keeps advancing along heading 0.5 rad.
  TempDir dir;
  const std::string path = dir / "robotlaser.clf";
  std::string text;
  for (int k = 0; k <= 40; ++k) {
    const double s = 0.05 * k;
    char line[320];
    std::snprintf(line, sizeof(line),
                  "ROBOTLASER1 0 -1.5708 3.1416 3.1416 50 0.01 0 2 1 1 0 %.6f %.6f 0.5 %.6f %.6f "
                  "0.5 %.2f 0 0 0 0 %.3f host 0\n",
                  s * std::cos(0.5), s * std::sin(0.5), s * std::cos(0.5), s * std::sin(0.5),
                  k > 20 ? -0.5 : 0.5, 0.1 * k);
    text += line;
  }
  WriteFile(path, text);
  std::vector<std::string> warnings;
  LogInfo info;
  const auto scans = ReadWarning(path, &warnings, &info);
  ASSERT_EQ(scans.size(), 41u);
  for (size_t k = 0; k < scans.size(); ++k) {
    const double along = k <= 20 ? 0.05 * k : 2.0 - 0.05 * k;
    EXPECT_NEAR(scans[k].odom.x, along * std::cos(0.5), 1e-5) << k;
    EXPECT_NEAR(scans[k].odom.y, along * std::sin(0.5), 1e-5) << k;
  }
  EXPECT_EQ(info.odometry_reversals, 20);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("robotlaser.clf:22:"), std::string::npos) << warnings[0];
}

TEST(CarmenReader, PoseThatReversesItselfReadsAsWritten) {
  TempDir dir;
  const std::string path = dir / "signed.clf";
  WriteFile(path, ReversingLog(false));
  std::vector<std::string> warnings;
  ReaderOptions options;
  options.on_warning = [&](const std::string& w) { warnings.push_back(w); };
  LogInfo info;
  const auto scans = ReadAll(path, options, &info);
  ASSERT_EQ(scans.size(), 41u);
  EXPECT_NEAR(scans.back().odom.x, 0.05 * std::cos(0.5), 1e-6);  // the ODOM before it: 1.95 m back
  EXPECT_EQ(info.odometry_reversals, 0);
  EXPECT_TRUE(warnings.empty());
}

TEST(CarmenReaderErrors, OdometryLeadNeedsOrderedTimestampsAndAValidValue) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  WriteFile(path,
            "FLASER 2 1 1 0 0 0 0 0 0 2.0 host 0\n"
            "FLASER 2 1 1 0 0 0 0 0 0 1.0 host 0\n");
  EXPECT_EQ(CountScans(path), 2);  // without the option the order does not matter
  ReaderOptions options;
  options.odometry_lead_s = 0.5;
  try {
    ReadAll(path, options);
    ADD_FAILURE() << "no error";
  } catch (const LogError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(std::string(e.what()).find("earlier than the previous"), std::string::npos)
        << e.what();
  }
  for (double bad : {-0.1, 11.0, std::nan("")}) {
    options.odometry_lead_s = bad;
    EXPECT_NE(options.Validate().find("odometry_lead_s"), std::string::npos) << bad;
    EXPECT_THROW(OpenLog(path, options), LogError) << bad;
  }
  options.odometry_lead_s = 0.5;
  WriteFile(dir / "x.rawlog", "");
  try {
    OpenLog(dir / "x.rawlog", options);
    ADD_FAILURE() << "no error";
  } catch (const LogError& e) {
    EXPECT_NE(std::string(e.what()).find("CARMEN logs only"), std::string::npos) << e.what();
  }
}

TEST(CarmenReaderErrors, NonNumericRange) {
  TempDir dir;
  const std::string path = dir / "bad.clf";
  WriteFile(path, "ODOM 0 0 0 0 0 0 1.0 host 0\nFLASER 3 1 2x 3 0 0 0 0 0 0 1.0 host 0\n");
  ExpectLogError(path, 2, "not a number: '2x'");
}

TEST(CarmenReaderErrors, NanPose) {
  TempDir dir;
  const std::string path = dir / "bad.clf";
  WriteFile(path, "FLASER 3 1 2 3 0 nan 0 0 0 0 1.0 host 0\n");
  ExpectLogError(path, 1, "laser pose");
  const std::string odom = dir / "odom.clf";
  WriteFile(odom, "ODOM 0 0 inf 0 0 0 1.0 host 0\n");
  ExpectLogError(odom, 1, "not finite");
}

TEST(CarmenReaderErrors, BadBeamCountAndParam) {
  TempDir dir;
  const std::string count = dir / "count.clf";
  WriteFile(count, "# c\nFLASER -3 1 2 3 0 0 0 0 0 0 1.0 host 0\n");
  ExpectLogError(count, 2, "num_readings");
  const std::string param = dir / "param.clf";
  WriteFile(param, "PARAM robot_front_laser_max abc nohost 0\n");
  ExpectLogError(param, 1, "not a number: 'abc'");
  const std::string fov = dir / "fov.clf";
  WriteFile(fov, "PARAM laser_front_laser_fov 400 nohost 0\n");
  ExpectLogError(fov, 1, "laser_front_laser_fov must be in (0, 360]");
  const std::string robot = dir / "robot.clf";
  WriteFile(robot, "ROBOTLASER1 0 -1.5 3.0 0.75 5.0 0.01 0 5 1 2 5 6 7 0 0 0 0 1.0 host 0\n");
  ExpectLogError(robot, 1, "ROBOTLASER1: expected");
}

// A log whose last line was cut off mid-line is read up to the line before, with a
// warning naming the cut line; plain and compressed alike.
TEST(CarmenReaderErrors, TruncatedLastLineIsSkippedWithAWarning) {
  FOGSLAM_REQUIRE_DATASET(gz, "intel.clf.gz");
  TempDir dir;
  const std::string whole = dir / "whole.clf";
  const std::string path = dir / "cut.clf";
  // 20 whole lines, then the 21st (a FLASER) cut off in the middle, without newline.
  ASSERT_EQ(RunShell("zcat '" + gz + "' | head -n 20 > '" + whole + "' && zcat '" + gz +
                     "' | head -n 21 | head -c -400 > '" + path + "'")
                .exit_code,
            0);
  const std::string cut_gz = dir / "cut2.clf.gz";
  ASSERT_EQ(RunShell("gzip -c '" + path + "' > '" + cut_gz + "'").exit_code, 0);
  const std::vector<LaserScan> expected = ReadAll(whole);
  ASSERT_GT(expected.size(), 2u);
  for (const std::string& log : {path, cut_gz}) {
    std::vector<std::string> warnings;
    LogInfo info;
    const std::vector<LaserScan> scans = ReadWarning(log, &warnings, &info);
    ASSERT_EQ(scans.size(), expected.size()) << log;
    EXPECT_EQ(scans.back().ranges_m, expected.back().ranges_m) << log;
    EXPECT_EQ(info.cut_off_line, 21) << log;
    ASSERT_EQ(warnings.size(), 1u) << log;
    EXPECT_EQ(warnings[0].rfind(log + ":21: the last line is cut off (no newline)", 0), 0u)
        << warnings[0];
    EXPECT_NE(warnings[0].find("expected 191 fields"), std::string::npos) << warnings[0];
    EXPECT_NE(warnings[0].find("read up to line 20"), std::string::npos) << warnings[0];
  }
}

// The same cut after a malformed line in the middle: the middle line is an error naming
// its line and field.
TEST(CarmenReaderErrors, MalformedMiddleLineStaysAnError) {
  FOGSLAM_REQUIRE_DATASET(gz, "intel.clf.gz");
  TempDir dir;
  const std::string path = dir / "bad.clf";
  ASSERT_EQ(RunShell("zcat '" + gz + "' | head -n 21 | sed '12s/ [^ ]* nohost / abc nohost /' | " +
                     "head -c -400 > '" + path + "' && sed -n 12p '" + path + "' | grep -q ' abc '")
                .exit_code,
            0);
  ExpectLogError(path, 12, "(ipc_timestamp) is not a number: 'abc'");
}

// A last line without newline that parses is an ordinary last line: no warning.
TEST(CarmenReaderErrors, LastLineWithoutNewlineThatParsesIsKept) {
  TempDir dir;
  const std::string path = dir / "log.clf";
  WriteFile(path, "FLASER 3 1 2 3 0 0 0 0 0 0 1.0 host 0\nFLASER 3 1 2 3 0 0 0 0 0 0 2.0 host 0");
  std::vector<std::string> warnings;
  LogInfo info;
  EXPECT_EQ(ReadWarning(path, &warnings, &info).size(), 2u);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(info.cut_off_line, 0);
}

TEST(CarmenReaderErrors, MissingFileAndBadOptions) {
  try {
    OpenLog("/nonexistent/x.clf");
    ADD_FAILURE() << "no error";
  } catch (const LogError& e) {
    EXPECT_EQ(e.file(), "/nonexistent/x.clf");
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("cannot open"), std::string::npos) << e.what();
  }
  TempDir dir;
  WriteFile(dir / "ok.clf", "");
  ReaderOptions options;
  options.max_range_m = -1.0;
  EXPECT_THROW(OpenLog(dir / "ok.clf", options), LogError);
  EXPECT_NE(options.Validate().find("max_range_m"), std::string::npos);
  EXPECT_EQ(CountScans(dir / "ok.clf"), 0);
}

}  // namespace
}  // namespace fogslam_io
