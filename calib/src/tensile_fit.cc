#include "softlab/calib/tensile_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "fit_statistics.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

// Nominal stress of each model, templated for Ceres' jets.
template <typename T>
T NominalStress(HyperelasticModel model, const T* p, double stretch_value) {
  const T stretch(stretch_value);
  const T base = T(2.0) * (stretch - T(1.0) / (stretch * stretch));
  switch (model) {
    case HyperelasticModel::kNeoHookean: return base * p[0];
    case HyperelasticModel::kMooneyRivlin: return base * (p[0] + p[1] / stretch);
    case HyperelasticModel::kYeoh: {
      const T i1 = stretch * stretch + T(2.0) / stretch - T(3.0);
      return base * (p[0] + T(2.0) * p[1] * i1 + T(3.0) * p[2] * i1 * i1);
    }
    case HyperelasticModel::kOgden:
      return p[0] * (pow(stretch, p[1] - T(1.0)) - pow(stretch, -p[1] / T(2.0) - T(1.0)));
    case HyperelasticModel::kLinear: return p[0] * (stretch - T(1.0));
  }
  return T(0.0);
}

struct StressResidual {
  HyperelasticModel model;
  double stretch;
  double measured;  // nominal, or true stress for the true measure
  bool true_measure;
  double scale;     // 1, or 1 / |measured| for relative residuals

  template <typename T>
  bool operator()(const T* const p, T* residual) const {
    T stress = NominalStress(model, p, stretch);
    if (true_measure) stress *= T(stretch);
    residual[0] = (stress - T(measured)) * T(scale);
    return true;
  }
};

int ParameterCount(HyperelasticModel model) { return static_cast<int>(ModelParameterNames(model).size()); }

template <int N>
ceres::CostFunction* MakeCost(const StressResidual& residual) {
  return new ceres::AutoDiffCostFunction<StressResidual, 1, N>(new StressResidual(residual));
}

}  // namespace

HyperelasticModel ParseHyperelasticModel(const std::string& name) {
  if (name == "neo-hookean") return HyperelasticModel::kNeoHookean;
  if (name == "mooney-rivlin") return HyperelasticModel::kMooneyRivlin;
  if (name == "yeoh") return HyperelasticModel::kYeoh;
  if (name == "ogden") return HyperelasticModel::kOgden;
  if (name == "linear") return HyperelasticModel::kLinear;
  throw InputError("unknown model '" + name + "' (expected neo-hookean, mooney-rivlin, yeoh, ogden or linear)");
}

const char* HyperelasticModelName(HyperelasticModel model) {
  switch (model) {
    case HyperelasticModel::kNeoHookean: return "neo-hookean";
    case HyperelasticModel::kMooneyRivlin: return "mooney-rivlin";
    case HyperelasticModel::kYeoh: return "yeoh";
    case HyperelasticModel::kOgden: return "ogden";
    case HyperelasticModel::kLinear: return "linear";
  }
  return "";
}

StrainMeasure ParseStrainMeasure(const std::string& name) {
  if (name == "engineering") return StrainMeasure::kEngineering;
  if (name == "true") return StrainMeasure::kTrue;
  throw InputError("unknown measure '" + name + "' (expected engineering or true)");
}

const char* StrainMeasureName(StrainMeasure measure) {
  return measure == StrainMeasure::kEngineering ? "engineering" : "true";
}

std::vector<std::string> ModelParameterNames(HyperelasticModel model) {
  switch (model) {
    case HyperelasticModel::kNeoHookean: return {"C10_pa"};
    case HyperelasticModel::kMooneyRivlin: return {"C10_pa", "C01_pa"};
    case HyperelasticModel::kYeoh: return {"C10_pa", "C20_pa", "C30_pa"};
    case HyperelasticModel::kOgden: return {"mu1_pa", "alpha1"};
    case HyperelasticModel::kLinear: return {"youngs_modulus_pa"};
  }
  return {};
}

double ModelNominalStress(HyperelasticModel model, const std::vector<double>& parameters, double stretch) {
  return NominalStress<double>(model, parameters.data(), stretch);
}

std::string FitSummary::BriefReport() const {
  std::ostringstream out;
  out.precision(5);
  for (size_t i = 0; i < names.size(); ++i) out << names[i] << " = " << values[i] << " +/- " << sigmas[i] << "\n";
  if (youngs_modulus_pa > 0) {
    out << "Young's modulus (small strain) = " << youngs_modulus_pa << " +/- " << youngs_modulus_sigma_pa << " Pa\n";
  }
  out << "RMSE " << rmse << ", R^2 " << r2 << ", " << points << " points; " << termination << "\n";
  return out.str();
}

FitSummary FitTensile(const std::vector<double>& stretch, const std::vector<double>& nominal_stress_pa,
                      const TensileFitOptions& options) {
  const int n_params = ParameterCount(options.model);
  const bool true_measure = options.measure == StrainMeasure::kTrue;

  // Points within the strain limit, in the chosen measure.
  std::vector<double> x, y;
  for (size_t i = 0; i < stretch.size() && i < nominal_stress_pa.size(); ++i) {
    const double strain = true_measure ? std::log(stretch[i]) : stretch[i] - 1.0;
    if (!(stretch[i] > 0) || strain > options.max_strain) continue;
    x.push_back(stretch[i]);
    y.push_back(true_measure ? nominal_stress_pa[i] * stretch[i] : nominal_stress_pa[i]);
  }
  if (static_cast<int>(x.size()) <= n_params) {
    throw InputError("fit: " + std::to_string(x.size()) + " points within strain " + std::to_string(options.max_strain) +
                     ", fewer than needed for " + std::to_string(n_params) + " parameters plus one");
  }
  if (std::all_of(y.begin(), y.end(), [](double v) { return v == 0.0; })) {
    throw InputError("fit: every stress value is zero");
  }

  // Start from the secant modulus: P ~ E (lambda - 1) by least squares.
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double strain = x[i] - 1.0;
    sxy += strain * (true_measure ? y[i] / x[i] : y[i]);
    sxx += strain * strain;
  }
  const double e0 = sxx > 0 && sxy > 0 ? sxy / sxx : 1e5;
  std::vector<double> p;
  switch (options.model) {
    case HyperelasticModel::kNeoHookean: p = {e0 / 6}; break;
    case HyperelasticModel::kMooneyRivlin: p = {e0 / 12, e0 / 12}; break;
    case HyperelasticModel::kYeoh: p = {e0 / 6, 0.0, 0.0}; break;
    case HyperelasticModel::kOgden: p = {e0 / 3, 2.0}; break;
    case HyperelasticModel::kLinear: p = {e0}; break;
  }

  ceres::Problem problem;
  for (size_t i = 0; i < x.size(); ++i) {
    const double scale = options.relative_residuals ? 1.0 / std::max(std::abs(y[i]), 1e-12) : 1.0;
    const StressResidual residual{options.model, x[i], y[i], true_measure, scale};
    ceres::CostFunction* cost = nullptr;
    switch (n_params) {
      case 1: cost = MakeCost<1>(residual); break;
      case 2: cost = MakeCost<2>(residual); break;
      default: cost = MakeCost<3>(residual); break;
    }
    problem.AddResidualBlock(cost, nullptr, p.data());
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
  solver_options.max_num_iterations = 500;
  solver_options.function_tolerance = 1e-15;
  solver_options.gradient_tolerance = 1e-15;
  solver_options.parameter_tolerance = 1e-14;
  solver_options.num_threads = 1;  // deterministic
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);

  FitSummary fit;
  fit.names = ModelParameterNames(options.model);
  fit.values = p;
  fit.points = static_cast<int>(x.size());
  fit.converged = summary.termination_type == ceres::CONVERGENCE;
  fit.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " + summary.message;

  // Goodness of fit on the stress itself.
  double ss_res = 0, ss_tot = 0, mean = 0, rr = 0;
  for (double v : y) mean += v / y.size();
  for (size_t i = 0; i < x.size(); ++i) {
    double model = ModelNominalStress(options.model, p, x[i]);
    if (true_measure) model *= x[i];
    ss_res += (model - y[i]) * (model - y[i]);
    ss_tot += (y[i] - mean) * (y[i] - mean);
    const double scale = options.relative_residuals ? 1.0 / std::max(std::abs(y[i]), 1e-12) : 1.0;
    rr += (model - y[i]) * (model - y[i]) * scale * scale;
  }
  fit.rmse = std::sqrt(rr / x.size());
  fit.r2 = ss_tot > 0 ? 1.0 - ss_res / ss_tot : 0.0;

  // Covariance: (J^T J)^-1 times the residual variance.
  const std::vector<double> covariance =
      ScaledCovariance(&problem, p.data(), n_params, summary.final_cost, fit.points);
  SetUncertainties(covariance, n_params, &fit);

  // Small-strain E and its sigma (gradient of E in the parameters).
  std::vector<double> gradient(n_params, 0.0);
  switch (options.model) {
    case HyperelasticModel::kNeoHookean: fit.youngs_modulus_pa = 6 * p[0]; gradient = {6}; break;
    case HyperelasticModel::kMooneyRivlin: fit.youngs_modulus_pa = 6 * (p[0] + p[1]); gradient = {6, 6}; break;
    case HyperelasticModel::kYeoh: fit.youngs_modulus_pa = 6 * p[0]; gradient = {6, 0, 0}; break;
    case HyperelasticModel::kOgden: fit.youngs_modulus_pa = 1.5 * p[0] * p[1]; gradient = {1.5 * p[1], 1.5 * p[0]}; break;
    case HyperelasticModel::kLinear: fit.youngs_modulus_pa = p[0]; gradient = {1}; break;
  }
  double e_variance = 0;
  for (int i = 0; i < n_params; ++i)
    for (int j = 0; j < n_params; ++j) e_variance += gradient[i] * covariance[i * n_params + j] * gradient[j];
  fit.youngs_modulus_sigma_pa = std::sqrt(std::max(0.0, e_variance));
  return fit;
}

}  // namespace softlab
