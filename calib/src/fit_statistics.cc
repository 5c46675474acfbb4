#include "fit_statistics.h"

#include <algorithm>
#include <cmath>

namespace softlab {

std::vector<double> ScaledCovariance(ceres::Problem* problem, double* block, int size, double final_cost, int points) {
  const double variance = 2.0 * final_cost / std::max(1, points - size);
  std::vector<double> covariance(size * size, NAN);
  ceres::Covariance::Options options;
  ceres::Covariance estimator(options);
  std::vector<std::pair<const double*, const double*>> blocks = {{block, block}};
  if (estimator.Compute(blocks, problem)) {
    estimator.GetCovarianceBlock(block, block, covariance.data());
    for (double& c : covariance) c *= variance;
  }
  return covariance;
}

void SolveQuietly(ceres::Problem* problem, int max_iterations, ceres::Solver::Summary* summary) {
  ceres::Solver::Options solver;
  solver.linear_solver_type = ceres::DENSE_QR;
  solver.max_num_iterations = max_iterations;
  solver.function_tolerance = 1e-8;
  solver.parameter_tolerance = 1e-6;
  solver.num_threads = 1;
  const int log_level = FLAGS_minloglevel;
  FLAGS_minloglevel = std::max(log_level, 2);
  ceres::Solve(solver, problem, summary);
  FLAGS_minloglevel = log_level;
}

void SetUncertainties(const std::vector<double>& covariance, int size, FitSummary* fit) {
  fit->sigmas.resize(size);
  fit->correlation.assign(size, std::vector<double>(size, NAN));
  for (int i = 0; i < size; ++i) fit->sigmas[i] = std::sqrt(covariance[i * size + i]);
  for (int i = 0; i < size; ++i)
    for (int j = 0; j < size; ++j) fit->correlation[i][j] = covariance[i * size + j] / (fit->sigmas[i] * fit->sigmas[j]);
}

}  // namespace softlab
