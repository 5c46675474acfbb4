#include "softlab/reports/stretch_files.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "softlab/core/io.h"

namespace softlab {
namespace {

// JSON number, or null when it does not apply (NaN).
nlohmann::ordered_json Number(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

}  // namespace

std::string StretchCurveCsv(const StretchResult& result) {
  CsvTable table;
  table.header = {"time_s", "length_m", "elongation_m"};
  const StretchCurve& curve = result.curve;
  for (size_t i = 0; i < curve.time_s.size(); ++i) {
    table.rows.push_back({FormatNumber(curve.time_s[i]), FormatNumber(curve.length_m[i]),
                          FormatNumber(curve.length_m[i] - result.summary.rest_length_m)});
  }
  return table.ToString();
}

std::string StretchSummaryJson(const StretchOptions& o, const StretchResult& result) {
  const StretchSummary& s = result.summary;
  const bool fem = IsFiniteElement(o.model);
  nlohmann::ordered_json inputs = {
      {"model", StretchModelName(o.model)},
      {"specimen_m", {o.specimen.thickness_m, o.specimen.width_m, o.specimen.length_m}},
      {"load_kg", o.load_kg},
      {"density_kg_m3", o.density_kg_m3},
      {"gravity_m_s2", o.gravity_m_s2},
      {"duration_s", o.duration_s},
      {"dt_s", o.dt_s},
      {"resolution", o.resolution},
      {"stop_when_settled", o.stop_when_settled},
      {"settle_tolerance", o.settle_tolerance},
      {"settle_window_s", o.settle_window_s}};
  if (fem) {
    inputs["youngs_modulus_pa"] = o.youngs_modulus_pa;
    inputs["poisson_ratio"] = o.poisson_ratio;
    inputs["damping_s"] = o.damping_s;
    inputs["solver_tolerance"] = o.solver_tolerance;
    inputs["solver_max_iterations"] = o.solver_max_iterations;
  } else {
    inputs["stiffness"] = o.pbd_stiffness;
    inputs["damping_coefficient"] = o.pbd_damping;
    inputs["iterations"] = o.pbd_iterations;
  }
  nlohmann::ordered_json json = {
      {"format", "softlab.stretch-summary/1"},
      {"inputs", inputs},
      {"rest_length_m", s.rest_length_m},
      {"final_length_m", s.final_length_m},
      {"elongation_m", s.elongation_m},
      {"peak_length_m", s.peak_length_m},
      {"overshoot_m", s.overshoot_m},
      {"settle_time_s", s.settle_time_s},
      {"settled", s.settled},
      {"stopped_early", s.stopped_early},
      {"simulated_s", s.simulated_s},
      {"steps", s.steps},
      {"nodes", s.nodes},
      {"tets", s.tets},
      {"links", s.links},
      {"analytic_elongation_m", Number(s.analytic_elongation_m)},
      {"hyperelastic_elongation_m", Number(s.hyperelastic_elongation_m)},
      {"relative_error_vs_analytic",
       Number(fem ? s.elongation_m / s.analytic_elongation_m - 1.0 : NAN)},
      {"wall_seconds", s.wall_seconds}};
  if (o.model == StretchModel::kSoftlabFem) {
    json["iterations_per_step"] = s.iterations_per_step;
    json["newton_fallbacks"] = s.fallbacks;
  }
  return json.dump(2) + "\n";
}

}  // namespace softlab
