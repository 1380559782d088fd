// Parameter loading from a private namespace into the plain option structs, without a
// roscore: the namespace is the XmlRpc struct the parameter server returns for it.
#include "fogslam_ros/params.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "fogslam_tiers/key_file.h"
#include "test_util.h"

namespace fogslam_ros {
namespace {

using fogslam_test::RunShell;
using fogslam_test::TempDir;

// Loads YAML with PyYAML, as rosparam (and so roslaunch's <rosparam>) does, and turns
// the top-level mapping into an XmlRpc struct.
XmlRpc::XmlRpcValue FromYaml(const std::string& yaml, const TempDir& dir) {
  const std::string in = dir / "params.yaml";
  std::ofstream(in) << yaml;
  const auto r = RunShell(
      "/usr/bin/python3 -c \"import sys, yaml\n"
      "for k, v in yaml.safe_load(open(sys.argv[1])).items():\n"
      "  t = 'bool' if isinstance(v, bool) else 'int' if isinstance(v, int) else "
      "'double' if isinstance(v, float) else 'list' if isinstance(v, list) else 'str'\n"
      "  print(k, t, '\\x1f'.join(map(str, v)) if t == 'list' else v)\" " +
      in);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  XmlRpc::XmlRpcValue tree;
  std::istringstream lines(r.output);
  for (std::string line; std::getline(lines, line);) {
    std::istringstream f(line);
    std::string key, type, value;
    f >> key >> type;
    std::getline(f, value);
    if (!value.empty() && value[0] == ' ') value.erase(0, 1);
    if (type == "bool")
      tree[key] = value == "True";
    else if (type == "int")
      tree[key] = std::stoi(value);
    else if (type == "double")
      tree[key] = std::stod(value);
    else if (type == "list") {
      XmlRpc::XmlRpcValue list;
      list.setSize(0);
      std::istringstream items(value);
      int i = 0;
      for (std::string item; std::getline(items, item, '\x1f');) list[i++] = item;
      tree[key] = list;
    } else
      tree[key] = value;
  }
  return tree;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(FilterParams, NothingSetKeepsTheDefaults) {
  EXPECT_EQ(DumpFilterOptions(FilterOptionsFromParams(XmlRpc::XmlRpcValue(), "/n/filter")),
            DumpFilterOptions(fogslam_rbpf::FilterOptions()));
}

TEST(FilterParams, ValuesOfEachKind) {
  XmlRpc::XmlRpcValue t;
  t["resolution_m"] = 0.1;
  t["usable_range_m"] = 20;  // YAML integer for a double: accepted
  t["kernel_size"] = 2;
  t["no_return_clears"] = true;
  t["proposal"] = std::string("gmapping");
  const auto o = FilterOptionsFromParams(t, "/n/filter");
  EXPECT_DOUBLE_EQ(o.resolution_m, 0.1);
  EXPECT_DOUBLE_EQ(o.usable_range_m, 20.0);
  EXPECT_EQ(o.kernel_size, 2);
  EXPECT_TRUE(o.no_return_clears);
  EXPECT_EQ(o.proposal, fogslam_rbpf::ProposalMode::kGmapping);
}

TEST(FilterParams, EveryBadParameterIsNamed) {
  XmlRpc::XmlRpcValue t;
  t["resolutoin_m"] = 0.1;
  t["kernel_size"] = 1.5;
  t["proposal"] = std::string("fast");
  t["no_return_clears"] = 1;
  const std::string e = ErrorOf([&] { FilterOptionsFromParams(t, "/robot/filter"); });
  EXPECT_NE(e.find("/robot/filter/resolutoin_m: unknown parameter"), std::string::npos) << e;
  EXPECT_NE(e.find("/robot/filter/kernel_size: must be an integer, got a number"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("/robot/filter/proposal: must be one of paper, gmapping, got 'fast'"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("/robot/filter/no_return_clears: must be true or false, got an integer"),
            std::string::npos)
      << e;
}

TEST(FilterParams, ValidateFailureNamesTheParameter) {
  XmlRpc::XmlRpcValue t;
  t["resolution_m"] = -1.0;
  t["resample_threshold"] = 2.0;
  const std::string e = ErrorOf([&] { FilterOptionsFromParams(t, "/robot/filter"); });
  EXPECT_NE(e.find("/robot/filter/resolution_m must be in"), std::string::npos) << e;
  EXPECT_NE(e.find("/robot/filter/resample_threshold must be in [0, 1]"), std::string::npos) << e;
  t = XmlRpc::XmlRpcValue();
  t["obs_gain"] = std::numeric_limits<double>::infinity();
  EXPECT_NE(
      ErrorOf([&] { FilterOptionsFromParams(t, "/f"); }).find("/f/obs_gain: must be a finite"),
      std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              FilterOptionsFromParams(XmlRpc::XmlRpcValue(3), "/f");
            }).find("/f: must be a namespace of parameters, got an integer"),
            std::string::npos);
}

// Every shipped .ini loads through the ROS loader to the same options as through
// fogslam_rbpf::LoadOptions: the defaults, since a shipped config sets no filter key.
TEST(FilterParams, ShippedConfigsLoadTheDefaultsThroughBothLoaders) {
  const std::string dir = fogslam_rbpf::ShippedConfigDir();
  int configs = 0;
  for (const char* name : {"intel", "aces", "fr079", "mit-killian", "sim"}) {
    const std::string path = dir + "/" + name + ".ini";
    SCOPED_TRACE(path);
    std::ifstream in(path);
    ASSERT_TRUE(in) << "shipped config missing";
    XmlRpc::XmlRpcValue t;
    int keys = 0;
    // Only the filter's section: [reader] (the log reader's options, e.g. Killian's
    // odometry_lead_s) has no ROS counterpart; a node reads no CARMEN log.
    bool filter_section = true;
    for (std::string line; std::getline(in, line);) {
      if (!line.empty() && line[0] == '[') filter_section = line.rfind("[slam]", 0) == 0;
      if (line.empty() || line[0] == '#' || line[0] == '[' || !filter_section) continue;
      const auto eq = line.find('=');
      ASSERT_NE(eq, std::string::npos) << line;
      auto trim = [](std::string s) {
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(0, 1);
        return s;
      };
      const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
      // As YAML would type the same text.
      char* end = nullptr;
      const long as_int = std::strtol(value.c_str(), &end, 10);
      if (value == "true" || value == "false")
        t[key] = value == "true";
      else if (*end == '\0')
        t[key] = static_cast<int>(as_int);
      else if (std::strtod(value.c_str(), &end), *end == '\0')
        t[key] = std::stod(value);
      else
        t[key] = value;
      ++keys;
    }
    EXPECT_EQ(keys, 0);
    EXPECT_EQ(DumpFilterOptions(FilterOptionsFromParams(t, "/n/filter")),
              DumpFilterOptions(fogslam_rbpf::LoadOptions(path)));
    EXPECT_EQ(DumpFilterOptions(fogslam_rbpf::LoadOptions(path)),
              DumpFilterOptions(fogslam_rbpf::FilterOptions{}));
    ++configs;
  }
  EXPECT_EQ(configs, 5);
}

// The startup dump is YAML that loads back (through PyYAML, as rosparam reads it) to the
// same options, and every key in it is one the .ini loader knows too.
TEST(FilterParams, DumpReloadsToTheSameOptions) {
  TempDir dir;
  fogslam_rbpf::FilterOptions o;
  o.resolution_m = 0.025;
  o.proposal = fogslam_rbpf::ProposalMode::kGmapping;
  o.no_return_clears = true;
  o.kernel_size = 3;
  o.min_score = 123.456789012345;
  o.usable_range_m = 30.0;
  const std::string dump = DumpFilterOptions(o);
  EXPECT_NE(dump.find("resolution_m: 0.025\n"), std::string::npos) << dump;
  EXPECT_NE(dump.find("proposal: \"gmapping\"\n"), std::string::npos) << dump;
  EXPECT_NE(dump.find("usable_range_m: 30.0\n"), std::string::npos) << dump;
  EXPECT_EQ(DumpFilterOptions(FilterOptionsFromParams(FromYaml(dump, dir), "/n/filter")), dump);
  std::string ini = "[slam]\n";
  std::istringstream lines(dump);
  for (std::string line; std::getline(lines, line);) {
    const auto colon = line.find(": ");
    std::string value = line.substr(colon + 2);
    if (value.front() == '"') value = value.substr(1, value.size() - 2);
    ini += line.substr(0, colon) + " = " + value + "\n";
  }
  std::ofstream(dir / "dump.ini") << ini;
  EXPECT_EQ(DumpFilterOptions(fogslam_rbpf::LoadOptions(dir / "dump.ini")), dump);
}

TEST(SolveParams, LoadValidateDump) {
  XmlRpc::XmlRpcValue t;
  t["node_limit"] = 5000000000.0;  // beyond XmlRpc's 32-bit integers
  t["relative_tolerance"] = 1e-9;
  const auto o = SolveOptionsFromParams(t, "/edge/fogslam_offload/Ilp");
  EXPECT_EQ(o.node_limit, 5000000000LL);
  EXPECT_EQ(DumpSolveOptions(o), "node_limit: 5000000000\nrelative_tolerance: 1.0e-09\n");
  t["relative_tolerance"] = 0.5;
  EXPECT_NE(ErrorOf([&] {
              SolveOptionsFromParams(t, "/edge/fogslam_offload/Ilp");
            }).find("/edge/fogslam_offload/Ilp/relative_tolerance must be in [0, 1e-3]"),
            std::string::npos);
  t["relative_tolerance"] = 0.0;
  t["node_limit"] = 2.5;
  EXPECT_NE(ErrorOf([&] {
              SolveOptionsFromParams(t, "/e/p");
            }).find("/e/p/node_limit: must be an integer, got a number"),
            std::string::npos);
}

TEST(NodeParams, SubNamespacesAndPolicy) {
  XmlRpc::XmlRpcValue t;
  t["map_frame"] = std::string("world");
  t["odom_source"] = std::string("topic");
  t["policy"] = std::string("fogslam_offload/StaticEdge");
  t["filter"]["resolution_m"] = 0.1;
  t["tier"]["role"] = std::string("edge");
  t["fogslam_offload"]["StaticEdge"]["node_limit"] = 10;
  const NodeOptions o = NodeOptionsFromParams(t, "/edge");
  EXPECT_EQ(o.map_frame, "world");
  EXPECT_EQ(o.odom_source, "topic");
  EXPECT_EQ(o.policy, "fogslam_offload/StaticEdge");
  EXPECT_NE(DumpNodeOptions(o).find("policy: \"fogslam_offload/StaticEdge\"\n"), std::string::npos);

  t["odom_source"] = std::string("wheels");
  t["rate"] = 3;
  t["filter"] = 1;
  const std::string e = ErrorOf([&] { NodeOptionsFromParams(t, "/edge"); });
  EXPECT_NE(e.find("/edge/odom_source: must be one of tf, topic, got 'wheels'"), std::string::npos)
      << e;
  EXPECT_NE(e.find("/edge/rate: unknown parameter"), std::string::npos) << e;
  EXPECT_NE(e.find("/edge/filter: must be a namespace of parameters"), std::string::npos) << e;

  XmlRpc::XmlRpcValue frames;
  frames["odom_frame"] = std::string("base_link");
  EXPECT_NE(ErrorOf([&] { NodeOptionsFromParams(frames, "/r"); }).find("/r/map_frame must differ"),
            std::string::npos);
  XmlRpc::XmlRpcValue policy;
  policy["policy"] = std::string("ilp");
  EXPECT_NE(ErrorOf([&] {
              NodeOptionsFromParams(policy, "/e");
            }).find("/e/policy must be a plugin lookup name"),
            std::string::npos);
}

TEST(TierParams, FromDefaultsAndParams) {
  fogslam_tiers::TierConfig defaults;
  defaults.role = "edge";
  defaults.worker_id = "edge";
  XmlRpc::XmlRpcValue t;
  t["url"] = std::string("udpm://239.255.76.67:7667?ttl=0");
  TempDir dir;
  const std::string key_file = dir / "key";
  fogslam_tiers::WriteKeyFile(key_file, "0123456789abcdef0123");
  t["key_file"] = key_file;
  t["out_dir"] = std::string("/tmp/x");
  t["particles"] = 60;
  t["workers"][0] = std::string("robot");
  t["workers"][1] = std::string("cloud-1");
  fogslam_tiers::TierConfig c = TierConfigFromParams(t, "/edge/tier", defaults);
  EXPECT_EQ(c.role, "edge");
  EXPECT_EQ(c.particles, 60);
  EXPECT_EQ(c.workers, (std::vector<std::string>{"robot", "cloud-1"}));
  t["workers"] = std::string("robot,cloud-1,cloud-2");
  c = TierConfigFromParams(t, "/edge/tier", defaults);
  EXPECT_EQ(c.workers, (std::vector<std::string>{"robot", "cloud-1", "cloud-2"}));
  EXPECT_EQ(c.key, "0123456789abcdef0123");
  EXPECT_EQ(DumpTierConfig(c).find(c.key), std::string::npos);  // the dump names the file only
  EXPECT_EQ(DumpTierConfig(TierConfigFromParams(FromYaml(DumpTierConfig(c), dir), "/e/tier")),
            DumpTierConfig(c));

  t["particles"] = 0;
  const std::string e = ErrorOf([&] { TierConfigFromParams(t, "/edge/tier", defaults); });
  EXPECT_NE(e.find("/edge/tier/particles: must be in [1, 100000]"), std::string::npos) << e;
  ASSERT_EQ(chmod(key_file.c_str(), 0640), 0);
  t["particles"] = 60;
  const std::string k = ErrorOf([&] { TierConfigFromParams(t, "/edge/tier", defaults); });
  EXPECT_NE(k.find("/edge/tier/key_file: " + key_file + ": key file has mode 0640"),
            std::string::npos)
      << k;
}

// The ROS table knows every key the config-file format has (TierConfigToText writes them
// all), so a field added to TierConfig cannot be silently missing from the parameters.
TEST(TierParams, SameKeysAsTheConfigFile) {
  auto keys = [](const std::string& text, char sep) {
    std::vector<std::string> k;
    std::istringstream lines(text);
    for (std::string line; std::getline(lines, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::string key = line.substr(0, line.find(sep));
      while (!key.empty() && key.back() == ' ') key.pop_back();
      k.push_back(key);
    }
    std::sort(k.begin(), k.end());
    return k;
  };
  fogslam_tiers::TierConfig c;
  const auto file_keys = keys(fogslam_tiers::TierConfigToText(c), '=');
  EXPECT_GT(file_keys.size(), 20u);
  EXPECT_EQ(keys(DumpTierConfig(c), ':'), file_keys);
}

// "key" of each "key: value" line, sorted.
std::vector<std::string> DumpKeys(const std::string& dump) {
  std::vector<std::string> k;
  std::istringstream lines(dump);
  for (std::string line; std::getline(lines, line);) k.push_back(line.substr(0, line.find(':')));
  std::sort(k.begin(), k.end());
  return k;
}

// The ROS table is the one the reference is generated from: it must hold every key the
// .ini loader accepts, so that none is missing from docs/configuration.md.
TEST(FilterParams, SameKeysAsTheIniLoader) {
  EXPECT_EQ(DumpKeys(DumpFilterOptions({})), fogslam_rbpf::FilterOptionKeys());
}

TEST(ReaderParams, EveryKeyLoadsThroughTheIniLoader) {
  TempDir dir;
  fogslam_io::ReaderOptions o;
  o.max_range_m = 40.0;
  o.odometry_lead_s = 0.5;
  std::string ini = "[reader]\n";
  std::istringstream lines(DumpReaderOptions(o));
  for (std::string line; std::getline(lines, line);) {
    const auto colon = line.find(": ");
    ini += line.substr(0, colon) + " = " + line.substr(colon + 2) + "\n";
  }
  std::ofstream(dir / "reader.ini") << ini;
  const fogslam_io::ReaderOptions back = fogslam_rbpf::LoadReaderOptions(dir / "reader.ini");
  EXPECT_EQ(back.max_range_m, 40.0);
  EXPECT_EQ(back.odometry_lead_s, 0.5);
  EXPECT_EQ(DumpReaderOptions(back), DumpReaderOptions(o));
}

// Every key of every table has its row in the reference, with a meaning.
TEST(ConfigurationReference, EveryKeyHasARowWithAMeaning) {
  const std::string ref = ConfigurationReference();
  std::vector<std::string> keys;
  for (const std::string& dump : {DumpFilterOptions({}), DumpReaderOptions({}), DumpTierConfig({}),
                                  DumpNodeOptions({}), DumpSolveOptions({})}) {
    for (const std::string& k : DumpKeys(dump)) keys.push_back(k);
  }
  EXPECT_GT(keys.size(), 110u);  // every table was read (not a count of the keys)
  std::istringstream lines(ref);
  std::map<std::string, int> rows;
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind("| `", 0) != 0) continue;
    const std::string key = line.substr(3, line.find('`', 3) - 3);
    ++rows[key];
    const std::string meaning = line.substr(line.rfind(" | ", line.size() - 3) + 3);
    EXPECT_GT(meaning.size(), 5u) << line;
  }
  for (const std::string& k : keys) EXPECT_GE(rows[k], 1) << k << " has no row";
}

}  // namespace
}  // namespace fogslam_ros
