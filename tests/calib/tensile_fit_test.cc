// Tensile fits against known answers: synthetic curves of known parameters,
// Treloar's data against an independent least-squares solution, and the
// Soft Robotics Materials Database's Ecoflex 00-30.

#include "softlab/calib/tensile_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include "common/shared_data.h"
#include "softlab/calib/material_file.h"
#include "softlab/calib/test_data.h"
#include "softlab/core/error.h"
#include "softlab/core/json.h"

namespace softlab {
namespace {

constexpr double kRecoveryTolerance = 0.02;   // E from 1%-noise synthetic data
constexpr double kReferenceTolerance = 0.005; // against an independent least-squares fit

// Synthetic Neo-Hookean curve to 100% strain, C10 = 8 kPa, 1% relative noise.
void Synthetic(unsigned seed, std::vector<double>* stretch, std::vector<double>* stress) {
  std::mt19937 random(seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  stretch->clear();
  stress->clear();
  for (int i = 1; i <= 60; ++i) {
    const double lambda = 1.0 + i / 60.0;
    stretch->push_back(lambda);
    stress->push_back(ModelNominalStress(HyperelasticModel::kNeoHookean, {8000.0}, lambda) * (1.0 + noise(random)));
  }
}

TEST(TensileFitTest, RecoversKnownModulusAndItsUncertaintyCoversIt) {
  int covered = 0;
  const int repeats = 20;
  for (int r = 0; r < repeats; ++r) {
    std::vector<double> stretch, stress;
    Synthetic(r, &stretch, &stress);
    const FitSummary fit = FitTensile(stretch, stress, {});
    EXPECT_TRUE(fit.converged) << fit.termination;
    EXPECT_NEAR(fit.youngs_modulus_pa / 48000.0, 1.0, kRecoveryTolerance);
    covered += std::abs(fit.youngs_modulus_pa - 48000.0) <= fit.youngs_modulus_sigma_pa;
    EXPECT_GT(fit.r2, 0.99);
  }
  // A 1-sigma band covers the truth about 68% of the time: demand a majority.
  EXPECT_GE(covered, repeats / 2) << covered << " of " << repeats;
}

TEST(TensileFitTest, EveryModelFitsItsOwnExactCurve) {
  struct Case {
    HyperelasticModel model;
    std::vector<double> truth;
  };
  for (const Case& c : {Case{HyperelasticModel::kNeoHookean, {8000}}, Case{HyperelasticModel::kMooneyRivlin, {6000, 2000}},
                        Case{HyperelasticModel::kYeoh, {8000, -300, 40}}, Case{HyperelasticModel::kOgden, {20000, 2.5}},
                        Case{HyperelasticModel::kLinear, {50000}}}) {
    std::vector<double> stretch, stress;
    for (int i = 1; i <= 40; ++i) {
      stretch.push_back(1.0 + 0.05 * i);
      stress.push_back(ModelNominalStress(c.model, c.truth, stretch.back()));
    }
    TensileFitOptions options;
    options.model = c.model;
    options.max_strain = 2.0;
    const FitSummary fit = FitTensile(stretch, stress, options);
    for (size_t k = 0; k < c.truth.size(); ++k) {
      EXPECT_NEAR(fit.values[k] / c.truth[k], 1.0, 1e-6) << HyperelasticModelName(c.model) << " " << fit.names[k];
    }
  }
}

TEST(TensileFitTest, TrueMeasureFitsTrueStress) {
  std::vector<double> stretch, stress;
  for (int i = 1; i <= 30; ++i) {
    stretch.push_back(1.0 + 0.03 * i);
    stress.push_back(ModelNominalStress(HyperelasticModel::kNeoHookean, {8000}, stretch.back()));
  }
  TensileFitOptions options;
  options.measure = StrainMeasure::kTrue;
  EXPECT_NEAR(FitTensile(stretch, stress, options).values[0], 8000.0, 1e-3);
}

TEST(TensileFitTest, RefusesTooFewPointsAndZeroLoad) {
  try {
    FitTensile({1.1, 1.2}, {1, 2}, {HyperelasticModel::kMooneyRivlin});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "fit: 2 points within strain 1.000000, fewer than needed for 2 parameters plus one");
  }
  EXPECT_THROW(FitTensile({1.1, 1.2, 1.3}, {0, 0, 0}, {}), InputError);
}

// Treloar (1944), engineering strain <= 2 (stretch <= 3, 8 points), absolute
// residuals. Reference: the models are linear in their parameters, so the least
// squares solution solves the normal equations exactly; computed once with
// plain double-precision Python (no solver library): NH C10 = 156070.6583 Pa;
// MR C10 = 104337.5718 Pa, C01 = 103854.8245 Pa.
TEST(TensileFitTest, TreloarAgreesWithIndependentLeastSquares) {
  const std::string folder = testing::SharedDataDir("materials");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/materials is absent: Treloar test skipped";
  TestReadOptions read;
  read.columns = {"stretch", "stress_MPa"};
  const MaterialTest test = ReadMaterialTest(folder + "/treloar_1944_uniaxial.txt", read);
  TensileFitOptions options;
  options.max_strain = 2.0;
  const FitSummary nh = FitTensile(StretchOf(test), NominalStressOf(test), options);
  EXPECT_EQ(nh.points, 8);
  EXPECT_NEAR(nh.values[0] / 156070.6583370539, 1.0, kReferenceTolerance);
  options.model = HyperelasticModel::kMooneyRivlin;
  const FitSummary mr = FitTensile(StretchOf(test), NominalStressOf(test), options);
  EXPECT_NEAR(mr.values[0] / 104337.57178208769, 1.0, kReferenceTolerance);
  EXPECT_NEAR(mr.values[1] / 103854.8245142751, 1.0, kReferenceTolerance);
}

TEST(TensileFitTest, EcoflexNeoHookeanModulusIsInItsKnownRange) {
  const std::string folder = testing::SharedDataDir("materials");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/materials is absent: Ecoflex test skipped";
  const MaterialTest test = ReadMaterialTest(folder + "/srmd_ecoflex_00-30.csv");
  const FitSummary fit = FitTensile(StretchOf(test), NominalStressOf(test), {});
  EXPECT_GT(fit.youngs_modulus_pa, 40e3);
  EXPECT_LT(fit.youngs_modulus_pa, 60e3);
  EXPECT_GT(fit.youngs_modulus_sigma_pa, 0.0);
  // The Dragon Skin file reads too, and is stiffer.
  const MaterialTest dragon = ReadMaterialTest(folder + "/srmd_dragon_skin_10_medium.csv");
  EXPECT_GT(FitTensile(StretchOf(dragon), NominalStressOf(dragon), {}).youngs_modulus_pa, fit.youngs_modulus_pa);
}

TEST(MaterialFileTest, WritesAndReadsBack) {
  Material m;
  m.name = "test";
  m.youngs_modulus_pa = 48000;
  m.youngs_modulus_sigma_pa = 300;
  m.model = "neo-hookean";
  m.parameter_names = {"C10_pa"};
  m.parameters = {8000};
  m.parameter_sigmas = {50};
  m.correlation = {{1.0}};
  m.sources = {{"data.csv", "abc"}};
  const std::string path = "/tmp/softlab_material_test.json";
  std::ofstream(path) << MaterialJson(m);
  const Material back = ReadMaterialFile(path);
  EXPECT_DOUBLE_EQ(back.youngs_modulus_pa, 48000);
  EXPECT_DOUBLE_EQ(back.density_kg_m3, 1070);
  EXPECT_DOUBLE_EQ(back.youngs_modulus_sigma_pa, m.youngs_modulus_sigma_pa);
  EXPECT_TRUE(std::isnan(back.damping_s));
  EXPECT_TRUE(std::isnan(back.damping_sigma_s));
  EXPECT_FALSE(back.has_pbd);
  std::ofstream(path) << "{\"format\": \"softlab.material/1\", \"density_kg_m3\": 1000, \"poisson_ratio\": 0.45}";
  try {
    ReadMaterialFile(path);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), path + ": /: 'youngs_modulus_pa' must be a positive number");
  }
  std::remove(path.c_str());
}

// The systematic parts: 0 for a fit without a simulator (the default), a
// number and a total for an estimate, null (unknown) for a skipped one;
// negative ones are refused.
TEST(MaterialFileTest, SystematicPartsAndTotalsReadBack) {
  Material m;
  m.youngs_modulus_pa = 48000;
  m.youngs_modulus_sigma_pa = 30;
  m.damping_s = 0.02;
  m.damping_sigma_s = 1e-4;
  const Json plain = Json::parse(MaterialJson(m));
  EXPECT_DOUBLE_EQ(plain["youngs_modulus_systematic_pa"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(plain["youngs_modulus_total_sigma_pa"].get<double>(), 30.0);
  EXPECT_TRUE(plain["discretisation"].is_null());
  m.youngs_modulus_systematic_pa = 40;
  m.damping_systematic_s = NAN;
  const Json both = Json::parse(MaterialJson(m));
  EXPECT_DOUBLE_EQ(both["youngs_modulus_total_sigma_pa"].get<double>(), 50.0);
  EXPECT_TRUE(both["damping_systematic"].is_null());
  EXPECT_TRUE(both["damping_total_sigma"].is_null());
  const Material back = ParseMaterialJson(both.dump(), "m.json");
  EXPECT_DOUBLE_EQ(back.youngs_modulus_systematic_pa, 40.0);
  EXPECT_DOUBLE_EQ(back.youngs_modulus_sigma_pa, 30.0) << "the statistical sigma is kept as it is";
  EXPECT_DOUBLE_EQ(back.youngs_modulus_total_sigma_pa(), 50.0);
  EXPECT_TRUE(std::isnan(back.damping_systematic_s));
  Json negative = both;
  negative["youngs_modulus_systematic_pa"] = -1.0;
  try {
    ParseMaterialJson(negative.dump(), "m.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "m.json: /youngs_modulus_systematic_pa: must not be negative");
  }
}

TEST(MaterialFileTest, PbdBlocksOutOfRangeAreRejectedByField) {
  Material m;
  m.youngs_modulus_pa = 1e5;
  m.density_kg_m3 = 1000;
  m.poisson_ratio = 0.45;
  m.has_pbd = true;
  m.pbd_stiffness = 0.3;
  m.pbd_damping_coefficient = 0.1;
  m.pbd_iterations = 16;
  m.pbd_dt_s = 0.005;
  m.pbd_resolution = 4;
  const Json good = Json::parse(MaterialJson(m));
  const Material back = ParseMaterialJson(good.dump(), "m.json");
  EXPECT_EQ(back.pbd_iterations, 16);
  EXPECT_DOUBLE_EQ(back.pbd_stiffness, 0.3);
  auto error_of = [&](const char* key, Json value) {
    Json damaged = good;
    damaged["simulators"]["pbd"][key] = value;
    try {
      ParseMaterialJson(damaged.dump(), "m.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error_of("stiffness", 1.5), "m.json: /simulators/pbd/stiffness: must be in (0, 1]");
  EXPECT_EQ(error_of("iterations", 0), "m.json: /simulators/pbd/iterations: must be at least 1");
  EXPECT_EQ(error_of("iterations", 1e300), "m.json: /simulators/pbd/iterations: must be a whole number, not 1e+300");
  EXPECT_EQ(error_of("dt_s", "5 ms"), "m.json: /simulators/pbd/dt_s: must be a number, not \"5 ms\"");
  EXPECT_EQ(error_of("resolution", nullptr), "m.json: /simulators/pbd: missing field 'resolution'");
}

}  // namespace
}  // namespace softlab
