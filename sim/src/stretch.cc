#include "softlab/sim/stretch.h"


#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <sstream>

#include "softlab/core/error.h"
#include "bullet_world.h"
#include "softlab/sim/fem_body.h"

namespace softlab {

const char* StretchModelName(StretchModel model) {
  switch (model) {
    case StretchModel::kFem: return "fem";
    case StretchModel::kPbd: return "pbd";
    case StretchModel::kSoftlabFem: return "softlab-fem";
  }
  return "?";
}

StretchModel ParseStretchModel(const std::string& name) {
  if (name == "fem") return StretchModel::kFem;
  if (name == "pbd") return StretchModel::kPbd;
  if (name == "softlab-fem") return StretchModel::kSoftlabFem;
  throw InputError("unknown model '" + name + "' (expected fem, softlab-fem or pbd)");
}

bool IsFiniteElement(StretchModel model) { return model != StretchModel::kPbd; }

bool StretchOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  const SpecimenSize& s = specimen;
  if (!(s.thickness_m > 0 && s.width_m > 0 && s.length_m > 0) || !std::isfinite(s.length_m)) {
    why << "specimen sizes must be positive (got " << s.thickness_m << " x " << s.width_m
        << " x " << s.length_m << " m)";
  } else if (!(load_kg >= 0) || !std::isfinite(load_kg)) {
    why << "load must be zero or positive (got " << load_kg << " kg)";
  } else if (!(density_kg_m3 > 0) || !std::isfinite(density_kg_m3)) {
    why << "density must be positive (got " << density_kg_m3 << " kg/m^3)";
  } else if (!(gravity_m_s2 >= 0) || !std::isfinite(gravity_m_s2)) {
    why << "gravity must be zero or positive (got " << gravity_m_s2 << " m/s^2)";
  } else if (IsFiniteElement(model) && !(youngs_modulus_pa > 0 && std::isfinite(youngs_modulus_pa))) {
    why << "Young's modulus must be positive (got " << youngs_modulus_pa << " Pa)";
  } else if (IsFiniteElement(model) && !(poisson_ratio > -1.0 && poisson_ratio < 0.5)) {
    why << "Poisson ratio must be in (-1, 0.5) (got " << poisson_ratio << ")";
  } else if (IsFiniteElement(model) && !(damping_s >= 0 && std::isfinite(damping_s))) {
    why << "damping must be zero or positive (got " << damping_s << " s)";
  } else if (IsFiniteElement(model) &&
             !(solver_tolerance > 0 && solver_tolerance < 1 && solver_max_iterations > 0)) {
    why << "solver tolerance must be in (0, 1) and iterations positive (got " << solver_tolerance
        << ", " << solver_max_iterations << ")";
  } else if (model == StretchModel::kPbd && !(pbd_stiffness > 0 && pbd_stiffness <= 1)) {
    why << "stiffness must be in (0, 1] (got " << pbd_stiffness << ")";
  } else if (model == StretchModel::kPbd && !(pbd_damping >= 0 && pbd_damping <= 1)) {
    why << "damping coefficient must be in [0, 1] (got " << pbd_damping << ")";
  } else if (model == StretchModel::kPbd && pbd_iterations < 1) {
    why << "iterations must be at least 1 (got " << pbd_iterations << ")";
  } else if (!(dt_s > 0) || !std::isfinite(dt_s)) {
    why << "time step must be positive (got " << dt_s << " s)";
  } else if (!(duration_s >= dt_s) || !std::isfinite(duration_s)) {
    why << "duration must be at least one time step (got " << duration_s << " s, dt " << dt_s
        << " s)";
  } else if (duration_s / dt_s > 1e7) {
    why << "duration / dt is " << duration_s / dt_s << " steps (at most 1e7)";
  } else if (resolution < 1 || resolution > kMaxSheetResolution) {
    why << "resolution must be 1 to " << kMaxSheetResolution << " cells across the width (got " << resolution << ")";
  } else if (!(settle_tolerance > 0) || !(settle_window_s > 0)) {
    why << "settle tolerance and window must be positive (got " << settle_tolerance << ", "
        << settle_window_s << " s)";
  }
  const std::string message = why.str();
  if (error != nullptr) *error = message;
  return message.empty();
}

BoxCells SheetCells(const SpecimenSize& specimen, int resolution) {
  const double cell = specimen.width_m / resolution;
  BoxCells cells;
  cells.x = resolution;
  cells.y = std::max(1, static_cast<int>(std::lround(specimen.thickness_m / cell)));
  cells.z = std::max(2, static_cast<int>(std::lround(specimen.length_m / cell)));
  return cells;
}

SheetModel BuildSheetModel(const StretchOptions& options) {
  const SpecimenSize& s = options.specimen;
  const BoxCells cells = SheetCells(s, options.resolution);
  SheetModel sheet;
  sheet.mesh = MakeBoxTetMesh(s.width_m, s.thickness_m, s.length_m, cells);
  sheet.rest_length_m = s.length_m;
  sheet.node_mass_kg = LumpedNodeMasses(sheet.mesh, options.density_kg_m3);

  // Top and bottom faces; the load is spread over the bottom face with
  // bilinear tributary areas (half weight on edges, quarter on corners).
  const int nx = cells.x + 1, ny = cells.y + 1;
  double weight_sum = 0.0;
  std::vector<double> weights;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      sheet.clamped.push_back(i + nx * j);
      sheet.bottom.push_back(i + nx * (j + ny * cells.z));
      const double w = ((i == 0 || i == nx - 1) ? 0.5 : 1.0) * ((j == 0 || j == ny - 1) ? 0.5 : 1.0);
      weights.push_back(w);
      weight_sum += w;
    }
  }
  for (size_t b = 0; b < sheet.bottom.size(); ++b) {
    sheet.node_mass_kg[sheet.bottom[b]] += options.load_kg * weights[b] / weight_sum;
  }
  return sheet;
}

double SheetLength(const SheetModel& sheet, const std::vector<double>& z) {
  double sum = 0.0;
  for (int node : sheet.bottom) sum += z[node];
  return -sum / static_cast<double>(sheet.bottom.size());
}

HangingSheet HangingSheetOf(const StretchOptions& o) {
  HangingSheet sheet;
  sheet.thickness_m = o.specimen.thickness_m;
  sheet.width_m = o.specimen.width_m;
  sheet.length_m = o.specimen.length_m;
  sheet.load_kg = o.load_kg;
  sheet.density_kg_m3 = o.density_kg_m3;
  sheet.youngs_modulus_pa = o.youngs_modulus_pa;
  sheet.poisson_ratio = o.poisson_ratio;
  sheet.gravity_m_s2 = o.gravity_m_s2;
  return sheet;
}

std::string StretchSummary::BriefReport() const {
  std::ostringstream out;
  out.precision(4);
  out << model << ": length " << final_length_m * 1e3 << " mm (elongation " << elongation_m * 1e3
      << " mm";
  if (std::isfinite(analytic_elongation_m)) {
    out << "; linear theory " << analytic_elongation_m * 1e3 << " mm, hyperelastic theory "
        << hyperelastic_elongation_m * 1e3 << " mm";
  }
  out << "), " << (settled ? "settled at " : "not settled; last change at ") << settle_time_s
      << " s, " << nodes << " nodes, " << steps << " steps in " << wall_seconds << " s";
  return out.str();
}

namespace {

// Length record with the early-stop test over a trailing window.
class LengthRecorder {
 public:
  LengthRecorder(const StretchOptions& options, double rest_length_m)
      : options_(options), rest_length_m_(rest_length_m),
        window_steps_(std::max(1, static_cast<int>(std::ceil(options.settle_window_s / options.dt_s)))) {}

  void Add(double time_s, double length_m) {
    curve_.time_s.push_back(time_s);
    curve_.length_m.push_back(length_m);
  }

  // True once the last window's peak-to-peak length is within the settle band
  // of the current elongation.
  bool Settled() const {
    const size_t n = curve_.length_m.size();
    if (n <= static_cast<size_t>(window_steps_)) return false;
    const auto begin = curve_.length_m.end() - window_steps_ - 1;
    const auto [low, high] = std::minmax_element(begin, curve_.length_m.end());
    return *high - *low <= Band(curve_.length_m.back());
  }

  double Band(double final_length_m) const {
    return std::max(options_.settle_tolerance * std::abs(final_length_m - rest_length_m_), 1e-9);
  }

  // Fills the curve-derived fields of the summary.
  void Summarize(StretchSummary* summary) const {
    const std::vector<double>& length = curve_.length_m;
    summary->rest_length_m = rest_length_m_;
    summary->final_length_m = length.back();
    summary->elongation_m = length.back() - rest_length_m_;
    summary->peak_length_m = *std::max_element(length.begin(), length.end());
    summary->overshoot_m = std::max(0.0, summary->peak_length_m - length.back());
    const double band = Band(length.back());
    size_t first_inside = length.size() - 1;
    while (first_inside > 0 && std::abs(length[first_inside - 1] - length.back()) <= band) {
      --first_inside;
    }
    summary->settle_time_s = curve_.time_s[first_inside];
    summary->simulated_s = curve_.time_s.back();
    summary->settled = summary->simulated_s - summary->settle_time_s >= options_.settle_window_s - 1e-12;
  }

  const StretchCurve& curve() const { return curve_; }

 private:
  const StretchOptions& options_;
  double rest_length_m_;
  int window_steps_;
  StretchCurve curve_;
};

[[noreturn]] void BlowUp(const StretchOptions& o, double time_s, const std::string& what) {
  std::ostringstream out;
  out << "stretch (" << StretchModelName(o.model) << "): simulation blew up at t = " << time_s
      << " s: " << what << "; try a smaller --dt (now " << o.dt_s << " s)";
  throw SimulationError(out.str());
}

// Node heights, with the blow-up checks that apply to every model.
std::vector<double> NodeHeights(const Eigen::MatrixX3d& x, const SheetModel& sheet,
                                const StretchOptions& o, double time_s) {
  std::vector<double> z(x.rows());
  for (int n = 0; n < x.rows(); ++n) {
    if (!x.row(n).allFinite()) {
      BlowUp(o, time_s, "node " + std::to_string(n) + " has a non-finite position");
    }
    z[n] = x(n, 2);
  }
  const double length = SheetLength(sheet, z);
  if (length > 5.0 * sheet.rest_length_m) {
    BlowUp(o, time_s, "length " + std::to_string(length) + " m is beyond 5x the rest length");
  }
  return z;
}

Eigen::MatrixX3d BulletPositions(const btSoftBody& body) {
  Eigen::MatrixX3d x(body.m_nodes.size(), 3);
  for (int n = 0; n < body.m_nodes.size(); ++n) {
    const btVector3& p = body.m_nodes[n].m_x;
    x.row(n) << p.x(), p.y(), p.z();
  }
  return x;
}

// The time loop shared by every model: step, measure, check, stop when
// settled. `positions()` gives the #V by 3 node positions, `inverted()` the
// first inverted element or -1.
template <typename StepFn, typename PositionsFn, typename InvertedFn>
StretchResult RunTimeLoop(const StretchOptions& o, const SheetModel& sheet, StepFn step,
                          PositionsFn positions, InvertedFn inverted) {
  const auto start = std::chrono::steady_clock::now();
  LengthRecorder recorder(o, sheet.rest_length_m);
  recorder.Add(0.0, sheet.rest_length_m);
  const long total_steps = std::lround(o.duration_s / o.dt_s);
  StretchSummary summary;
  long s = 0;
  for (s = 1; s <= total_steps; ++s) {
    step();
    const double time_s = s * o.dt_s;
    const std::vector<double> z = NodeHeights(positions(), sheet, o, time_s);
    const int first_inverted = inverted();
    if (first_inverted >= 0) BlowUp(o, time_s, "element " + std::to_string(first_inverted) + " inverted");
    recorder.Add(time_s, SheetLength(sheet, z));
    if (o.stop_when_settled && recorder.Settled()) {
      summary.stopped_early = s < total_steps;
      break;
    }
  }
  StretchResult result;
  recorder.Summarize(&summary);
  summary.model = StretchModelName(o.model);
  summary.steps = static_cast<int>(recorder.curve().time_s.size() - 1);
  summary.nodes = static_cast<int>(sheet.mesh.V.rows());
  summary.tets = static_cast<int>(sheet.mesh.T.rows());
  summary.analytic_elongation_m = std::numeric_limits<double>::quiet_NaN();
  summary.hyperelastic_elongation_m = std::numeric_limits<double>::quiet_NaN();
  summary.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.curve = recorder.curve();
  result.summary = summary;
  result.final_positions = positions();
  return result;
}

void AddTheory(const StretchOptions& o, StretchResult* result) {
  const HangingSheet theory = HangingSheetOf(o);
  result->summary.analytic_elongation_m = LinearHangingElongation(theory);
  result->summary.hyperelastic_elongation_m = HyperelasticHangingElongation(theory);
}

StretchResult RunFem(const StretchOptions& o, const SheetModel& sheet) {
  DeformableWorld world(o.gravity_m_s2);
  FemSolverSettings settings;
  settings.implicit = true;
  settings.relative_tolerance = o.solver_tolerance;
  settings.max_iterations = o.solver_max_iterations;
  world.Configure(settings);

  btSoftBody* body = world.AddBody(sheet.mesh, sheet.node_mass_kg, sheet.clamped);
  world.AddNeoHookean(body, o.youngs_modulus_pa, o.poisson_ratio, o.damping_s);
  StretchResult result = RunTimeLoop(
      o, sheet, [&] { world.Step(o.dt_s); }, [&] { return BulletPositions(*body); },
      [&] { return FindInvertedTet(*body); });
  AddTheory(o, &result);
  return result;
}

// softlab's own FEM body on the same mesh, masses and clamp.
StretchResult RunSoftlabFem(const StretchOptions& o, const SheetModel& sheet) {
  FemBodyOptions options;
  options.dt_s = o.dt_s;
  options.gravity_m_s2 = Eigen::Vector3d(0, 0, -o.gravity_m_s2);
  options.tolerance = o.solver_tolerance;
  const FemMaterial material{o.youngs_modulus_pa, o.poisson_ratio, o.damping_s};
  FemBody body(MakeFemBodyModel(sheet.mesh, sheet.node_mass_kg, sheet.clamped, material, options));
  StretchResult result = RunTimeLoop(
      o, sheet, [&] { body.Step(); }, [&] { return body.Positions(); },
      [&] { return body.FirstInvertedTet(); });
  AddTheory(o, &result);
  const FemTotals& totals = body.totals();
  result.summary.iterations_per_step = static_cast<double>(totals.iterations) / std::max(1L, totals.steps);
  result.summary.fallbacks = totals.fallbacks;
  return result;
}

StretchResult RunPbd(const StretchOptions& o, const SheetModel& sheet) {
  PositionBasedWorld world(o.gravity_m_s2);
  btSoftBody* body = world.AddBody(sheet.mesh, sheet.node_mass_kg, sheet.clamped, o.pbd_stiffness,
                                   o.pbd_damping, o.pbd_iterations);
  StretchResult result = RunTimeLoop(
      o, sheet, [&] { world.Step(o.dt_s); }, [&] { return BulletPositions(*body); }, [] { return -1; });
  result.summary.links = body->m_links.size();
  return result;
}

}  // namespace

StretchResult RunStretch(const StretchOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("stretch: " + error);
  const SheetModel sheet = BuildSheetModel(options);
  switch (options.model) {
    case StretchModel::kFem: return RunFem(options, sheet);
    case StretchModel::kSoftlabFem: return RunSoftlabFem(options, sheet);
    case StretchModel::kPbd: break;
  }
  return RunPbd(options, sheet);
}

}  // namespace softlab
