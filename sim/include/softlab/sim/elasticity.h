#pragma once
// Small-strain elasticity and the closed-form references the stretch test is
// checked against: the linear-elastic hanging sheet (load plus self-weight) and
// the same bar with the finite-strain Stable Neo-Hookean law Bullet uses.
//
// Bullet's btDeformableNeoHookeanForce implements the Stable Neo-Hookean energy
// (Smith, de Goes, Kim 2018). Linearising its first Piola stress
//   P = mu (1 - 1/(I_C + 1)) F + (lambda (J - 1) - 3/4 mu) cof F
// about F = I gives shear modulus 3/4 mu and Lame modulus lambda - 5/8 mu. To
// obtain a material whose small-strain moduli are (mu0, lambda0), Bullet must be
// given mu = 4/3 mu0 and lambda = lambda0 + 5/6 mu0.

namespace softlab {

struct LameParameters {
  double mu_pa{0.0};      // shear modulus (Pa)
  double lambda_pa{0.0};  // first Lame parameter (Pa)
};

/// Lame parameters of an isotropic material. Requires E > 0 and -1 < nu < 0.5.
LameParameters LameFromYoungs(double youngs_modulus_pa, double poisson_ratio);

/// The (mu, lambda) to pass to Bullet's Stable Neo-Hookean force so that its
/// small-strain Young's modulus and Poisson ratio are the given ones.
LameParameters BulletNeoHookeanParameters(double youngs_modulus_pa, double poisson_ratio);

/// Nominal (first Piola) stress (Pa) of Bullet's Stable Neo-Hookean material,
/// configured with BulletNeoHookeanParameters(E, nu), in uniaxial stress at the
/// given stretch (lateral faces traction-free). Tends to E (stretch - 1).
double StableNeoHookeanUniaxialStress(double youngs_modulus_pa, double poisson_ratio,
                                      double stretch);

/// Inputs of a sheet hanging from its top edge with a weight on its bottom edge.
struct HangingSheet {
  double thickness_m{0.005};
  double width_m{0.05};
  double length_m{0.20};
  double load_kg{0.01};            // hanging mass on the bottom edge
  double density_kg_m3{1070.0};    // sheet density (self-weight)
  double youngs_modulus_pa{69e3};
  double poisson_ratio{0.45};
  double gravity_m_s2{9.80665};
};

/// Linear-elastic static elongation (m) of a uniaxial bar:
///   m g L / (E A) + rho g L^2 / (2 E),  A = thickness * width.
double LinearHangingElongation(const HangingSheet& sheet);

/// Static elongation (m) of the same bar with the Stable Neo-Hookean law in
/// uniaxial stress: the nominal stress at height s above the bottom is
/// (m + rho A s) g / A; each slice stretches by the inverse of
/// StableNeoHookeanUniaxialStress; the stretches are integrated over L.
/// Equals LinearHangingElongation to first order in the strain.
double HyperelasticHangingElongation(const HangingSheet& sheet);

}  // namespace softlab
