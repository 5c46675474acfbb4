#include "softlab/sim/elasticity.h"

#include <algorithm>
#include <cmath>

#include "softlab/core/error.h"

namespace softlab {

LameParameters LameFromYoungs(double youngs_modulus_pa, double poisson_ratio) {
  if (!(youngs_modulus_pa > 0) || !(poisson_ratio > -1.0 && poisson_ratio < 0.5)) {
    throw InputError("elasticity: need E > 0 and -1 < nu < 0.5 (got E = " +
                     std::to_string(youngs_modulus_pa) + " Pa, nu = " +
                     std::to_string(poisson_ratio) + ")");
  }
  const double e = youngs_modulus_pa, nu = poisson_ratio;
  return {e / (2.0 * (1.0 + nu)), e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu))};
}

LameParameters BulletNeoHookeanParameters(double youngs_modulus_pa, double poisson_ratio) {
  const LameParameters target = LameFromYoungs(youngs_modulus_pa, poisson_ratio);
  return {target.mu_pa * 4.0 / 3.0, target.lambda_pa + target.mu_pa * 5.0 / 6.0};
}

namespace {

// First Piola stress components of Bullet's energy for F = diag(a, b, b):
// axial P11 and lateral P22.
void StableNeoHookeanDiagonalStress(const LameParameters& p, double a, double b, double* axial,
                                    double* lateral) {
  const double trace_c = a * a + 2.0 * b * b;
  const double j = a * b * b;
  const double c1 = p.mu_pa * (1.0 - 1.0 / (trace_c + 1.0));
  const double c2 = p.lambda_pa * (j - 1.0) - 0.75 * p.mu_pa;
  // cof F = J F^-T = diag(b^2, a b, a b).
  *axial = c1 * a + c2 * b * b;
  *lateral = c1 * b + c2 * a * b;
}

}  // namespace

double StableNeoHookeanUniaxialStress(double youngs_modulus_pa, double poisson_ratio,
                                      double stretch) {
  const LameParameters p = BulletNeoHookeanParameters(youngs_modulus_pa, poisson_ratio);
  // Lateral stretch b solves P22(a, b) = 0; P22 increases with b, so bisect.
  double low = 0.1, high = 3.0;
  double axial = 0.0, lateral = 0.0;
  for (int iteration = 0; iteration < 200 && high - low > 1e-15; ++iteration) {
    const double mid = 0.5 * (low + high);
    StableNeoHookeanDiagonalStress(p, stretch, mid, &axial, &lateral);
    (lateral > 0 ? high : low) = mid;
  }
  StableNeoHookeanDiagonalStress(p, stretch, 0.5 * (low + high), &axial, &lateral);
  return axial;
}

double LinearHangingElongation(const HangingSheet& s) {
  const double area = s.thickness_m * s.width_m;
  return s.load_kg * s.gravity_m_s2 * s.length_m / (s.youngs_modulus_pa * area) +
         s.density_kg_m3 * s.gravity_m_s2 * s.length_m * s.length_m /
             (2.0 * s.youngs_modulus_pa);
}

double HyperelasticHangingElongation(const HangingSheet& s) {
  const double area = s.thickness_m * s.width_m;
  // Stretch that carries nominal stress `stress`: Newton from the linear guess,
  // with the secant slope bounded below to stay safe near the tangent's minimum.
  auto stretch_for = [&](double stress) {
    double stretch = 1.0 + stress / s.youngs_modulus_pa;
    for (int iteration = 0; iteration < 50; ++iteration) {
      const double h = 1e-7;
      const double value =
          StableNeoHookeanUniaxialStress(s.youngs_modulus_pa, s.poisson_ratio, stretch) - stress;
      const double slope =
          (StableNeoHookeanUniaxialStress(s.youngs_modulus_pa, s.poisson_ratio, stretch + h) -
           StableNeoHookeanUniaxialStress(s.youngs_modulus_pa, s.poisson_ratio, stretch - h)) /
          (2 * h);
      const double step = value / std::max(slope, 1e-3 * s.youngs_modulus_pa);
      stretch -= step;
      if (std::abs(step) < 1e-14) break;
    }
    return stretch;
  };
  // Composite Simpson over the reference length (the integrand is smooth).
  const int intervals = 64;
  double sum = 0.0;
  for (int i = 0; i <= intervals; ++i) {
    const double height = s.length_m * i / intervals;  // above the bottom edge
    const double stress = (s.load_kg + s.density_kg_m3 * area * height) * s.gravity_m_s2 / area;
    const double weight = (i == 0 || i == intervals) ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
    sum += weight * (stretch_for(stress) - 1.0);
  }
  return sum * s.length_m / (3.0 * intervals);
}

}  // namespace softlab
