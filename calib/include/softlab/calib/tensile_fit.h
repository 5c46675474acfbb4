#pragma once
// Incompressible hyperelastic fits to uniaxial tensile curves with Ceres
// (automatic derivatives): Neo-Hookean, Mooney-Rivlin, Yeoh (3 terms), Ogden
// (1 term) and linear. Nominal stress at stretch lambda (I1 = lambda^2 + 2/lambda):
//   Neo-Hookean     P = 2 (lambda - lambda^-2) C10                       E = 6 C10
//   Mooney-Rivlin   P = 2 (lambda - lambda^-2) (C10 + C01 / lambda)      E = 6 (C10 + C01)
//   Yeoh            P = 2 (lambda - lambda^-2) (C10 + 2 C20 (I1 - 3) + 3 C30 (I1 - 3)^2)   E = 6 C10
//   Ogden           P = mu1 (lambda^(a1 - 1) - lambda^(-a1/2 - 1))       E = 3/2 mu1 a1
//   linear          P = E (lambda - 1)
// True stress is P lambda, true strain ln(lambda). Uncertainties are 1-sigma
// from ceres::Covariance scaled by the residual variance.

#include <string>
#include <vector>

namespace softlab {

enum class HyperelasticModel { kNeoHookean, kMooneyRivlin, kYeoh, kOgden, kLinear };
enum class StrainMeasure { kEngineering, kTrue };

/// "neo-hookean", "mooney-rivlin", "yeoh", "ogden", "linear"; InputError otherwise.
HyperelasticModel ParseHyperelasticModel(const std::string& name);
const char* HyperelasticModelName(HyperelasticModel model);
/// "engineering" or "true".
StrainMeasure ParseStrainMeasure(const std::string& name);
const char* StrainMeasureName(StrainMeasure measure);

/// Parameter names of a model, in order ("C10_pa", ...).
std::vector<std::string> ModelParameterNames(HyperelasticModel model);

/// Nominal stress (Pa) of the model with `parameters` at `stretch`.
double ModelNominalStress(HyperelasticModel model, const std::vector<double>& parameters, double stretch);

struct TensileFitOptions {
  HyperelasticModel model{HyperelasticModel::kNeoHookean};
  StrainMeasure measure{StrainMeasure::kEngineering};  // stress and strain the residuals use
  double max_strain{1.0};            // points up to this strain (in `measure`) are fitted
  bool relative_residuals{false};    // residual / measured stress instead of absolute Pa
};

/// The result of a fit: Ceres' Options/Summary pair, reduced to what a user reads.
struct FitSummary {
  std::vector<std::string> names;          // parameter names
  std::vector<double> values;              // fitted parameters (SI)
  std::vector<double> sigmas;              // 1-sigma uncertainties
  std::vector<std::vector<double>> correlation;  // parameter correlation matrix
  double youngs_modulus_pa{0.0};           // small-strain E of the fitted model
  double youngs_modulus_sigma_pa{0.0};
  double rmse{0.0};                        // of the residuals (Pa, or relative)
  double r2{0.0};                          // coefficient of determination of the stress
  int points{0};                           // data points fitted
  std::string termination;                 // Ceres' termination type and message
  bool converged{false};
  /// One paragraph: parameters with sigmas, E (when the fit gives one), RMSE, R^2, termination.
  std::string BriefReport() const;
};

/// Fits the model to (stretch, nominal stress) pairs. Throws InputError when
/// fewer points than parameters lie within max_strain, or the stress is all zero.
FitSummary FitTensile(const std::vector<double>& stretch, const std::vector<double>& nominal_stress_pa,
                      const TensileFitOptions& options);

}  // namespace softlab
