// MRPT rawlog reader: a piece of a CARMEN log written as a rawlog with MRPT's own
// classes, in both rawlog layouts, plain and gzip-compressed, read back.
#include <gtest/gtest.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/io/CFileOutputStream.h>
#include <mrpt/obs/CActionCollection.h>
#include <mrpt/obs/CActionRobotMovement2D.h>
#include <mrpt/obs/CObservation2DRangeScan.h>
#include <mrpt/obs/CObservationComment.h>
#include <mrpt/obs/CObservationIMU.h>
#include <mrpt/obs/CObservationImage.h>
#include <mrpt/obs/CObservationOdometry.h>
#include <mrpt/obs/CSensoryFrame.h>
#include <mrpt/poses/CPose2D.h>
#include <mrpt/poses/CPose3D.h>
#include <mrpt/serialization/CArchive.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fogslam_io/geometry.h"
#include "fogslam_io/log_reader.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::TempDir;

std::vector<LaserScan> ReadAll(const std::string& path, const ReaderOptions& options = {},
                               LogInfo* info = nullptr) {
  auto reader = OpenLog(path, options);
  std::vector<LaserScan> scans;
  LaserScan scan;
  while (reader->Next(&scan)) scans.push_back(scan);
  if (info != nullptr) *info = reader->info();
  return scans;
}

std::vector<LaserScan> FirstScans(const std::string& path, size_t count) {
  auto reader = OpenLog(path);
  std::vector<LaserScan> scans;
  LaserScan scan;
  while (scans.size() < count && reader->Next(&scan)) scans.push_back(scan);
  return scans;
}

// MRPT spreads `aperture` over N beams with both ends included; our CARMEN scans step
// pi/180 from -pi/2, so the written aperture is (N-1) * step.
mrpt::obs::CObservation2DRangeScan::Ptr ToMrpt(const LaserScan& s, bool right_to_left) {
  auto obs = mrpt::obs::CObservation2DRangeScan::Create();
  const size_t n = s.ranges_m.size();
  obs->resizeScan(n);
  for (size_t i = 0; i < n; ++i) {
    const size_t k = right_to_left ? i : n - 1 - i;
    obs->setScanRange(k, s.ranges_m[i]);
    obs->setScanRangeValidity(k, s.valid[i] != 0);
  }
  obs->aperture = static_cast<float>(s.angle_increment_rad * (n - 1));
  obs->rightToLeft = right_to_left;
  obs->maxRange = static_cast<float>(s.max_range_m);
  obs->sensorPose =
      mrpt::poses::CPose3D(s.laser_offset.x, s.laser_offset.y, 0.0, s.laser_offset.theta, 0.0, 0.0);
  obs->timestamp = mrpt::Clock::fromDouble(s.ipc_timestamp);
  obs->sensorLabel = "LASER";
  return obs;
}

// Observation-only layout: CObservationOdometry then CObservation2DRangeScan per scan.
template <class Stream>
void WriteObservationOnly(Stream& stream, const std::vector<LaserScan>& scans, bool right_to_left) {
  auto archive = mrpt::serialization::archiveFrom(stream);
  for (const LaserScan& s : scans) {
    auto odometry = mrpt::obs::CObservationOdometry::Create();
    odometry->odometry = mrpt::poses::CPose2D(s.odom.x, s.odom.y, s.odom.theta);
    odometry->timestamp = mrpt::Clock::fromDouble(s.ipc_timestamp);
    archive << *odometry;
    archive << *ToMrpt(s, right_to_left);
  }
}

// Action-observation layout: per scan a CActionCollection with its odometry increment
// under `model` (the first one the first pose itself, from (0, 0, 0)), then a
// CSensoryFrame holding `others` around the scan.
void WriteActionObservation(
    const std::string& path, const std::vector<LaserScan>& scans,
    const mrpt::obs::CActionRobotMovement2D::TMotionModelOptions& model = {},
    const std::vector<mrpt::obs::CObservation::Ptr>& others = {}) {
  mrpt::io::CFileGZOutputStream out(path);
  auto archive = mrpt::serialization::archiveFrom(out);
  Pose2D previous;
  for (const LaserScan& s : scans) {
    const Pose2D increment = Between(previous, s.odom);
    previous = s.odom;
    mrpt::obs::CActionRobotMovement2D move;
    move.computeFromOdometry(mrpt::poses::CPose2D(increment.x, increment.y, increment.theta),
                             model);
    move.timestamp = mrpt::Clock::fromDouble(s.ipc_timestamp);
    mrpt::obs::CActionCollection actions;
    actions.insert(move);
    mrpt::obs::CSensoryFrame frame;
    if (!others.empty()) frame.insert(others.front());
    frame.insert(ToMrpt(s, true));
    for (size_t i = 1; i < others.size(); ++i) frame.insert(others[i]);
    archive << actions << frame;
  }
}

void ExpectSameScans(const std::vector<LaserScan>& expected, const std::vector<LaserScan>& actual,
                     double pose_tolerance) {
  ASSERT_EQ(actual.size(), expected.size());
  for (size_t k = 0; k < expected.size(); ++k) {
    const LaserScan& e = expected[k];
    const LaserScan& a = actual[k];
    SCOPED_TRACE("scan " + std::to_string(k) + " from " + e.source);
    EXPECT_NEAR(a.ipc_timestamp, e.ipc_timestamp, 1e-6);  // MRPT stores 100 ns ticks
    EXPECT_NEAR(a.odom.x, e.odom.x, pose_tolerance);
    EXPECT_NEAR(a.odom.y, e.odom.y, pose_tolerance);
    EXPECT_NEAR(NormalizeAngle(a.odom.theta - e.odom.theta), 0.0, pose_tolerance);
    EXPECT_NEAR(a.laser_offset.x, e.laser_offset.x, 1e-12);
    EXPECT_NEAR(a.laser_offset.theta, e.laser_offset.theta, 1e-12);
    EXPECT_EQ(a.ranges_m, e.ranges_m);
    EXPECT_EQ(a.valid, e.valid);
    EXPECT_FLOAT_EQ(static_cast<float>(a.max_range_m),
                    static_cast<float>(e.max_range_m));  // MRPT: float
    const double aperture = e.angle_increment_rad * (e.ranges_m.size() - 1);
    EXPECT_NEAR(a.angle_increment_rad, e.angle_increment_rad, 1e-7);
    EXPECT_NEAR(a.angle_min_rad, -aperture / 2, 1e-7);
    if (::testing::Test::HasFailure()) return;
  }
}

TEST(RawlogReader, ObservationOnlyRoundTripPlainAndGz) {
  FOGSLAM_REQUIRE_DATASET(carmen, "intel.clf.gz");
  const auto scans = FirstScans(carmen, 200);
  ASSERT_EQ(scans.size(), 200u);
  long carmen_no_returns = 0;
  for (const auto& s : scans)
    for (uint8_t v : s.valid) carmen_no_returns += !v;
  ASSERT_GT(carmen_no_returns, 0);  // the piece exercises no-return marking
  TempDir dir;
  const std::string plain = dir / "intel.rawlog";
  const std::string gz = dir / "intel-gz.rawlog";
  {
    mrpt::io::CFileOutputStream out(plain);
    WriteObservationOnly(out, scans, /*right_to_left=*/true);
  }
  {
    mrpt::io::CFileGZOutputStream out(gz);
    WriteObservationOnly(out, scans, /*right_to_left=*/true);
  }
  for (const std::string& path : {plain, gz}) {
    SCOPED_TRACE(path);
    std::vector<OdometryReading> odometry;
    ReaderOptions options;
    options.on_odometry = [&](const OdometryReading& r) { odometry.push_back(r); };
    LogInfo info;
    const auto back = ReadAll(path, options, &info);
    ExpectSameScans(scans, back, 1e-12);
    EXPECT_EQ(odometry.size(), scans.size());
    EXPECT_EQ(info.format, "rawlog");
    EXPECT_EQ(info.odometry_readings, 200);
    EXPECT_EQ(info.front_laser_max_m, kDefaultNoReturnRangeM);
    EXPECT_EQ(info.max_range_source, MaxRangeSource::kLog);
    ASSERT_FALSE(back.empty());
    EXPECT_EQ(back[0].source, path + "#1");  // object 0 is the odometry
    const auto r = fogslam_test::RunFogslam("inspect --json --log '" + path + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("\"format\":\"rawlog\",\"scans\":200,"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("\"no_returns\":" + std::to_string(carmen_no_returns) + ","),
              std::string::npos)
        << r.output;
  }
}

TEST(RawlogReader, ClockwiseScansAreReversed) {
  FOGSLAM_REQUIRE_DATASET(carmen, "aces.clf.gz");
  const auto scans = FirstScans(carmen, 20);
  TempDir dir;
  const std::string path = dir / "cw.rawlog";
  {
    mrpt::io::CFileOutputStream out(path);
    WriteObservationOnly(out, scans, /*right_to_left=*/false);
  }
  ExpectSameScans(scans, ReadAll(path), 1e-12);
}

TEST(RawlogReader, ActionObservationRoundTrip) {
  FOGSLAM_REQUIRE_DATASET(carmen, "fr079.clf.gz");
  const auto scans = FirstScans(carmen, 150);
  ASSERT_EQ(scans.size(), 150u);
  TempDir dir;
  const std::string path = dir / "fr079.rawlog.gz";
  WriteActionObservation(path, scans);
  LogInfo info;
  const auto back = ReadAll(path, {}, &info);
  // Poses are recomposed from increments: equal up to rounding.
  ExpectSameScans(scans, back, 1e-9);
  EXPECT_EQ(info.odometry_readings, 150);
  EXPECT_EQ(info.front_laser_offset.x, -0.04);
  EXPECT_FLOAT_EQ(static_cast<float>(info.front_laser_max_m), 80.99f);
}

TEST(RawlogReader, MrptValidityAndMaxRangeOption) {
  TempDir dir;
  const std::string path = dir / "v.rawlog";
  LaserScan s;
  s.ipc_timestamp = 10.0;
  s.angle_increment_rad = 0.1;
  s.max_range_m = 20.0;
  s.ranges_m = {1.0f, 2.0f, 25.0f, 3.0f};
  s.valid = {1, 0, 1, 1};  // beam 1 invalid by MRPT's flag, beam 2 beyond maxRange
  {
    mrpt::io::CFileOutputStream out(path);
    WriteObservationOnly(out, {s}, true);
  }
  auto back = ReadAll(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].valid, (std::vector<uint8_t>{1, 0, 0, 1}));
  ReaderOptions options;
  options.max_range_m = 2.5;
  LogInfo info;
  back = ReadAll(path, options, &info);
  EXPECT_EQ(back[0].valid, (std::vector<uint8_t>{1, 0, 0, 0}));
  EXPECT_EQ(back[0].max_range_m, 2.5);
  EXPECT_EQ(info.max_range_source, MaxRangeSource::kOption);
}

TEST(RawlogReader, CorruptRawlogIsAnError) {
  TempDir dir;
  const std::string path = dir / "junk.rawlog";
  {
    std::ofstream out(path, std::ios::binary);
    out << "this is not an MRPT archive at all, just text\n";
  }
  try {
    ReadAll(path);
    ADD_FAILURE() << "no LogError";
  } catch (const LogError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find("object #0"), std::string::npos) << e.what();
  }
}

// Other sensors' objects in both layouts (an IMU, a camera image, a comment), a scan with
// intensities, odometry with encoders and velocities, and Thrun's motion model: the
// reader skips what it does not use and reads the scans and odometry as without them.
TEST(RawlogReader, OtherSensorClassesAreSkipped) {
  FOGSLAM_REQUIRE_DATASET(carmen, "intel.clf.gz");
  const auto scans = FirstScans(carmen, 20);
  ASSERT_EQ(scans.size(), 20u);
  TempDir dir;
  const std::string flat = dir / "others.rawlog";
  const std::string frames = dir / "others-frames.rawlog.gz";
  auto imu = mrpt::obs::CObservationIMU::Create();
  imu->sensorLabel = "IMU";
  imu->set(mrpt::obs::IMU_WZ, 0.25);
  auto image = mrpt::obs::CObservationImage::Create();
  image->image = mrpt::img::CImage(8, 6, mrpt::img::CH_GRAY);
  image->sensorLabel = "CAMERA";
  auto comment = mrpt::obs::CObservationComment::Create();
  comment->text = "recorded in the corridor";
  {
    mrpt::io::CFileOutputStream out(flat);
    auto archive = mrpt::serialization::archiveFrom(out);
    archive << *comment;
    for (const LaserScan& s : scans) {
      auto odometry = mrpt::obs::CObservationOdometry::Create();
      odometry->odometry = mrpt::poses::CPose2D(s.odom.x, s.odom.y, s.odom.theta);
      odometry->timestamp = mrpt::Clock::fromDouble(s.ipc_timestamp);
      odometry->hasEncodersInfo = true;
      odometry->encoderLeftTicks = 12;
      odometry->hasVelocities = true;
      odometry->velocityLocal = mrpt::math::TTwist2D(0.5, 0.0, 0.1);
      archive << *imu << *odometry << *image;
      auto laser = ToMrpt(s, true);
      laser->setScanHasIntensity(true);
      for (size_t i = 0; i < laser->getScanSize(); ++i) laser->setScanIntensity(i, 7);
      archive << *laser;
    }
  }
  const std::string thrun = dir / "others-thrun.rawlog";
  WriteActionObservation(frames, scans, {}, {imu, image});
  mrpt::obs::CActionRobotMovement2D::TMotionModelOptions thrun_model;
  thrun_model.modelSelection = mrpt::obs::CActionRobotMovement2D::mmThrun;
  thrun_model.thrunModel.nParticlesCount = 50;
  WriteActionObservation(thrun, scans, thrun_model, {imu, image});
  ExpectSameScans(scans, ReadAll(flat), 1e-12);
  ExpectSameScans(scans, ReadAll(frames), 1e-9);
  // Thrun's model: MRPT draws the pose change's samples as it reads, so the odometry is
  // their mean; the scans are the same.
  const auto drawn = ReadAll(thrun);
  ASSERT_EQ(drawn.size(), scans.size());
  for (size_t k = 0; k < scans.size(); ++k) EXPECT_EQ(drawn[k].ranges_m, scans[k].ranges_m);
}

// Replaces the 4 bytes at `offset` of the file by `value` (little-endian).
void Patch(const std::string& path, size_t offset, uint32_t value) {
  std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
  f.seekp(static_cast<std::streamoff>(offset));
  for (int i = 0; i < 4; ++i) f.put(static_cast<char>((value >> (8 * i)) & 0xff));
}

// Where `text` first occurs in the file, plus `after`.
size_t Find(const std::string& path, const std::string& text, size_t after = 0) {
  std::ifstream in(path, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t at = bytes.find(text);
  EXPECT_NE(at, std::string::npos) << text;
  return at + after;
}

// Reading `path` ends in a LogError naming the file whose message holds `text`.
void ExpectError(const std::string& path, const std::string& text) {
  try {
    ReadAll(path);
    ADD_FAILURE() << "no LogError for " << path;
  } catch (const LogError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// A length or count beyond the end of the file is an error naming the object, its class
// and the field, before MRPT makes room for what it says.
TEST(RawlogReader, LengthBeyondTheFileIsAnErrorNamingTheField) {
  TempDir dir;
  LaserScan s;
  s.ipc_timestamp = 10.0;
  s.angle_increment_rad = 0.1;
  s.max_range_m = 20.0;
  s.ranges_m = {1.0f, 2.0f, 3.0f};
  s.valid = {1, 1, 1};
  const auto write = [&](const std::string& name) {
    const std::string path = dir / name;
    mrpt::io::CFileOutputStream out(path);
    WriteObservationOnly(out, {s}, true);
    return path;
  };
  // Odometry: its CPose2D object, then sensorLabel's length.
  const std::string odometry = write("odometry.rawlog");
  const size_t label = Find(odometry, "CPose2D", 7 + 1 + 24 + 1);
  Patch(odometry, label, 0xC0000000u);
  ExpectError(odometry,
              "object #0: mrpt::obs::CObservationOdometry (version 2): "
              "sensorLabel: a string of 3221225472 characters");
  // The scan: after its CPose3D object, the beam count.
  const std::string beams = write("beams.rawlog");
  const size_t count = Find(beams, "CPose3D", 7 + 1 + 96 + 1);
  Patch(beams, count, 0xFFFFFFFFu);
  ExpectError(beams,
              "object #1: mrpt::obs::CObservation2DRangeScan (version 7): "
              "scan: 4294967295 elements of 4 bytes");
  // A sensory frame's observation count.
  const std::string frame = dir / "frame.rawlog";
  {
    mrpt::io::CFileOutputStream out(frame);
    auto archive = mrpt::serialization::archiveFrom(out);
    mrpt::obs::CSensoryFrame sf;
    sf.insert(ToMrpt(s, true));
    archive << sf;
  }
  Patch(frame, Find(frame, "CSensoryFrame", 13 + 1), 0x40000000u);
  ExpectError(frame,
              "object #0: mrpt::obs::CSensoryFrame (version 2): observation "
              "count: 1073741824 objects, but the file ends");
  // A class MRPT does not know where the scan holds its pose.
  const std::string pose = write("pose.rawlog");
  {
    std::fstream f(pose, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(Find(pose, "CPose3D")));
    f.put('X');
  }
  ExpectError(pose,
              "CObservation2DRangeScan (version 7): class name: "
              "'mrpt::poses::XPose3D'");
}

}  // namespace
}  // namespace fogslam_io
