#include <gtest/gtest.h>

#include "softlab/core/error.h"
#include "softlab/sim/stretch.h"

namespace softlab {
namespace {

std::string Why(const StretchOptions& o) {
  std::string error;
  EXPECT_FALSE(o.IsValid(&error));
  return error;
}

TEST(StretchOptionsTest, DefaultsAreValid) {
  std::string error;
  EXPECT_TRUE(StretchOptions().IsValid(&error)) << error;
}

TEST(StretchOptionsTest, BadInputsNameTheValue) {
  StretchOptions o;
  o.specimen.width_m = -0.05;
  EXPECT_NE(Why(o).find("specimen sizes must be positive"), std::string::npos);
  o = StretchOptions();
  o.specimen.thickness_m = 0;
  EXPECT_NE(Why(o).find("specimen sizes must be positive"), std::string::npos);
  o = StretchOptions();
  o.poisson_ratio = 0.5;
  EXPECT_NE(Why(o).find("Poisson ratio must be in (-1, 0.5) (got 0.5)"), std::string::npos);
  o = StretchOptions();
  o.load_kg = -0.01;
  EXPECT_NE(Why(o).find("load must be zero or positive (got -0.01 kg)"), std::string::npos);
  o = StretchOptions();
  o.density_kg_m3 = 0;
  EXPECT_NE(Why(o).find("density must be positive"), std::string::npos);
  o = StretchOptions();
  o.youngs_modulus_pa = 0;
  EXPECT_NE(Why(o).find("Young's modulus must be positive"), std::string::npos);
  o = StretchOptions();
  o.dt_s = 0;
  EXPECT_NE(Why(o).find("time step must be positive"), std::string::npos);
  o = StretchOptions();
  o.model = StretchModel::kPbd;
  o.pbd_stiffness = 1.5;
  EXPECT_NE(Why(o).find("stiffness must be in (0, 1] (got 1.5)"), std::string::npos);
}

TEST(StretchOptionsTest, RunStretchRefusesInvalidOptions) {
  StretchOptions o;
  o.poisson_ratio = 0.7;
  try {
    RunStretch(o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "stretch: Poisson ratio must be in (-1, 0.5) (got 0.7)");
  }
}

TEST(StretchOptionsTest, SheetModelCarriesSelfWeightAndLoad) {
  StretchOptions o;
  const SheetModel sheet = BuildSheetModel(o);
  double total = 0.0;
  for (double m : sheet.node_mass_kg) total += m;
  const double sheet_mass = 1070.0 * 0.005 * 0.05 * 0.2;  // about 53 g
  EXPECT_NEAR(total, sheet_mass + 0.01, 1e-12);
  EXPECT_EQ(sheet.clamped.size(), sheet.bottom.size());
}

}  // namespace
}  // namespace softlab
