#include "fogslam_cli/flags.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace fogslam_cli {
namespace {

struct Args {
  explicit Args(std::vector<std::string> a) : strings(std::move(a)) {
    for (auto& s : strings) argv.push_back(s.data());
  }
  int argc() const { return static_cast<int>(argv.size()); }
  std::vector<std::string> strings;
  std::vector<char*> argv;
};

class FlagParserTest : public ::testing::Test {
 protected:
  FlagParserTest() : parser_("fogslam test", "a test command") {
    parser_.AddString("out", &out_, "output folder", /*required=*/true);
    parser_.AddInt("seed", &seed_, "seed");
    parser_.AddDouble("drift", &drift_, "drift");
    parser_.AddBool("json", &json_, "json output");
  }
  ParseResult Parse(std::vector<std::string> a) {
    a.insert(a.begin(), {"fogslam", "test"});
    Args args(a);
    return parser_.Parse(args.argc(), args.argv.data(), 2, &error_);
  }
  FlagParser parser_;
  std::string out_;
  int64_t seed_ = 1;
  double drift_ = 0.5;
  bool json_ = false;
  std::string error_;
};

TEST_F(FlagParserTest, ParsesAllKinds) {
  ASSERT_EQ(Parse({"--out", "dir", "--seed=7", "--drift", "0.25", "--json"}), ParseResult::kOk)
      << error_;
  EXPECT_EQ(out_, "dir");
  EXPECT_EQ(seed_, 7);
  EXPECT_DOUBLE_EQ(drift_, 0.25);
  EXPECT_TRUE(json_);
  EXPECT_TRUE(parser_.IsSet("seed"));
}

TEST_F(FlagParserTest, KeepsDefaults) {
  ASSERT_EQ(Parse({"--out", "d"}), ParseResult::kOk);
  EXPECT_EQ(seed_, 1);
  EXPECT_DOUBLE_EQ(drift_, 0.5);
  EXPECT_FALSE(json_);
  EXPECT_FALSE(parser_.IsSet("seed"));
}

TEST_F(FlagParserTest, UnknownFlagIsNamed) {
  EXPECT_EQ(Parse({"--out", "d", "--bogus", "1"}), ParseResult::kError);
  EXPECT_NE(error_.find("--bogus"), std::string::npos) << error_;
}

TEST_F(FlagParserTest, BadValuesAreNamed) {
  EXPECT_EQ(Parse({"--out", "d", "--seed", "7x"}), ParseResult::kError);
  EXPECT_NE(error_.find("--seed"), std::string::npos);
  EXPECT_EQ(Parse({"--out", "d", "--drift", "nan"}), ParseResult::kError);
  EXPECT_NE(error_.find("--drift"), std::string::npos);
}

TEST_F(FlagParserTest, MissingRequiredAndValue) {
  EXPECT_EQ(Parse({"--seed", "3"}), ParseResult::kError);
  EXPECT_NE(error_.find("--out"), std::string::npos);
}

TEST_F(FlagParserTest, MissingValueAndPositional) {
  EXPECT_EQ(Parse({"--out"}), ParseResult::kError);
  EXPECT_NE(error_.find("needs a value"), std::string::npos);
}

TEST_F(FlagParserTest, PositionalAndDuplicates) {
  EXPECT_EQ(Parse({"--out", "d", "stray"}), ParseResult::kError);
  EXPECT_NE(error_.find("stray"), std::string::npos);
}

TEST_F(FlagParserTest, Duplicate) {
  EXPECT_EQ(Parse({"--out", "d", "--out", "e"}), ParseResult::kError);
  EXPECT_NE(error_.find("twice"), std::string::npos);
}

TEST(FlagParserStrings, ARepeatableFlagKeepsEveryValueInOrder) {
  FlagParser parser("fogslam test", "a test command");
  std::vector<std::string> logs;
  parser.AddStrings("log", &logs, "input log", /*required=*/true);
  std::string error;
  Args none({"fogslam", "test"});
  EXPECT_EQ(parser.Parse(none.argc(), none.argv.data(), 2, &error), ParseResult::kError);
  EXPECT_NE(error.find("--log"), std::string::npos);
  Args args({"fogslam", "test", "--log", "a.clf", "--log=b.clf", "--log", "a.clf"});
  ASSERT_EQ(parser.Parse(args.argc(), args.argv.data(), 2, &error), ParseResult::kOk) << error;
  EXPECT_EQ(logs, (std::vector<std::string>{"a.clf", "b.clf", "a.clf"}));
  EXPECT_NE(parser.Usage().find("several times"), std::string::npos);
}

TEST_F(FlagParserTest, SwitchTakesNoValue) {
  EXPECT_EQ(Parse({"--out", "d", "--json=1"}), ParseResult::kError);
}

TEST_F(FlagParserTest, HelpWins) {
  EXPECT_EQ(Parse({"--help"}), ParseResult::kHelp);
  const std::string usage = parser_.Usage();
  EXPECT_NE(usage.find("--out"), std::string::npos);
  EXPECT_NE(usage.find("(required)"), std::string::npos);
  EXPECT_NE(usage.find("(default: 1)"), std::string::npos);
}

}  // namespace
}  // namespace fogslam_cli
