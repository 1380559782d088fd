// The package's own strict JSON reader: what it accepts, and that every malformed input
// is rejected with the line and column of the fault.
#include "fogslam_offload/json.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace fogslam_offload {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    ParseJson(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(JsonTest, ParsesEveryValueType) {
  const JsonValue v = ParseJson(
      " {\"a\": [1, -2.5e3, 0, true, false, null], \"b\": {\"c\": "
      "\"x\\n\\\"y\\u00e9\\ud83d\\ude00\"}}\n");
  ASSERT_TRUE(v.IsObject());
  const auto& a = v.object().at("a").array();
  ASSERT_EQ(a.size(), 6u);
  EXPECT_EQ(a[0].number(), 1.0);
  EXPECT_EQ(a[0].number_text(), "1");
  EXPECT_EQ(a[1].number(), -2500.0);
  EXPECT_TRUE(a[3].IsBool() && a[3].bool_value());
  EXPECT_TRUE(a[4].IsBool() && !a[4].bool_value());
  EXPECT_TRUE(a[5].IsNull());
  EXPECT_EQ(v.object().at("b").object().at("c").string_value(), "x\n\"y\xc3\xa9\xf0\x9f\x98\x80");
  EXPECT_TRUE(ParseJson("[]").array().empty());
  EXPECT_TRUE(ParseJson("{}").object().empty());
  EXPECT_EQ(ParseJson("\"\"").string_value(), "");
}

TEST(JsonTest, RejectsMalformedInputWithPosition) {
  struct Case {
    const char* text;
    const char* message;
  };
  const Case cases[] = {
      {"", "line 1, column 1: unexpected end of input"},
      {"{\"a\": 1,}", "line 1, column 9: expected a string key"},
      {"[1, 2,]", "line 1, column 7: unexpected character ']'"},
      {"{\"a\": 1}\n x", "line 2, column 2: unexpected text after the JSON value"},
      {"{\"a\" 1}", "expected ':' after object key"},
      {"{\"a\": 1 \"b\": 2}", "expected ',' or '}' in object"},
      {"[1 2]", "expected ',' or ']' in array"},
      {"// comment\n{}", "unexpected character '/'"},
      {"{\"a\": NaN}", "unexpected character 'N'"},
      {"{\"a\": Infinity}", "unexpected character 'I'"},
      {"{\"a\": 01}", "leading zero in number"},
      {"{\"a\": 1.}", "expected digits after '.'"},
      {"{\"a\": 1e}", "expected digits in number exponent"},
      {"{\"a\": -}", "invalid number"},
      {"{\"a\": +1}", "unexpected character '+'"},
      {"{\"a\": tru}", "invalid literal, expected 'true'"},
      {"{\"a\": \"x}", "unterminated string"},
      {"{\"a\": \"\\q\"}", "invalid escape in string"},
      {"{\"a\": \"\\u12\"}", "invalid \\u escape"},
      {"{\"a\": \"\\udc00\"}", "unpaired surrogate"},
      {"{\"a\": \"tab\there\"}", "control character in string"},
      {"{\"a\": 1, \"a\": 2}", "line 1, column 10: duplicate key \"a\""},
      {"{'a': 1}", "expected a string key"},
  };
  for (const Case& c : cases) {
    const std::string err = ErrorOf(c.text);
    EXPECT_NE(err.find(c.message), std::string::npos) << "input: " << c.text << "\nerror: " << err;
  }
}

TEST(JsonTest, RejectsDeepNesting) {
  const std::string deep = std::string(100, '[') + std::string(100, ']');
  EXPECT_NE(ErrorOf(deep).find("nesting deeper than 64"), std::string::npos);
  const std::string ok = std::string(60, '[') + std::string(60, ']');
  EXPECT_EQ(ErrorOf(ok), "");
}

TEST(JsonTest, HugeNumbersReadAsInfinityForTheCallerToReject) {
  EXPECT_TRUE(std::isinf(ParseJson("1e999").number()));
}

TEST(JsonTest, NumbersRoundTrip) {
  for (double v : {0.0, 1.0, -2.5, 0.1, 1.0 / 3.0, 1e-300, 6.02214076e23, 0.012000000000000002}) {
    EXPECT_EQ(ParseJson(JsonNumber(v)).number(), v) << JsonNumber(v);
  }
  EXPECT_EQ(JsonNumber(0.5), "0.5");
  EXPECT_THROW(JsonNumber(std::nan("")), std::invalid_argument);
}

TEST(JsonTest, QuoteEscapes) {
  EXPECT_EQ(JsonQuote("a\"b\\c\n\x01"), "\"a\\\"b\\\\c\\n\\u0001\"");
  EXPECT_EQ(ParseJson(JsonQuote("a\"b\\c\n\x01")).string_value(), "a\"b\\c\n\x01");
}

}  // namespace
}  // namespace fogslam_offload
