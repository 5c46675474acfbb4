#include "stretch_flags.h"

#include <cmath>

#include "softlab/calib/material_file.h"
#include "softlab/core/units.h"

namespace softlab {

void StretchFlags::Register(CLI::App* c) {
  command_ = c;
  c->add_option("--material", material,
                "material.json from softlab calibrate: density, E, nu, damping and the pbd block; "
                "flags given explicitly override it");
  c->add_option("--model", model,
                "softlab-fem (softlab's FEM body, SI units), fem (Bullet's FEM, SI units: 14x slower at the same "
                "answer) or pbd (Bullet's position-based links)")
      ->capture_default_str();
  c->add_option("--specimen", specimen,
                "sheet thickness x width x length, one unit for all (m, cm, mm)")
      ->capture_default_str();
  c->add_option("--load", load, "mass hanging from the bottom edge (kg, g, mg)")
      ->capture_default_str();
  c->add_option("--density", density, "sheet density (kg/m3, g/cm3)")->capture_default_str();
  c->add_option("--youngs", youngs, "fem and softlab-fem: small-strain Young's modulus (Pa, kPa, MPa)")
      ->capture_default_str();
  c->add_option("--poisson", poisson, "fem and softlab-fem: Poisson ratio, in (-1, 0.5)")->capture_default_str();
  c->add_option("--damping", damping,
                "fem and softlab-fem: stiffness-proportional damping time (s, ms): viscous stress = damping x "
                "elastic stress rate")
      ->capture_default_str();
  c->add_option("--solver-tolerance", solver_tolerance,
                "fem and softlab-fem: relative residual of each step's linear solve (dimensionless)")
      ->capture_default_str();
  c->add_option("--solver-iterations", solver_iterations,
                "fem (Bullet's): conjugate-gradient iterations per step at most")
      ->capture_default_str();
  c->add_option("--stiffness", stiffness, "pbd: link stiffness, dimensionless, in (0, 1]")
      ->capture_default_str();
  c->add_option("--damping-coefficient", damping_coefficient,
                "pbd: velocity damping per step, dimensionless, in [0, 1]")
      ->capture_default_str();
  c->add_option("--iterations", iterations, "pbd: position-solver iterations per step")
      ->capture_default_str();
  c->add_option("--duration", duration, "simulated time (s, ms, min)")->capture_default_str();
  c->add_option("--dt", dt, "time step (s, ms)")->capture_default_str();
  c->add_option("--resolution", resolution,
                "mesh cells across the width (thickness and length follow, near-cubic cells)")
      ->capture_default_str();
  c->add_flag("--until-settled", until_settled,
              "stop once the length has settled (see --settle-tolerance, --settle-window)");
  c->add_option("--settle-tolerance", settle_tolerance,
                "settled: length within this fraction of the elongation (dimensionless)")
      ->capture_default_str();
  c->add_option("--settle-window", settle_window, "settled: ... for this long (s, ms)")
      ->capture_default_str();
}

void StretchFlags::ApplyMaterial(const Material& m, StretchOptions* o) const {
  auto unset = [this](const char* flag) { return command_ == nullptr || command_->count(flag) == 0; };
  if (unset("--density")) o->density_kg_m3 = m.density_kg_m3;
  if (unset("--youngs")) o->youngs_modulus_pa = m.youngs_modulus_pa;
  if (unset("--poisson")) o->poisson_ratio = m.poisson_ratio;
  if (unset("--damping") && std::isfinite(m.damping_s)) o->damping_s = m.damping_s;
  if (m.has_pbd) {
    if (unset("--stiffness")) o->pbd_stiffness = m.pbd_stiffness;
    if (unset("--damping-coefficient")) o->pbd_damping = m.pbd_damping_coefficient;
    if (unset("--iterations")) o->pbd_iterations = m.pbd_iterations;
    if (o->model == StretchModel::kPbd && unset("--dt")) o->dt_s = m.pbd_dt_s;
    if (o->model == StretchModel::kPbd && unset("--resolution")) o->resolution = m.pbd_resolution;
  }
}

StretchOptions StretchFlags::ToOptions() const {
  StretchOptions o;
  o.model = ParseStretchModel(model);
  o.specimen = ParseSpecimen(specimen, "--specimen");
  o.load_kg = ParseQuantity(load, Dimension::kMass, "--load");
  o.density_kg_m3 = ParseQuantity(density, Dimension::kDensity, "--density");
  o.youngs_modulus_pa = ParseQuantity(youngs, Dimension::kPressure, "--youngs");
  o.poisson_ratio = poisson;
  o.damping_s = ParseQuantity(damping, Dimension::kTime, "--damping");
  o.solver_tolerance = solver_tolerance;
  o.solver_max_iterations = solver_iterations;
  o.pbd_stiffness = stiffness;
  o.pbd_damping = damping_coefficient;
  o.pbd_iterations = iterations;
  o.duration_s = ParseQuantity(duration, Dimension::kTime, "--duration");
  o.dt_s = ParseQuantity(dt, Dimension::kTime, "--dt");
  o.resolution = resolution;
  o.stop_when_settled = until_settled;
  o.settle_tolerance = settle_tolerance;
  o.settle_window_s = ParseQuantity(settle_window, Dimension::kTime, "--settle-window");
  if (!material.empty()) ApplyMaterial(ReadMaterialFile(material), &o);
  return o;
}

}  // namespace softlab
