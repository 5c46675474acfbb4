// The checked JSON reader: syntax errors and numbers beyond double range give
// one line with the file, line and column; checked fields name their JSON
// pointer.

#include "softlab/core/json.h"

#include <gtest/gtest.h>

#include "common/input_error.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

using softlab::testing::InputErrorOf;

TEST(JsonTest, SyntaxErrorsNameTheLineAndColumn) {
  const std::string message = InputErrorOf([] { ParseJsonText("{\n  \"a\": 1,\n  \"b\": ]\n}", "m.json"); });
  EXPECT_EQ(message.rfind("m.json:3: JSON syntax error at column 8: ", 0), 0u) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

TEST(JsonTest, NumbersBeyondDoubleRangeAreAnInputError) {
  EXPECT_EQ(InputErrorOf([] { ParseJsonText("{\n  \"youngs_modulus_pa\": 1e999\n}", "m.json"); }),
            "m.json:2: JSON number out of range at column 24: '1e999'");
  EXPECT_EQ(InputErrorOf([] { ParseJsonText("[-1e400]", "g.json"); }), "g.json:1: JSON number out of range at column 2: '-1e400'");
  // The largest doubles still read.
  EXPECT_DOUBLE_EQ(ParseJsonText("[1.7976931348623157e308]", "g.json")[0].get<double>(), 1.7976931348623157e308);
}

TEST(JsonTest, FieldsNameTheirPointer) {
  const Json json = ParseJsonText(R"({"a": {"b": [1, 2.5, -3]}, "n": "x"})", "f.json");
  const JsonField root(json, "f.json");
  EXPECT_EQ(root["a"]["b"].At(1).Number(), 2.5);
  EXPECT_EQ(root["a"]["b"].At(0).Count(), 1);
  EXPECT_EQ(InputErrorOf([&] { root["a"]["c"]; }), "f.json: /a: missing field 'c'");
  EXPECT_EQ(InputErrorOf([&] { root["a"]["b"].At(3); }), "f.json: /a/b: has no element 3");
  EXPECT_EQ(InputErrorOf([&] { root["a"]["b"].At(1).Count(); }).rfind("f.json: /a/b/1: ", 0), 0u);
  EXPECT_EQ(InputErrorOf([&] { root["a"]["b"].At(2).PositiveNumber(); }).rfind("f.json: /a/b/2: ", 0), 0u);
  EXPECT_EQ(InputErrorOf([&] { root["n"].Number(); }), "f.json: /n: must be a number, not \"x\"");
  EXPECT_EQ(InputErrorOf([&] { root["n"]["m"]; }), "f.json: /n: must be an object");
}

}  // namespace
}  // namespace softlab
