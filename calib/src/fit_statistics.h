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

/// Solves with the settings every simulator-in-the-loop fit uses (dense QR,
/// function tolerance 1e-8, parameter tolerance 1e-6, one thread), with
/// glog's warning about each blown-up step (a failed evaluation) kept off
/// the terminal.
void SolveQuietly(ceres::Problem* problem, int max_iterations, ceres::Solver::Summary* summary);

/// The fit's 1-sigma uncertainties and correlation matrix from a covariance.
void SetUncertainties(const std::vector<double>& covariance, int size, FitSummary* fit);

}  // namespace softlab
