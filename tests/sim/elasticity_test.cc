#include "softlab/sim/elasticity.h"

#include <gtest/gtest.h>

#include <cmath>

namespace softlab {
namespace {

constexpr double kSmallStrain = 1e-6;

TEST(ElasticityTest, LameParametersOfSilicone) {
  const LameParameters p = LameFromYoungs(69e3, 0.45);
  EXPECT_NEAR(p.mu_pa, 69e3 / 2.9, 1e-9);
  EXPECT_NEAR(p.lambda_pa, 69e3 * 0.45 / (1.45 * 0.1), 1e-6);
}

// The conversion to Bullet's Stable Neo-Hookean parameters must give back the
// requested Young's modulus at small strain, for any Poisson ratio.
TEST(ElasticityTest, BulletNeoHookeanHasRequestedSmallStrainModulus) {
  for (double nu : {0.0, 0.3, 0.45, 0.49}) {
    for (double e : {30e3, 69e3, 1e6}) {
      const double stress = StableNeoHookeanUniaxialStress(e, nu, 1.0 + kSmallStrain);
      EXPECT_NEAR(stress / kSmallStrain / e, 1.0, 1e-4) << "E " << e << " nu " << nu;
    }
  }
}

// Without the conversion (passing the plain Lame parameters) the modulus is off:
// this is what the conversion is for.
TEST(ElasticityTest, BulletParametersDifferFromPlainLame) {
  const LameParameters plain = LameFromYoungs(69e3, 0.45);
  const LameParameters bullet = BulletNeoHookeanParameters(69e3, 0.45);
  EXPECT_NEAR(bullet.mu_pa / plain.mu_pa, 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(bullet.lambda_pa - plain.lambda_pa, 5.0 / 6.0 * plain.mu_pa, 1e-9);
}

TEST(ElasticityTest, LinearHangingElongationOfPaperSheet) {
  HangingSheet sheet;  // 0.5 x 5 x 20 cm, 10 g, 1070 kg/m^3, 69 kPa
  const double load = 0.01 * 9.80665 * 0.2 / (69e3 * 0.005 * 0.05);
  const double self = 1070 * 9.80665 * 0.2 * 0.2 / (2 * 69e3);
  EXPECT_NEAR(LinearHangingElongation(sheet), load + self, 1e-15);
}

// The finite-strain bar tends to the linear one as the strain goes to zero,
// and is softer (longer) at finite strain: the tangent modulus falls with stretch.
TEST(ElasticityTest, HyperelasticBarTendsToLinearBar) {
  HangingSheet sheet;
  sheet.youngs_modulus_pa = 1e9;
  EXPECT_NEAR(HyperelasticHangingElongation(sheet) / LinearHangingElongation(sheet), 1.0, 1e-5);
  sheet.youngs_modulus_pa = 69e3;
  const double ratio = HyperelasticHangingElongation(sheet) / LinearHangingElongation(sheet);
  EXPECT_GT(ratio, 1.0);
  EXPECT_LT(ratio, 1.05);
}

}  // namespace
}  // namespace softlab
