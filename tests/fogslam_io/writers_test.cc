#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fogslam_io/log_reader.h"
#include "fogslam_io/map_writers.h"
#include "fogslam_io/stats_writer.h"
#include "test_util.h"

namespace fogslam_io {
namespace {

using fogslam_test::ReadFile;
using fogslam_test::TempDir;

// A 2.0 m x 1.5 m grid at 0.05 m with origin (-1, -0.5): an occupied wall along
// x in [0, 0.5) at y in [0, 0.05), free cells left of x = 0, unknown elsewhere, and a
// few cells with in-between values. MRPT cell values are free-probabilities.
mrpt::maps::COccupancyGridMap2D TestGrid() {
  mrpt::maps::COccupancyGridMap2D g(-1.0, 1.0, -0.5, 1.0, 0.05);
  g.fill(0.5f);
  for (unsigned cy = 0; cy < g.getSizeY(); ++cy)
    for (unsigned cx = 0; cx < g.getSizeX(); ++cx)
      if (g.idx2x(cx) < 0.0) g.setCell(cx, cy, 1.0f);
  for (int i = 0; i < 10; ++i) g.setCell(g.x2idx(0.025 + 0.05 * i), g.y2idx(0.025), 0.0f);
  g.setCell(g.x2idx(0.525), g.y2idx(0.525), 0.3f);  // occupancy 0.7: occupied
  g.setCell(g.x2idx(0.575), g.y2idx(0.525), 0.6f);  // occupancy 0.4: unknown
  g.setCell(g.x2idx(0.625), g.y2idx(0.525), 0.9f);  // occupancy 0.1: free
  return g;
}

// Reads a binary PGM (P5, comments allowed) into width, height and pixels.
bool ReadPgm(const std::string& path, int* w, int* h, std::string* pixels) {
  const std::string data = ReadFile(path);
  std::istringstream in(data);
  std::string magic;
  in >> magic;
  if (magic != "P5") return false;
  int vals[3];
  for (int i = 0; i < 3; ++i) {
    in >> std::ws;
    while (in.peek() == '#') {
      std::string skip;
      std::getline(in, skip);
      in >> std::ws;
    }
    in >> vals[i];
  }
  in.get();  // the single whitespace byte before the raster
  *w = vals[0];
  *h = vals[1];
  if (vals[2] != 255) return false;
  *pixels = data.substr(static_cast<size_t>(in.tellg()));
  return static_cast<int>(pixels->size()) == *w * *h;
}

std::string YamlValue(const std::string& yaml, const std::string& key) {
  std::istringstream in(yaml);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return line.substr(key.size() + 2);
  return "<missing>";
}

int ExpectedPixel(float mrpt_cell) {
  const double occ = 1.0 - mrpt_cell;
  return occ > 0.65 ? 0 : occ < 0.196 ? 254 : 205;
}

TEST(MapWritersTest, PgmYamlRoundTripMatchesEveryCell) {
  TempDir dir;
  const auto grid = TestGrid();
  WriteMapPgmYaml(grid, dir / "map");
  int w = 0, h = 0;
  std::string px;
  ASSERT_TRUE(ReadPgm(dir / "map.pgm", &w, &h, &px));
  ASSERT_EQ(w, static_cast<int>(grid.getSizeX()));
  ASSERT_EQ(h, static_cast<int>(grid.getSizeY()));
  int occupied = 0, free = 0, unknown = 0;
  for (int row = 0; row < h; ++row)
    for (int cx = 0; cx < w; ++cx) {
      const int cy = h - 1 - row;  // image top row = largest y
      const int v = static_cast<unsigned char>(px[row * w + cx]);
      ASSERT_EQ(v, ExpectedPixel(grid.getCell(cx, cy))) << "cell " << cx << "," << cy;
      (v == 0 ? occupied : v == 254 ? free : unknown)++;
    }
  EXPECT_EQ(occupied, 11);
  EXPECT_EQ(free, 20 * 30 + 1);
  EXPECT_EQ(unknown, 40 * 30 - occupied - free);
  // The wall cell at (0.025, 0.025) is occupied; (-0.5, 0.5) free; (0.9, 0.9) unknown.
  auto pixel_at = [&](double x, double y) {
    return static_cast<unsigned char>(px[(h - 1 - grid.y2idx(y)) * w + grid.x2idx(x)]);
  };
  EXPECT_EQ(pixel_at(0.025, 0.025), 0);
  EXPECT_EQ(pixel_at(-0.5, 0.5), 254);
  EXPECT_EQ(pixel_at(0.9, 0.9), 205);

  const std::string yaml = ReadFile(dir / "map.yaml");
  EXPECT_EQ(YamlValue(yaml, "image"), "map.pgm");
  EXPECT_NEAR(std::stod(YamlValue(yaml, "resolution")), 0.05, 1e-6);
  EXPECT_EQ(YamlValue(yaml, "origin"), "[-1.000000, -0.500000, 0.0]");
  EXPECT_EQ(YamlValue(yaml, "negate"), "0");
  EXPECT_EQ(YamlValue(yaml, "occupied_thresh"), "0.650");
  EXPECT_EQ(YamlValue(yaml, "free_thresh"), "0.196");
  // Only the two files: no temporary left.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 2);
}

TEST(MapWritersTest, PgmIntoMissingDirectoryFailsNamingTheFile) {
  TempDir dir;
  try {
    WriteMapPgmYaml(TestGrid(), dir / "no/such/map");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/map.pgm"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(MapWritersTest, OctomapReadsBackWithColumnsOfTheGivenHeight) {
  TempDir dir;
  const auto grid = TestGrid();
  const double height = 0.5;  // 10 layers of 0.05 m
  WriteOctomapBt(grid, dir / "map.bt", height);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(dir / "map.bt"));
  EXPECT_NEAR(tree.getResolution(), 0.05, 1e-9);

  auto node = [&](double x, double y, double z) { return tree.search(x, y, z); };
  for (double z : {0.025, 0.25, 0.475}) {
    const auto* occ = node(0.125, 0.025, z);
    ASSERT_NE(occ, nullptr) << "z " << z;
    EXPECT_TRUE(tree.isNodeOccupied(occ));
    const auto* fre = node(-0.5, 0.5, z);
    ASSERT_NE(fre, nullptr);
    EXPECT_FALSE(tree.isNodeOccupied(fre));
    EXPECT_EQ(node(0.9, 0.9, z), nullptr) << "unknown cells stay unknown";
  }
  EXPECT_EQ(node(0.125, 0.025, 0.525), nullptr) << "nothing above the height";
  EXPECT_EQ(node(0.125, 0.025, -0.025), nullptr) << "nothing below z = 0";

  // Occupied and free volume equal the cell counts times the column height.
  double occ_volume = 0.0, free_volume = 0.0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const double v = std::pow(it.getSize(), 3);
    (tree.isNodeOccupied(*it) ? occ_volume : free_volume) += v;
  }
  const double cell_column = 0.05 * 0.05 * height;
  EXPECT_NEAR(occ_volume, 11 * cell_column, 1e-9);
  EXPECT_NEAR(free_volume, (20 * 30 + 1) * cell_column, 1e-9);
}

TEST(MapWritersTest, OctomapEqualsTheTreeBuiltVoxelByVoxel) {
  // The writer builds pruned nodes directly; the straightforward way sets every voxel.
  // Both must give the same file. A grid with an odd origin and irregular content.
  mrpt::maps::COccupancyGridMap2D g(-3.3, 2.05, -1.15, 4.4, 0.05);
  g.fill(0.5f);
  for (unsigned cy = 0; cy < g.getSizeY(); ++cy)
    for (unsigned cx = 0; cx < g.getSizeX(); ++cx) {
      const double x = g.idx2x(cx), y = g.idx2y(cy);
      if (x * x + y * y < 4.0) g.setCell(cx, cy, 1.0f);
      if (std::fabs(x * x + y * y - 4.0) < 0.2 || (cx * 7 + cy * 3) % 23 == 0)
        g.setCell(cx, cy, 0.0f);
    }
  TempDir dir;
  const double height = 0.8;
  WriteOctomapBt(g, dir / "fast.bt", height);
  octomap::OcTree ref(0.05);
  const int layers = 16;
  for (unsigned cy = 0; cy < g.getSizeY(); ++cy)
    for (unsigned cx = 0; cx < g.getSizeX(); ++cx) {
      const CellClass c = ClassifyCell(g.getCell(cx, cy));
      if (c == CellClass::kUnknown) continue;
      for (int k = 0; k < layers; ++k)
        ref.setNodeValue(
            g.idx2x(cx), g.idx2y(cy), (k + 0.5) * 0.05,
            c == CellClass::kOccupied ? ref.getClampingThresMaxLog() : ref.getClampingThresMinLog(),
            true);
    }
  ref.updateInnerOccupancy();
  ASSERT_TRUE(ref.writeBinary(dir / "ref.bt"));
  const std::string fast = ReadFile(dir / "fast.bt"), slow = ReadFile(dir / "ref.bt");
  EXPECT_GT(slow.size(), 1000u);
  EXPECT_TRUE(fast == slow) << "sizes " << fast.size() << " vs " << slow.size();
}

TEST(MapWritersTest, OctomapOfAnAllUnknownGridIsAnEmptyTree) {
  mrpt::maps::COccupancyGridMap2D g(-1.0, 1.0, -1.0, 1.0, 0.05);
  g.fill(0.5f);
  TempDir dir;
  WriteOctomapBt(g, dir / "m.bt", 1.0);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(dir / "m.bt"));
  EXPECT_EQ(tree.size(), 0u);
  EXPECT_NEAR(tree.getResolution(), 0.05, 1e-9);
}

TEST(MapWritersTest, OctomapRejectsNonPositiveHeight) {
  TempDir dir;
  EXPECT_THROW(WriteOctomapBt(TestGrid(), dir / "m.bt", 0.0), std::invalid_argument);
  EXPECT_THROW(WriteOctomapBt(TestGrid(), dir / "m.bt", NAN), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "m.bt"));
}

TEST(TrajectoryTest, RoundTripAtSixDecimals) {
  TempDir dir;
  std::vector<TrajectoryRow> rows = {{976052857.337284, {1.5, -2.25, 3.14159}},
                                     {976052857.537123, {-0.0000004, 1e3, -1.0}}};
  WriteTrajectory(rows, dir / "t.txt");
  EXPECT_EQ(ReadFile(dir / "t.txt"),
            "976052857.337284 1.500000 -2.250000 3.141590\n"
            "976052857.537123 -0.000000 1000.000000 -1.000000\n");
  const auto back = ReadTrajectory(dir / "t.txt");
  ASSERT_EQ(back.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(back[i].ipc_timestamp, rows[i].ipc_timestamp, 1e-6);
    EXPECT_NEAR(back[i].pose.x, rows[i].pose.x, 1e-6);
    EXPECT_NEAR(back[i].pose.y, rows[i].pose.y, 1e-6);
    EXPECT_NEAR(back[i].pose.theta, rows[i].pose.theta, 1e-6);
  }
}

TEST(TrajectoryTest, MalformedLinesNameFileAndLine) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"1 2 3\n", ":1: expected 4 numbers"},
      {"# comment\n\n1 2 3 4\n1 2 x 4\n", ":4: expected 4 numbers"},
      {"1 2 3 4 5\n", ":1: trailing text"},
      {"1 2 nan 4\n", ":1: expected 4 numbers"},
  };
  for (const auto& [text, message] : cases) {
    std::ofstream(dir / "bad.txt") << text;
    try {
      ReadTrajectory(dir / "bad.txt");
      ADD_FAILURE() << "no error for: " << text;
    } catch (const LogError& e) {
      EXPECT_NE(std::string(e.what()).find(dir / "bad.txt" + message), std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW(ReadTrajectory(dir / "missing.txt"), LogError);
  EXPECT_THROW(WriteTrajectory({{0.0, {NAN, 0, 0}}}, dir / "nan.txt"), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(dir / "nan.txt"));
}

TEST(JsonTest, EscapesAndNumbers) {
  JsonObject j;
  j.Add("s", std::string("a\"b\\c\n\t\x01\x7f") + "\xc3\xa9")
      .Add("d", 0.1)
      .Add("tiny", 1e-300)
      .Add("neg0", -0.0)
      .Add("i", int64_t{-9007199254740993})
      .Add("u", uint64_t{18446744073709551615ull})
      .Add("b", true)
      .Add("v", std::vector<double>{1.0, -2.5})
      .Add("o", JsonObject().Add("k", 3))
      .AddNull("n");
  EXPECT_EQ(j.str(),
            "{\"s\":\"a\\\"b\\\\c\\n\\t\\u0001\\u007f\xc3\xa9\",\"d\":0.1,\"tiny\":1e-300,"
            "\"neg0\":0,\"i\":-9007199254740993,\"u\":18446744073709551615,\"b\":true,"
            "\"v\":[1,-2.5],\"o\":{\"k\":3},\"n\":null}");
  EXPECT_EQ(JsonObject()
                .Add("u", 7u)
                .Add("ll", -5LL)
                .Add("z", size_t{9})
                .Add("s", short{-2})
                .Add("f", 0.5f)
                .Add("c", "x")
                .str(),
            "{\"u\":7,\"ll\":-5,\"z\":9,\"s\":-2,\"f\":0.5,\"c\":\"x\"}");
  EXPECT_THROW(JsonObject().Add("x", NAN), std::invalid_argument);
  EXPECT_THROW(JsonObject().Add("x", INFINITY), std::invalid_argument);
  EXPECT_THROW(JsonObject().Add("v", std::vector<double>{1.0, NAN}), std::invalid_argument);
  EXPECT_THROW(JsonObject().Add("x", 1).Add("x", 2), std::invalid_argument);
  // Shortest round trip: parsing the text gives the same double.
  for (double v : {1.0 / 3.0, 2.0e22, 123456.789, 5e-324})
    EXPECT_EQ(std::strtod(JsonNumber(v).c_str(), nullptr), v);
}

TEST(JsonTest, FloatsInTheirOwnShortestForm) {
  // As a double, 81.83f would print as 81.83000183105469.
  EXPECT_EQ(JsonObject().Add("r", 81.83f).Add("z", -0.0f).Add("d", double{81.83f}).str(),
            "{\"r\":81.83,\"z\":0,\"d\":81.83000183105469}");
  EXPECT_THROW(JsonObject().Add("x", static_cast<float>(NAN)), std::invalid_argument);
}

TEST(StatsWriterTest, LinesParseAsJsonAndOnlyCloseCommits) {
  TempDir dir;
  {
    StatsWriter w(dir / "stats.jsonl");
    w.Write(JsonObject().Add("scan", 1).Add("neff", 29.5).Add("tier", "edge"));
    w.Write(JsonObject().Add("scan", 2).Add("note", "quote \" and \\ and \n"));
    EXPECT_TRUE(std::filesystem::exists(dir / "stats.jsonl.partial"));
    EXPECT_FALSE(std::filesystem::exists(dir / "stats.jsonl"));
    w.Close();
    EXPECT_EQ(w.lines_written(), 2);
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "stats.jsonl.partial"));
  // An independent JSON parser reads every line back.
  const auto r = fogslam_test::RunShell(
      "/usr/bin/python3 -c 'import json,sys; rows=[json.loads(l) for l in open(sys.argv[1])]; "
      "print(len(rows), rows[0][\"neff\"], rows[0][\"tier\"], repr(rows[1][\"note\"]))' " +
      (dir / "stats.jsonl"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output, "2 29.5 edge 'quote \" and \\\\ and \\n'\n");

  {
    StatsWriter aborted(dir / "aborted.jsonl");
    aborted.Write(JsonObject().Add("scan", 1));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "aborted.jsonl"));
  EXPECT_FALSE(std::filesystem::exists(dir / "aborted.jsonl.partial"));
  EXPECT_THROW(StatsWriter(dir / "no/such/dir/s.jsonl"), std::runtime_error);
}

}  // namespace
}  // namespace fogslam_io
