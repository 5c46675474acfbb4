#include "softlab/calib/discretisation.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace softlab {
namespace {

// Roache's safety factors: a three-level study that converges monotonically,
// and anything less (an order under kLowestOrderUsed, no monotone
// convergence, a last change below what the refits resolve).
constexpr double kSafetyAsymptotic = 1.25;
constexpr double kSafetyOther = 3.0;
// The observed order's search interval (bisection in log p).
constexpr double kMinOrder = 1e-2;
constexpr double kMaxOrder = 20.0;
// Below this order the sequence barely converges and extrapolates without
// bound: the order is raised to it, which shortens the extrapolation, so the
// safety factor is the larger one.
constexpr double kLowestOrderUsed = 0.25;

// A refit's last step is below tolerance x sigma, or a part in 1e4 of the
// value where that is larger (noise-free data have a tiny sigma, and a
// discretisation error resolved to 1e-4 of the value is resolved enough:
// Bullet's fem, at a fixed CG iteration count, is not smooth much below it).
constexpr double kRelativeResolution = 1e-4;
double Resolution(double value, double sigma, double tolerance) {
  const double relative = kRelativeResolution * std::abs(value);
  return std::isfinite(sigma) && sigma > 0 ? std::max(tolerance * sigma, relative) : relative;
}

// A refit has also settled once its step is this fraction of its distance
// from the fit's values (the change the level measures).
constexpr double kChangeFraction = 1e-2;

// (h0^p - h1^p) / (h1^p - h2^p): the ratio of successive changes for order p.
double ChangeRatio(const std::array<double, 3>& h, double p) {
  const double a = std::pow(h[0], p), b = std::pow(h[1], p), c = std::pow(h[2], p);
  return (a - b) / (b - c);
}

Json ConvergenceJson(const ConvergenceEstimate& e) {
  return {{"error", JsonNumberOrNull(e.error)},
          {"order", JsonNumberOrNull(e.order)},
          {"systematic", JsonNumberOrNull(e.systematic)},
          {"regime", ConvergenceRegimeName(e.regime)}};
}

// "mesh 2.1e3 (order 1.1, asymptotic)".
std::string EstimateText(const char* what, const ConvergenceEstimate& e) {
  std::ostringstream out;
  out.precision(3);
  if (e.regime == ConvergenceRegime::kFailed) {
    out << what << " unknown (a refit failed)";
    return out.str();
  }
  out << what << " " << e.systematic << " (";
  if (std::isfinite(e.order)) out << "order " << e.order << ", ";
  out << ConvergenceRegimeName(e.regime) << ")";
  return out.str();
}

}  // namespace

std::string NotConverged(int iterations) { return "not converged in " + std::to_string(iterations) + " iterations"; }

const char* ConvergenceRegimeName(ConvergenceRegime regime) {
  switch (regime) {
    case ConvergenceRegime::kAsymptotic: return "asymptotic";
    case ConvergenceRegime::kOffOrder: return "off-order";
    case ConvergenceRegime::kOscillating: return "oscillating";
    case ConvergenceRegime::kDiverging: return "diverging";
    case ConvergenceRegime::kConverged: return "converged";
    case ConvergenceRegime::kSensitivity: return "sensitivity";
    case ConvergenceRegime::kFailed: return "failed";
  }
  return "";
}

ConvergenceEstimate EstimateConvergence(const std::array<double, 3>& h, const std::array<double, 3>& values,
                                        double formal_order, double resolution) {
  ConvergenceEstimate out;
  const double d1 = values[1] - values[0], d2 = values[2] - values[1];
  const double largest = std::max(std::abs(d1), std::abs(values[2] - values[0]));
  const bool converged = std::max(std::abs(d1), std::abs(d2)) <= resolution;  // within what the refits resolve
  const bool last_vanishes = !converged && std::abs(d2) <= resolution;  // faster than any order tells
  const bool flips = !converged && !last_vanishes && d1 * d2 < 0;
  if (converged || last_vanishes || flips) {
    // No monotone sequence to extrapolate: 3 x the largest change from the
    // fit's value. The limit: the finest value where the last change
    // vanishes, nothing resolved where all do, none where they flip.
    out.regime = converged       ? ConvergenceRegime::kConverged
                 : last_vanishes ? ConvergenceRegime::kOffOrder
                                 : ConvergenceRegime::kOscillating;
    out.systematic = kSafetyOther * largest;
    out.error = converged ? 0.0 : last_vanishes ? values[2] - values[0] : NAN;
    return out;
  }
  // The limit extrapolated from the finer two values at order p.
  const auto error_at = [&](double p) {
    const double b = std::pow(h[1], p), c = std::pow(h[2], p);
    return values[2] + d2 * c / (b - c) - values[0];
  };
  // Solve ChangeRatio(p) = d1 / d2 (increasing in p) by bisection in log p.
  const double target = d1 / d2;
  if (target <= ChangeRatio(h, kMinOrder)) {
    // The changes do not shrink as any positive order makes them: no limit,
    // and 3 x the distance to where the lowest order used would put it
    // (more than 3 x the largest change).
    out.regime = ConvergenceRegime::kDiverging;
    out.error = NAN;
    out.systematic = kSafetyOther * std::abs(error_at(kLowestOrderUsed));
    return out;
  }
  double lo = std::log(kMinOrder), hi = std::log(kMaxOrder);
  if (target >= ChangeRatio(h, kMaxOrder)) {
    lo = hi;
  } else {
    for (int i = 0; i < 100; ++i) {
      const double mid = 0.5 * (lo + hi);
      (ChangeRatio(h, std::exp(mid)) < target ? lo : hi) = mid;
    }
  }
  out.order = std::exp(0.5 * (lo + hi));
  const bool asymptotic = std::abs(out.order - formal_order) <= 0.5 * formal_order;
  out.regime = asymptotic ? ConvergenceRegime::kAsymptotic : ConvergenceRegime::kOffOrder;
  // The smaller order extrapolates farther: an order above the formal one
  // is not trusted, one below it is used as observed (down to kLowestOrderUsed).
  out.error = error_at(std::clamp(out.order, kLowestOrderUsed, formal_order));
  out.systematic = (out.order >= kLowestOrderUsed ? kSafetyAsymptotic : kSafetyOther) * std::abs(out.error);
  return out;
}

std::vector<RefinedFit> ChordRefits(const Eigen::MatrixXd& jacobian, const std::vector<double>& values,
                                    const std::vector<double>& sigmas, const std::vector<double>& lower,
                                    const std::vector<double>& upper, int levels, const LevelResiduals& evaluate,
                                    double tolerance, int max_iterations) {
  const int k = static_cast<int>(values.size());
  // The minimum-norm least-squares step: a parameter the data do not see
  // (a zero column) is not moved.
  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> solver(jacobian);
  std::vector<RefinedFit> out(levels);
  for (RefinedFit& level : out) level.values = values;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    std::vector<int> active;
    std::vector<std::vector<double>> points;
    for (int l = 0; l < levels; ++l) {
      if (out[l].converged) continue;
      active.push_back(l);
      points.push_back(out[l].values);
    }
    if (active.empty()) break;
    std::vector<std::vector<double>> residuals(active.size());
    evaluate(active, points, &residuals);
    for (size_t j = 0; j < active.size(); ++j) {
      RefinedFit& level = out[active[j]];
      level.iterations = iteration + 1;
      if (residuals[j].empty()) {
        level.failed = true;
        level.failure = "blows up";
        level.converged = true;  // no more steps
        for (double& v : level.values) v = NAN;
        continue;
      }
      const Eigen::Map<const Eigen::VectorXd> r(residuals[j].data(), static_cast<Eigen::Index>(residuals[j].size()));
      const Eigen::VectorXd step = -solver.solve(r);
      bool small = true;
      for (int i = 0; i < k; ++i) {
        const double moved = std::clamp(level.values[i] + step[i], lower[i], upper[i]) - level.values[i];
        level.values[i] += moved;
        // Resolved: within the resolution, or within a hundredth of the change it measures.
        const double change = kChangeFraction * std::abs(level.values[i] - values[i]);
        small = small && std::abs(moved) <= std::max(Resolution(values[i], sigmas[i], tolerance), change);
      }
      level.converged = small;
    }
  }
  for (RefinedFit& level : out) level.converged = level.converged && !level.failed;
  return out;
}

namespace {

// One part (mesh or step) of a parameter's estimate from its two refits.
ConvergenceEstimate Part(const std::array<double, 3>& h, const std::array<double, 3>& v, double formal_order,
                         double resolution) {
  ConvergenceEstimate out;
  if (!std::isfinite(v[1]) || !std::isfinite(v[2])) {
    out.error = out.systematic = NAN;
    out.regime = ConvergenceRegime::kFailed;
  } else if (formal_order <= 0) {
    out.systematic = std::max(std::abs(v[1] - v[0]), std::abs(v[2] - v[0]));
    out.regime = ConvergenceRegime::kSensitivity;
  } else {
    out = EstimateConvergence(h, v, formal_order, resolution);
  }
  return out;
}

}  // namespace

DiscretisationError CombineRefinements(const std::vector<double>& values, const std::vector<double>& sigmas,
                                       std::vector<RefinedFit> levels, const std::vector<double>& h_mesh,
                                       const std::vector<double>& h_step, double mesh_order, double step_order,
                                       double tolerance) {
  DiscretisationError out;
  out.estimated = true;
  const size_t mesh_levels = h_mesh.empty() ? 0 : 2;
  if (levels.size() != mesh_levels + 2 || (!h_mesh.empty() && h_mesh.size() != 3) || h_step.size() != 3) {
    throw std::logic_error("CombineRefinements: two refinements each of the mesh and the step");
  }
  const size_t k = values.size();
  out.mesh.resize(k);
  out.step.resize(k);
  for (size_t i = 0; i < k; ++i) {
    // What two refits can tell apart: each stops within its resolution.
    const double resolution = 4.0 * Resolution(values[i], sigmas[i], tolerance);
    if (mesh_levels > 0) {
      out.mesh[i] = Part({h_mesh[0], h_mesh[1], h_mesh[2]},
                                        {values[i], levels[0].values[i], levels[1].values[i]}, mesh_order, resolution);
    }
    out.step[i] = Part({h_step[0], h_step[1], h_step[2]},
                                      {values[i], levels[mesh_levels].values[i], levels[mesh_levels + 1].values[i]},
                                      step_order, resolution);
    out.systematic.push_back(std::hypot(out.mesh[i].systematic, out.step[i].systematic));
    out.total.push_back(std::isfinite(sigmas[i]) ? std::hypot(sigmas[i], out.systematic.back()) : NAN);
    const bool limit = out.mesh[i].regime != ConvergenceRegime::kSensitivity &&
                       out.step[i].regime != ConvergenceRegime::kSensitivity;
    out.extrapolated.push_back(limit ? values[i] + out.mesh[i].error + out.step[i].error : NAN);
  }
  out.levels = std::move(levels);
  return out;
}

std::string DiscretisationReport(const DiscretisationError& error, const std::vector<std::string>& names,
                                 const std::vector<double>& values, const std::vector<double>& sigmas) {
  if (!error.estimated) {
    return error.not_estimated.empty() ? "" : "discretisation not estimated: " + error.not_estimated + "\n";
  }
  std::ostringstream out;
  out.precision(5);
  for (size_t i = 0; i < names.size(); ++i) {
    out << names[i] << " = " << values[i] << " +/- " << sigmas[i] << " (statistical) +/- " << error.systematic[i]
        << " (discretisation: ";
    if (error.levels.front().refined == "mesh") out << EstimateText("mesh", error.mesh[i]) << ", ";
    out << EstimateText("step", error.step[i]) << "); total +/- " << error.total[i];
    if (std::isfinite(error.extrapolated[i])) out << "; extrapolated " << error.extrapolated[i];
    out << "\n";
  }
  out << "the values are the fit at";
  if (error.resolution > 0) out << " resolution " << error.resolution << ",";
  out << " dt " << error.dt_s * 1e3 << " ms; refitted at";
  for (size_t l = 0; l < error.levels.size(); ++l) {
    const RefinedFit& level = error.levels[l];
    out << (l == 0 ? " " : ", ");
    if (level.refined == "mesh" && level.resolution > 0) {
      out << "resolution " << level.resolution;
    } else if (level.refined == "mesh") {
      out << "the mesh of " << level.size << "x the size";
    } else {
      out << "dt " << level.dt_s * 1e3 << " ms";
    }
    if (level.failed) {
      out << " (" << level.failure << ")";
    } else if (level.linearised) {
      out << " (linearised)";
    } else if (!level.converged) {
      out << " (not converged in " << level.iterations << " steps)";
    }
  }
  out.precision(2);
  out << ": " << error.simulations << " simulations in " << error.wall_seconds << " s\n";
  return out.str();
}

Json DiscretisationJson(const DiscretisationError& d, const std::vector<std::string>& names) {
  if (!d.estimated) return nullptr;
  Json levels = Json::array();
  for (const RefinedFit& level : d.levels) {
    Json values = Json::object();
    for (size_t i = 0; i < names.size(); ++i) values[names[i]] = JsonNumberOrNull(level.values[i]);
    Json json = {{"refined", level.refined}};
    if (level.resolution > 0) json["resolution"] = level.resolution;
    if (level.refined == "mesh") json["relative_size"] = level.size;
    json["dt_s"] = level.dt_s;
    json["parameters"] = values;
    json["iterations"] = level.iterations;
    json["converged"] = level.converged;
    json["failed"] = level.failed;
    json["failure"] = level.failed ? Json(level.failure) : Json(nullptr);
    json["linearised"] = level.linearised;
    levels.push_back(json);
  }
  const bool mesh = !d.levels.empty() && d.levels.front().refined == "mesh";  // else none estimated: null
  Json parameters = Json::object();
  for (size_t i = 0; i < names.size(); ++i) {
    parameters[names[i]] = {{"mesh", mesh ? ConvergenceJson(d.mesh[i]) : Json(nullptr)},
                            {"step", ConvergenceJson(d.step[i])},
                            {"systematic", JsonNumberOrNull(d.systematic[i])},
                            {"total_sigma", JsonNumberOrNull(d.total[i])},
                            {"extrapolated", JsonNumberOrNull(d.extrapolated[i])}};
  }
  Json fitted_at = Json::object();
  if (d.resolution > 0) fitted_at["resolution"] = d.resolution;
  fitted_at["dt_s"] = d.dt_s;
  return {{"fitted_at", fitted_at}, {"levels", levels}, {"parameters", parameters}, {"simulations", d.simulations}};
}

}  // namespace softlab
