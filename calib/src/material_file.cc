#include "softlab/calib/material_file.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/json.h"

namespace softlab {
std::string MaterialJson(const Material& m) {
  Json parameters = Json::object(), sigmas = Json::object();
  for (size_t i = 0; i < m.parameter_names.size(); ++i) {
    parameters[m.parameter_names[i]] = JsonNumberOrNull(m.parameters[i]);
    sigmas[m.parameter_names[i]] = JsonNumberOrNull(m.parameter_sigmas[i]);
  }
  Json correlation = Json::array();
  for (const auto& row : m.correlation) {
    Json json_row = Json::array();
    for (double value : row) json_row.push_back(JsonNumberOrNull(value));
    correlation.push_back(json_row);
  }
  Json sources = Json::array();
  for (const MaterialSource& s : m.sources) sources.push_back({{"path", s.path}, {"sha256", s.sha256}});
  Json pbd = nullptr;
  if (m.has_pbd) {
    pbd = {{"stiffness", m.pbd_stiffness}, {"damping_coefficient", m.pbd_damping_coefficient},
           {"iterations", m.pbd_iterations}, {"dt_s", m.pbd_dt_s}, {"resolution", m.pbd_resolution},
           {"discretisation", DiscretisationJson(m.pbd_discretisation, {"stiffness", "damping_coefficient"})}};
  }
  const Json json = {
      {"format", "softlab.material/1"},
      {"name", m.name},
      {"density_kg_m3", m.density_kg_m3},
      {"youngs_modulus_pa", JsonNumberOrNull(m.youngs_modulus_pa)},
      {"youngs_modulus_sigma_pa", JsonNumberOrNull(m.youngs_modulus_sigma_pa)},
      {"youngs_modulus_systematic_pa", JsonNumberOrNull(m.youngs_modulus_systematic_pa)},
      {"youngs_modulus_total_sigma_pa", JsonNumberOrNull(m.youngs_modulus_total_sigma_pa())},
      {"poisson_ratio", m.poisson_ratio},
      {"damping", JsonNumberOrNull(m.damping_s)},
      {"damping_sigma", JsonNumberOrNull(m.damping_sigma_s)},
      {"damping_systematic", JsonNumberOrNull(m.damping_systematic_s)},
      {"damping_total_sigma", JsonNumberOrNull(m.damping_total_sigma_s())},
      {"discretisation", DiscretisationJson(m.discretisation, {"youngs_modulus_pa", "damping_s"})},
      {"model", m.model},
      {"measure", m.measure},
      {"max_strain", m.max_strain},
      {"parameters", parameters},
      {"parameter_sigmas", sigmas},
      {"correlation", correlation},
      {"rmse", JsonNumberOrNull(m.rmse)},
      {"r2", JsonNumberOrNull(m.r2)},
      {"points", m.points},
      {"termination", m.termination},
      {"sources", sources},
      {"simulators",
       {{"fem", {{"youngs_modulus_pa", JsonNumberOrNull(m.youngs_modulus_pa)}, {"poisson_ratio", m.poisson_ratio},
                 {"damping_s", JsonNumberOrNull(m.damping_s)}}},
        {"pbd", pbd}}}};
  return json.dump(2) + "\n";
}

Material ReadMaterialFile(const std::string& path) { return ParseMaterialJson(ReadFileBytes(path), path); }

Material ParseMaterialJson(const std::string& text, const std::string& origin) {
  const Json json = ParseJsonText(text, origin);
  const JsonField root(json, origin);
  RequireFormat(root, "softlab.material/1", "material");
  Material m;
  m.name = root.StringOr("name", "");
  m.density_kg_m3 = root.NumberOr("density_kg_m3", NAN);
  m.poisson_ratio = root.NumberOr("poisson_ratio", NAN);
  m.damping_s = root.NumberOr("damping", NAN);
  m.youngs_modulus_pa = root.NumberOr("youngs_modulus_pa", NAN);
  m.youngs_modulus_sigma_pa = root.NumberOr("youngs_modulus_sigma_pa", NAN);
  m.damping_sigma_s = root.NumberOr("damping_sigma", NAN);
  // Unknown (NaN) where null or absent: a fit whose estimate was skipped,
  // or a file written before softlab made the estimate.
  m.youngs_modulus_systematic_pa = root.NumberOr("youngs_modulus_systematic_pa", NAN);
  m.damping_systematic_s = root.NumberOr("damping_systematic", NAN);
  if (m.youngs_modulus_systematic_pa < 0) root["youngs_modulus_systematic_pa"].Fail("must not be negative");
  if (m.damping_systematic_s < 0) root["damping_systematic"].Fail("must not be negative");
  // The parameters each simulator reads; the FEM block wins over the top level.
  if (root.Has("simulators")) {
    const JsonField sims = root["simulators"];
    if (sims.Has("fem")) {
      const JsonField fem = sims["fem"];
      m.youngs_modulus_pa = fem.NumberOr("youngs_modulus_pa", m.youngs_modulus_pa);
      m.poisson_ratio = fem.NumberOr("poisson_ratio", m.poisson_ratio);
      m.damping_s = fem.NumberOr("damping_s", m.damping_s);
    }
    if (sims.Has("pbd")) {
      const JsonField pbd = sims["pbd"];
      m.has_pbd = true;
      // The bridge's parameters and the solver settings they hold for.
      m.pbd_stiffness = pbd["stiffness"].PositiveNumber();
      if (m.pbd_stiffness > 1) pbd["stiffness"].Fail("must be in (0, 1]");
      m.pbd_damping_coefficient = pbd["damping_coefficient"].NonNegativeNumber();
      m.pbd_iterations = pbd["iterations"].Integer();
      if (m.pbd_iterations < 1) pbd["iterations"].Fail("must be at least 1");
      m.pbd_dt_s = pbd["dt_s"].PositiveNumber();
      m.pbd_resolution = pbd["resolution"].Integer();
      if (m.pbd_resolution < 1) pbd["resolution"].Fail("must be at least 1");
    }
  }
  if (!(m.youngs_modulus_pa > 0)) root.Fail("'youngs_modulus_pa' must be a positive number");
  if (!(m.density_kg_m3 > 0)) root.Fail("'density_kg_m3' must be a positive number");
  if (!(m.poisson_ratio > -1 && m.poisson_ratio < 0.5)) root.Fail("'poisson_ratio' must be in (-1, 0.5)");
  return m;
}

}  // namespace softlab
