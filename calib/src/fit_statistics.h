#pragma once
// Private to calib/: the uncertainty bookkeeping every Ceres fit shares.

#include <ceres/ceres.h>

#include <vector>

#include "softlab/calib/tensile_fit.h"

namespace softlab {

/// Covariance (size x size, row-major) of one parameter block from
/// ceres::Covariance, times the residual variance 2 cost / (points - size).
/// NaN entries when Ceres cannot compute it (a rank-deficient Jacobian).
std::vector<double> ScaledCovariance(ceres::Problem* problem, double* block, int size, double final_cost, int points);

/// The fit's 1-sigma uncertainties and correlation matrix from a covariance.
void SetUncertainties(const std::vector<double>& covariance, int size, FitSummary* fit);

}  // namespace softlab
