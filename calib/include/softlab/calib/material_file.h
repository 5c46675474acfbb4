#pragma once
// material.json ("format": "softlab.material/1"): a fitted material and what
// each Bullet model needs to reproduce it. Written by `softlab calibrate` (and
// shipped as presets in data/materials/), read by `softlab stretch --material`
// and, later, by evolve and replay. SI units throughout; null where a value was
// not fitted. Schema: docs/formats.md.

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "softlab/calib/discretisation.h"

namespace softlab {

struct MaterialSource {
  std::string path;
  std::string sha256;
};

struct Material {
  std::string name;
  double density_kg_m3{1070.0};
  double youngs_modulus_pa{0.0};
  double youngs_modulus_sigma_pa{0.0};
  double poisson_ratio{0.45};         // not fitted by incompressible models: given
  double damping_s{NAN};              // stiffness-proportional damping time (s); NaN = not fitted
  double damping_sigma_s{NAN};
  // The discretisation error of a fit with the simulator in the loop
  // (calib/discretisation.h): the systematic parts and the totals
  // hypot(sigma, systematic). A fit without a simulator has none: 0, and
  // the total is the sigma. NaN (null in the file) where not estimated.
  double youngs_modulus_systematic_pa{0.0};
  double damping_systematic_s{0.0};
  DiscretisationError discretisation;  // of the creep fit (parameters: youngs_modulus_pa, damping_s)
  std::string model;                  // "neo-hookean", ...
  std::string measure;                // "engineering" or "true"
  double max_strain{0.0};
  std::vector<std::string> parameter_names;
  std::vector<double> parameters;
  std::vector<double> parameter_sigmas;
  std::vector<std::vector<double>> correlation;
  double rmse{0.0};
  double r2{0.0};
  int points{0};
  std::string termination;
  std::vector<MaterialSource> sources;
  // simulators.pbd: present only when fitted (--sim pbd).
  bool has_pbd{false};
  double pbd_stiffness{0.0};
  double pbd_damping_coefficient{0.0};
  int pbd_iterations{0};
  double pbd_dt_s{0.0};
  int pbd_resolution{0};
  DiscretisationError pbd_discretisation;  // of the bridge (parameters: stiffness, damping_coefficient)

  /// hypot(statistical sigma, systematic part); NaN where the sigma is.
  double youngs_modulus_total_sigma_pa() const {
    return std::hypot(youngs_modulus_sigma_pa, youngs_modulus_systematic_pa);
  }
  double damping_total_sigma_s() const { return std::hypot(damping_sigma_s, damping_systematic_s); }
};

/// The JSON text of a material.
std::string MaterialJson(const Material& material);

/// Reads material.json; InputError "path: what" on a wrong format or a
/// missing or non-positive modulus, density or Poisson ratio out of range.
Material ReadMaterialFile(const std::string& path);

/// ReadMaterialFile on text already in memory; `origin` names it in errors.
Material ParseMaterialJson(const std::string& text, const std::string& origin);

}  // namespace softlab
