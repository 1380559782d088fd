// The model builder: the JSON instance format (every key, every kind of bad value), the
// derived Te, Tc, We, Wc, the capacities and the K-tier generalisation.
#include "fogslam_offload/model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>

namespace fogslam_offload {
namespace {

// A valid instance; `replace` swaps the text of one key's value ("" removes the key).
std::string Instance(const std::map<std::string, std::string>& replace = {}) {
  const std::map<std::string, std::string> base = {
      {"X", "120"},      {"X_min", "60"},   {"rho", "10"},     {"Pr", "0.006"},
      {"Pe", "0.002"},   {"Pc", "0.001"},   {"Ore", "0.0003"}, {"Oec", "0.002"},
      {"Ler", "0.0001"}, {"Lce", "0.0005"}, {"Er", "0.03"},    {"Eo", "0.002"},
      {"omega", "1.0"},  {"Ethr", "40"},    {"Ce", "0.01"},    {"Cc", "0.004"},
      {"alpha", "1"},    {"beta", "1.5"},   {"Tres", "0.5"},   {"cloud_available", "true"}};
  std::string s = "{";
  bool first = true;
  for (const char* key : kPaperInputKeys) {
    std::string value = base.at(key);
    const auto it = replace.find(key);
    if (it != replace.end()) value = it->second;
    if (value.empty()) continue;
    s += std::string(first ? "" : ",\n ") + "\"" + key + "\": " + value;
    first = false;
  }
  for (const auto& [k, v] : replace) {
    if (base.count(k) == 0) s += ", \"" + k + "\": " + v;
  }
  return s + "}";
}

std::string ErrorOf(const std::string& text) {
  try {
    ParsePaperInputs(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ModelTest, ParsesAValidInstance) {
  const PaperInputs in = ParsePaperInputs(Instance());
  EXPECT_EQ(in.particles, 120);
  ASSERT_TRUE(in.min_particles.has_value());
  EXPECT_EQ(*in.min_particles, 60);
  EXPECT_EQ(in.rho, 10.0);
  EXPECT_EQ(in.robot_process_s, 0.006);
  EXPECT_EQ(in.cloud_to_edge_s, 0.0005);
  EXPECT_EQ(in.energy_budget_j, 40.0);
  EXPECT_EQ(in.cloud_cost_weight, 1.5);
  EXPECT_EQ(in.deadline_s, 0.5);
  EXPECT_TRUE(in.cloud_available);
  const PaperInputs none =
      ParsePaperInputs(Instance({{"X_min", "null"}, {"cloud_available", "false"}}));
  EXPECT_FALSE(none.min_particles.has_value());
  EXPECT_FALSE(none.cloud_available);
  // Integral values written with an exponent are integers too.
  EXPECT_EQ(ParsePaperInputs(Instance({{"X", "1.2e2"}})).particles, 120);
}

TEST(ModelTest, RoundTripsThroughJson) {
  const PaperInputs in = ParsePaperInputs(Instance());
  const PaperInputs back = ParsePaperInputs(PaperInputsToJson(in));
  EXPECT_EQ(PaperInputsToJson(back), PaperInputsToJson(in));
  EXPECT_EQ(back.edge_to_cloud_s, in.edge_to_cloud_s);
}

TEST(ModelTest, EveryMissingKeyIsNamed) {
  for (const char* key : kPaperInputKeys) {
    const std::string err = ErrorOf(Instance({{key, ""}}));
    EXPECT_EQ(err, std::string("missing key \"") + key + "\"");
  }
}

TEST(ModelTest, EveryNegativeOrNonFiniteValueIsNamed) {
  for (const char* key : kPaperInputKeys) {
    const std::string k = key;
    if (k == "cloud_available") continue;
    const std::string neg = ErrorOf(Instance({{key, "-1"}}));
    EXPECT_NE(neg.find("key \"" + k + "\" must be >= 0"), std::string::npos) << neg;
    const std::string inf = ErrorOf(Instance({{key, "1e999"}}));
    EXPECT_NE(inf.find("key \"" + k + "\" must be finite"), std::string::npos) << inf;
    const std::string str = ErrorOf(Instance({{key, "\"3\""}}));
    EXPECT_NE(str.find("key \"" + k + "\": expected"), std::string::npos) << str;
  }
}

TEST(ModelTest, OtherBadValuesAreNamed) {
  EXPECT_NE(ErrorOf(Instance({{"X", "12.5"}})).find("key \"X\" must be an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Instance({{"X_min", "3.5"}})).find("key \"X_min\" must be an integer"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Instance({{"X", "null"}})).find("key \"X\": expected an integer, got null"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Instance({{"X_min", "121"}})).find("key \"X_min\" (121) must be <= X (120)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Instance({{"X", "2e9"}})).find("key \"X\" must be <= 1000000000"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Instance({{"cloud_available", "1"}}))
                .find("key \"cloud_available\": expected true or false"),
            std::string::npos);
  EXPECT_NE(ErrorOf(Instance({{"rho", "[1]"}})).find("key \"rho\": expected a number, got array"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(Instance({{"gamma", "1"}})), "unknown key \"gamma\"");
  EXPECT_EQ(ErrorOf("[1, 2]"), "instance must be a JSON object, got array");
  EXPECT_NE(ErrorOf("{\"X\": 1,").find("line 1, column 9"), std::string::npos)
      << ErrorOf("{\"X\": 1,");
  EXPECT_NE(ErrorOf(Instance({{"Tres", "0.5, \"Tres\": 1"}})).find("duplicate key \"Tres\""),
            std::string::npos);
}

TEST(ModelTest, DerivesTheThreeTiers) {
  const PaperInputs in = ParsePaperInputs(Instance());
  const Model m = BuildModel(ToOffloadInputs(in));
  ASSERT_EQ(m.tiers.size(), 3u);
  EXPECT_EQ(m.tiers[0].name, "robot");
  EXPECT_EQ(m.tiers[1].name, "edge");
  EXPECT_EQ(m.tiers[2].name, "cloud");
  EXPECT_DOUBLE_EQ(m.tiers[0].time_s, 0.006);                                     // Pr
  EXPECT_DOUBLE_EQ(m.tiers[1].time_s, 0.002 + 0.0003 + 0.0001);                   // Te
  EXPECT_DOUBLE_EQ(m.tiers[2].time_s, 0.001 + 0.0003 + 0.002 + 0.0005 + 0.0001);  // Tc
  EXPECT_DOUBLE_EQ(m.tiers[0].cost, 0.03);                                        // Er
  EXPECT_DOUBLE_EQ(m.tiers[1].cost, 0.002 + 1 * 0.01);                            // We
  EXPECT_DOUBLE_EQ(m.tiers[2].cost, 0.002 + 1.5 * 0.004);                         // Wc
  EXPECT_EQ(m.particles, 120);
  EXPECT_EQ(*m.min_particles, 60);
  EXPECT_EQ(m.deadline_s, 0.5);
  // Robot: x*1.0 <= 40, x*0.03 <= 40, x*0.002 <= 40 and x*0.006 <= 0.5 -> 40 (omega binds).
  EXPECT_EQ(TierCapacity(m, 0), 40);
  // Edge: x * 0.0024 <= 0.5 -> 208, capped at X = 120. Cloud: x * 0.0039 <= 0.5 -> 128 -> 120.
  EXPECT_EQ(TierCapacity(m, 1), 120);
  EXPECT_EQ(TierCapacity(m, 2), 120);
  PaperInputs down = in;
  down.cloud_available = false;
  EXPECT_EQ(TierCapacity(BuildModel(ToOffloadInputs(down)), 2), 0);
  PaperInputs tight = in;
  tight.deadline_s = 0.1;
  EXPECT_EQ(TierCapacity(BuildModel(ToOffloadInputs(tight)), 0), 16);  // 16 * 0.006 = 0.096
}

TEST(ModelTest, LargestCountIsExactOnTheProduct) {
  EXPECT_EQ(LargestCount(0.1, 0.3, 100), 2);  // 3 * 0.1 = 0.30000000000000004 > 0.3
  EXPECT_EQ(LargestCount(0.1, 0.30000000000000004, 100), 3);
  EXPECT_EQ(LargestCount(0.0, 5.0, 7), 7);
  EXPECT_EQ(LargestCount(1.0, -1.0, 7), 0);
  EXPECT_EQ(LargestCount(1.0, 1e300, 7), 7);
  EXPECT_EQ(LargestCount(3.0, 9.0, 100), 3);
  for (int n = 1; n < 2000; ++n) {
    const double t = 0.0123 * n;
    EXPECT_EQ(LargestCount(0.0123, t, 100000), n) << n;
  }
}

TEST(ModelTest, GeneralisesToKTiers) {
  OffloadInputs in = ToOffloadInputs(ParsePaperInputs(Instance()));
  WorkerInputs extra;
  extra.name = "edge2";
  extra.kind = TierKind::kEdge;
  extra.process_s = 0.003;
  extra.send_s = 0.0004;
  extra.return_s = 0.0002;
  extra.cost = 0.02;
  extra.cost_weight = 0.5;
  extra.available = false;
  in.workers.push_back(extra);
  const Model m = BuildModel(in);
  ASSERT_EQ(m.tiers.size(), 4u);
  EXPECT_DOUBLE_EQ(m.tiers[3].time_s, 0.0036);
  EXPECT_DOUBLE_EQ(m.tiers[3].cost, 0.002 + 0.5 * 0.02);
  EXPECT_EQ(TierCapacity(m, 3), 0);
}

TEST(ModelTest, ValidateNamesTheField) {
  OffloadInputs in = ToOffloadInputs(ParsePaperInputs(Instance()));
  EXPECT_EQ(in.Validate(), "");
  OffloadInputs bad = in;
  bad.workers[1].process_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(bad.Validate().find("workers[1] (cloud).process_s must be finite"), std::string::npos)
      << bad.Validate();
  EXPECT_THROW(BuildModel(bad), std::invalid_argument);
  bad = in;
  bad.robot.energy_budget_j = -3;
  EXPECT_NE(bad.Validate().find("robot.energy_budget_j must be >= 0, got -3"), std::string::npos);
  bad = in;
  bad.particles = -1;
  EXPECT_NE(bad.Validate().find("particles must be in"), std::string::npos);
  bad = in;
  bad.min_particles = 500;
  EXPECT_NE(bad.Validate().find("min_particles must be in"), std::string::npos);
  bad = in;
  bad.workers[0].kind = TierKind::kRobot;
  EXPECT_NE(bad.Validate().find("kind must be edge or cloud"), std::string::npos);
  bad = in;
  bad.workers[0].cost = 1e308;
  bad.workers[0].cost_weight = 1e10;
  EXPECT_NE(bad.Validate().find("overflows"), std::string::npos);
}

}  // namespace
}  // namespace fogslam_offload
