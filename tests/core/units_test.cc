#include "softlab/core/units.h"

#include <gtest/gtest.h>

#include "common/input_error.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

using softlab::testing::InputErrorOf;

TEST(UnitsTest, ConvertsTypedQuantitiesToSi) {
  EXPECT_DOUBLE_EQ(ParseQuantity("10g", Dimension::kMass, "--load"), 0.01);
  EXPECT_DOUBLE_EQ(ParseQuantity("0.01kg", Dimension::kMass, "--load"), 0.01);
  EXPECT_DOUBLE_EQ(ParseQuantity("69kPa", Dimension::kPressure, "--youngs"), 69e3);
  EXPECT_DOUBLE_EQ(ParseQuantity("1.5MPa", Dimension::kPressure, "--youngs"), 1.5e6);
  EXPECT_DOUBLE_EQ(ParseQuantity("3s", Dimension::kTime, "--duration"), 3.0);
  EXPECT_DOUBLE_EQ(ParseQuantity("2ms", Dimension::kTime, "--dt"), 0.002);
  EXPECT_DOUBLE_EQ(ParseQuantity("1.07g/cm3", Dimension::kDensity, "--density"), 1070.0);
  EXPECT_DOUBLE_EQ(ParseQuantity("10 g", Dimension::kMass, "--load"), 0.01);
}

TEST(UnitsTest, PlainNumbersAreSi) {
  EXPECT_DOUBLE_EQ(ParseQuantity("1070", Dimension::kDensity, "--density"), 1070.0);
  EXPECT_DOUBLE_EQ(ParseQuantity("0.005", Dimension::kTime, "--dt"), 0.005);
  EXPECT_DOUBLE_EQ(ParseQuantity("-2", Dimension::kMass, "--load"), -2.0);
}

TEST(UnitsTest, UnknownUnitNamesFlagUnitAndChoices) {
  const std::string message = InputErrorOf([] { ParseQuantity("10kN", Dimension::kMass, "--load"); });
  EXPECT_NE(message.find("--load"), std::string::npos) << message;
  EXPECT_NE(message.find("unknown unit 'kN'"), std::string::npos) << message;
  EXPECT_NE(message.find("kg, g, mg"), std::string::npos) << message;
  // A unit of the wrong dimension is unknown too.
  EXPECT_NE(InputErrorOf([] { ParseQuantity("5ms", Dimension::kLength, "--x"); }).find("'ms'"),
            std::string::npos);
}

TEST(UnitsTest, RejectsNonNumbersAndNonFinite) {
  EXPECT_NE(InputErrorOf([] { ParseQuantity("abc", Dimension::kMass, "--load"); })
                .find("'abc' is not a number"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([] { ParseQuantity("inf", Dimension::kMass, "--load"); }).find("not finite"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([] { ParseQuantity("", Dimension::kMass, "--load"); }).find("not a number"),
            std::string::npos);
}

TEST(UnitsTest, ParsesSpecimenWithSharedOrOwnUnits) {
  const SpecimenSize paper = ParseSpecimen("0.5x5x20cm", "--specimen");
  EXPECT_DOUBLE_EQ(paper.thickness_m, 0.005);
  EXPECT_DOUBLE_EQ(paper.width_m, 0.05);
  EXPECT_DOUBLE_EQ(paper.length_m, 0.20);
  const SpecimenSize mixed = ParseSpecimen("5mmx10cmx0.3m", "--specimen");
  EXPECT_DOUBLE_EQ(mixed.thickness_m, 0.005);
  EXPECT_DOUBLE_EQ(mixed.width_m, 0.10);
  EXPECT_DOUBLE_EQ(mixed.length_m, 0.30);
  EXPECT_EQ(SpecimenLabel(paper), "0.5x5x20cm");
}

TEST(UnitsTest, RejectsBadSpecimens) {
  EXPECT_NE(InputErrorOf([] { ParseSpecimen("0.5x5cm", "--specimen"); }).find("thickness x width"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([] { ParseSpecimen("0x5x20cm", "--specimen"); }).find("must be positive"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([] { ParseSpecimen("-1x5x20cm", "--specimen"); }).find("must be positive"),
            std::string::npos);
  EXPECT_NE(InputErrorOf([] { ParseSpecimen("1x5x20in", "--specimen"); }).find("unknown unit 'in'"),
            std::string::npos);
}

}  // namespace
}  // namespace softlab
