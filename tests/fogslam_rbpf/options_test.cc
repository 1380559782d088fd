#include "fogslam_rbpf/options.h"

#include <gtest/gtest.h>
#include <mrpt/config/CConfigFile.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "test_util.h"

namespace fogslam_rbpf {
namespace {

std::string Write(const fogslam_test::TempDir& dir, const std::string& text) {
  const std::string path = dir / "c.ini";
  std::ofstream(path) << text;
  return path;
}

TEST(OptionsTest, DefaultsAreValid) { EXPECT_TRUE(FilterOptions().Validate().empty()); }

TEST(OptionsTest, ValidateNamesTheBadField) {
  FilterOptions o;
  o.resample_threshold = 1.5;
  o.kernel_size = -1;
  const auto e = o.Validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NE(e[0].find("kernel_size"), std::string::npos);
  EXPECT_NE(e[1].find("resample_threshold"), std::string::npos);
}

TEST(OptionsTest, LoadsKeysOverTheDefaults) {
  fogslam_test::TempDir dir;
  const auto o = LoadOptions(Write(dir,
                                   "[slam]\nusable_range_m = 12.5\nproposal = gmapping\n"
                                   "kernel_size = 2\nno_return_clears = true\n"));
  EXPECT_DOUBLE_EQ(o.usable_range_m, 12.5);
  EXPECT_EQ(o.proposal, ProposalMode::kGmapping);
  EXPECT_EQ(o.kernel_size, 2);
  EXPECT_TRUE(o.no_return_clears);
  EXPECT_DOUBLE_EQ(o.resolution_m, FilterOptions().resolution_m);
}

TEST(OptionsTest, UnknownKeysBadValuesAndInvalidFieldsAreNamed) {
  fogslam_test::TempDir dir;
  const std::string path =
      Write(dir, "[slam]\nusable_rang_m = 1\nkernel_size = 1.5\nobs_gain = -1\n[other]\nx=1\n");
  try {
    LoadOptions(path);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("unknown key 'usable_rang_m'"), std::string::npos) << m;
    EXPECT_NE(m.find("'kernel_size'"), std::string::npos) << m;
    EXPECT_NE(m.find("obs_gain"), std::string::npos) << m;
    EXPECT_NE(m.find("[other]"), std::string::npos) << m;
  }
  EXPECT_THROW(LoadOptions(dir / "missing.ini"), std::runtime_error);
}

TEST(OptionsTest, ReaderSectionLoadsAndBadKeysOrValuesAreNamed) {
  fogslam_test::TempDir dir;
  const std::string path = Write(dir, "[slam]\nbeam_skip = 1\n[reader]\nodometry_lead_s = 0.25\n");
  EXPECT_EQ(LoadReaderOptions(path).odometry_lead_s, 0.25);
  EXPECT_EQ(LoadOptions(path).beam_skip, 1);  // [reader] is a known section
  EXPECT_EQ(LoadReaderOptions(Write(dir, "[slam]\nbeam_skip = 1\n")).odometry_lead_s, 0.0);
  for (const char* bad : {"[reader]\nodometry_lead_s = -0.5\n", "[reader]\nodometry_lead_s = x\n",
                          "[reader]\nodometry_lag_s = 1\n"}) {
    const std::string p = Write(dir, bad);
    for (int loader = 0; loader < 2; ++loader) {
      try {
        if (loader == 0)
          LoadReaderOptions(p);
        else
          LoadOptions(p);
        ADD_FAILURE() << "no error: " << bad;
      } catch (const std::runtime_error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(p), std::string::npos) << m;
        EXPECT_NE(m.find("[reader]"), std::string::npos) << m;
        EXPECT_NE(m.find("odometry_l"), std::string::npos) << m;
      }
    }
  }
  EXPECT_EQ(LoadReaderOptions(Write(dir, "[reader]\nodometry_lead_s = 0.25\n")).max_range_m, 0.0);
  EXPECT_EQ(LoadReaderOptions(Write(dir, "[reader]\nmax_range_m = 51.05\n")).max_range_m, 51.05);
  try {
    LoadReaderOptions(Write(dir, "[reader]\nmax_range_m = -2\n"));
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("max_range_m"), std::string::npos) << e.what();
  }
}

TEST(OptionsTest, ShippedConfigsLoadAndAreChosenByName) {
  for (const char* n : {"intel", "aces", "fr079", "mit-killian", "sim"}) {
    const std::string path = ShippedConfigDir() + "/" + n + ".ini";
    EXPECT_NO_THROW(LoadOptions(path)) << path;
    // Killian's and fr079's odometry run ahead of their lasers (their .ini files).
    const std::string name(n);
    EXPECT_EQ(LoadReaderOptions(path).odometry_lead_s,
              name == "mit-killian" ? 0.63 : name == "fr079" ? 0.10 : 0.0)
        << path;
  }
  EXPECT_EQ(ChooseConfig("/data/intel.clf.gz", ""), ShippedConfigDir() + "/intel.ini");
  EXPECT_EQ(ChooseConfig("/x/mit-killian.reconstructed.clf.gz", ""),
            ShippedConfigDir() + "/mit-killian.ini");
  EXPECT_EQ(ChooseConfig("/x/log.clf", "# mit-killian (MIT Killian Court)"),
            ShippedConfigDir() + "/mit-killian.ini");
  EXPECT_EQ(ChooseConfig("/x/run3/sim.clf", ""), ShippedConfigDir() + "/sim.ini");
  EXPECT_EQ(ChooseConfig("/x/other.clf", "# CARMEN Logfile"), "");
}

// A shipped config states facts of the sensor and the log only: its [slam] section is
// empty (every filter setting is the one default) and its [reader] keys are the ones
// that describe how the log was recorded. A key a log seems to need beyond these is a
// defect of the defaults.
TEST(OptionsTest, ShippedConfigsStateOnlySensorAndLogFacts) {
  const std::set<std::string> facts = {"odometry_lead_s", "max_range_m"};
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(ShippedConfigDir())) {
    if (entry.path().extension() != ".ini") continue;
    ++files;
    const std::string path = entry.path().string();
    mrpt::config::CConfigFile cfg(path);
    std::vector<std::string> sections, keys;
    cfg.getAllSections(sections);
    for (const auto& sec : sections) EXPECT_EQ(sec, "reader") << path << ": section [" << sec << "]";
    cfg.getAllKeys("slam", keys);
    EXPECT_TRUE(keys.empty()) << path << ": sets filter key " << (keys.empty() ? "" : keys[0]);
    keys.clear();
    cfg.getAllKeys("reader", keys);
    for (const auto& k : keys) EXPECT_TRUE(facts.count(k)) << path << ": [reader] " << k;
  }
  EXPECT_GE(files, 5);
}

}  // namespace
}  // namespace fogslam_rbpf
