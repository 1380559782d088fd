// OpenLog and `fogslam inspect`: every shared log end to end through the command line.
#include "fogslam_io/log_reader.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::RunFogslam;
using fogslam_test::TempDir;

// The value of "key":<number> in a one-line JSON object, or "" when absent.
std::string JsonField(const std::string& json, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = json.find(needle);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size();
  size_t end = start;
  if (json[start] == '"') {
    end = json.find('"', start + 1) + 1;
  } else {
    while (end < json.size() && json[end] != ',' && json[end] != '}') ++end;
  }
  return json.substr(start, end - start);
}

struct Expected {
  const char* file;
  const char* scans;       // SOURCES.md
  const char* no_returns;  // counted with awk over the FLASER ranges
  const char* beams;
  const char* offset_x;
  const char* range_min;  // SOURCES.md, range min-max
  const char* range_max;
  const char* odometry_reversals;  // ODOM lines with tv < 0 from the first forward one
};

TEST(InspectCommand, ScanCountsOfEverySharedLog) {
  const Expected logs[] = {
      {"intel.clf.gz", "13631", "68313", "180", "0", "0.2", "81.83", "0"},
      {"intel.clf.bz2", "13631", "68313", "180", "0", "0.2", "81.83", "0"},
      {"aces.clf.gz", "7374", "11139", "180", "0", "0.31", "50", "0"},
      {"aces.clf.bz2", "7374", "11139", "180", "0", "0.31", "50", "0"},
      {"fr079.clf.gz", "4934", "36881", "360", "-0.04", "0.12", "81.91", "505"},
      {"fr079.clf.bz2", "4934", "36881", "360", "-0.04", "0.12", "81.91", "505"},
      // Killian: >= 50 m by default: 39757 readings of 51.0x plus 180 in [50, 51).
      {"mit-killian.reconstructed.clf.gz", "17480", "39937", "180", "0", "0.24", "51.22", "0"},
  };
  for (const Expected& e : logs) {
    FOGSLAM_REQUIRE_DATASET(path, e.file);
    SCOPED_TRACE(e.file);
    const auto r = RunFogslam("inspect --json --log '" + path + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(JsonField(r.output, "format"), "\"carmen\"");
    EXPECT_EQ(JsonField(r.output, "scans"), e.scans) << r.output;
    EXPECT_EQ(JsonField(r.output, "no_returns"), e.no_returns) << r.output;
    EXPECT_EQ(JsonField(r.output, "beams_min"), e.beams);
    EXPECT_EQ(JsonField(r.output, "beams_max"), e.beams);
    EXPECT_EQ(JsonField(r.output, "x"), e.offset_x) << r.output;
    EXPECT_EQ(JsonField(r.output, "laser_pose_mismatches"), "0");
    EXPECT_EQ(JsonField(r.output, "odometry_reversals"), e.odometry_reversals) << r.output;
    EXPECT_EQ(JsonField(r.output, "range_min_m"), e.range_min);
    EXPECT_EQ(JsonField(r.output, "range_max_m"), e.range_max);
    EXPECT_FALSE(JsonField(r.output, "read_s").empty());
  }
}

TEST(InspectCommand, TextOutputAndMaxRangeFlag) {
  FOGSLAM_REQUIRE_DATASET(path, "fr079.clf.bz2");
  auto r = RunFogslam("inspect --log '" + path + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("scans:            4934\n"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("at or beyond 80.990 m (from log)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("laser offset:     x -0.0400"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("read time:"), std::string::npos);
  r = RunFogslam("inspect --json --max-range 10 --log '" + path + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(JsonField(r.output, "max_range_source"), "\"option\"");
  EXPECT_EQ(JsonField(r.output, "max_range_m"), "10");
  EXPECT_EQ(JsonField(r.output, "front_laser_max_m"), "80.99");
  const long no_returns = std::stol(JsonField(r.output, "no_returns"));
  EXPECT_GT(no_returns, 36881);  // every reading >= 10 m now counts
}

TEST(InspectCommand, BadUsageAndBadInput) {
  auto r = RunFogslam("inspect --log x.clf --bogus 1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("bogus"), std::string::npos) << r.output;
  r = RunFogslam("inspect");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("log"), std::string::npos) << r.output;
  r = RunFogslam("inspect --log x.clf --max-range -3");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  r = RunFogslam("inspect --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--max-range"), std::string::npos) << r.output;

  r = RunFogslam("inspect --log /nonexistent/log.clf");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("/nonexistent/log.clf: cannot open"), std::string::npos) << r.output;

  TempDir dir;
  const std::string bad = dir / "bad.clf";
  {
    std::ofstream out(bad);
    out << "# header\nODOM 0 0 0 0 0 0 1.0 host 0\nODOM 0 zero 0 0 0 0 1.0 host 0\n";
  }
  r = RunFogslam("inspect --log '" + bad + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(bad + ":3: ODOM: field 2 (pose) is not a number: 'zero'"),
            std::string::npos)
      << r.output;
}

TEST(OpenLog, HeaderOnlyLogHasNoScans) {
  TempDir dir;
  const std::string path = dir / "empty.log";
  {
    std::ofstream out(path);
    out << "# only a comment\n";
  }
  auto reader = OpenLog(path);
  LaserScan scan;
  EXPECT_FALSE(reader->Next(&scan));
  EXPECT_EQ(reader->info().header, "# only a comment\n");
  EXPECT_EQ(reader->info().format, "carmen");
}

}  // namespace
}  // namespace fogslam_io
