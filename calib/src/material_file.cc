#include "softlab/calib/material_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

using Json = nlohmann::ordered_json;

Json Number(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

double NumberOr(const Json& json, const char* key, double fallback) {
  if (!json.contains(key) || json[key].is_null()) return fallback;
  if (!json[key].is_number()) throw InputError(std::string("'") + key + "' must be a number");
  return json[key].get<double>();
}

}  // namespace

std::string MaterialJson(const Material& m) {
  Json parameters = Json::object(), sigmas = Json::object();
  for (size_t i = 0; i < m.parameter_names.size(); ++i) {
    parameters[m.parameter_names[i]] = Number(m.parameters[i]);
    sigmas[m.parameter_names[i]] = Number(m.parameter_sigmas[i]);
  }
  Json correlation = Json::array();
  for (const auto& row : m.correlation) {
    Json json_row = Json::array();
    for (double value : row) json_row.push_back(Number(value));
    correlation.push_back(json_row);
  }
  Json sources = Json::array();
  for (const MaterialSource& s : m.sources) sources.push_back({{"path", s.path}, {"sha256", s.sha256}});
  Json pbd = nullptr;
  if (m.has_pbd) {
    pbd = {{"stiffness", m.pbd_stiffness}, {"damping_coefficient", m.pbd_damping_coefficient},
           {"iterations", m.pbd_iterations}, {"dt_s", m.pbd_dt_s}, {"resolution", m.pbd_resolution}};
  }
  const Json json = {
      {"format", "softlab.material/1"},
      {"name", m.name},
      {"density_kg_m3", m.density_kg_m3},
      {"youngs_modulus_pa", Number(m.youngs_modulus_pa)},
      {"youngs_modulus_sigma_pa", Number(m.youngs_modulus_sigma_pa)},
      {"poisson_ratio", m.poisson_ratio},
      {"damping", Number(m.damping_s)},
      {"damping_sigma", Number(m.damping_sigma_s)},
      {"model", m.model},
      {"measure", m.measure},
      {"max_strain", m.max_strain},
      {"parameters", parameters},
      {"parameter_sigmas", sigmas},
      {"correlation", correlation},
      {"rmse", Number(m.rmse)},
      {"r2", Number(m.r2)},
      {"points", m.points},
      {"termination", m.termination},
      {"sources", sources},
      {"simulators",
       {{"fem", {{"youngs_modulus_pa", Number(m.youngs_modulus_pa)}, {"poisson_ratio", m.poisson_ratio},
                 {"damping_s", Number(m.damping_s)}}},
        {"pbd", pbd}}}};
  return json.dump(2) + "\n";
}

Material ReadMaterialFile(const std::string& path) {
  const std::string text = ReadFileBytes(path);
  Json json;
  try {
    json = Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
  try {
    if (!json.is_object() || json.value("format", "") != "softlab.material/1") {
      throw InputError("not a softlab material file (\"format\" must be \"softlab.material/1\")");
    }
    Material m;
    m.name = json.value("name", "");
    m.density_kg_m3 = NumberOr(json, "density_kg_m3", NAN);
    m.poisson_ratio = NumberOr(json, "poisson_ratio", NAN);
    m.damping_s = NumberOr(json, "damping", NAN);
    m.youngs_modulus_pa = NumberOr(json, "youngs_modulus_pa", NAN);
    m.youngs_modulus_sigma_pa = NumberOr(json, "youngs_modulus_sigma_pa", NAN);
    m.damping_sigma_s = NumberOr(json, "damping_sigma", NAN);
    if (json.contains("simulators") && json["simulators"].is_object()) {
      const Json& sims = json["simulators"];
      if (sims.contains("fem") && sims["fem"].is_object()) {
        m.youngs_modulus_pa = NumberOr(sims["fem"], "youngs_modulus_pa", m.youngs_modulus_pa);
        m.poisson_ratio = NumberOr(sims["fem"], "poisson_ratio", m.poisson_ratio);
        m.damping_s = NumberOr(sims["fem"], "damping_s", m.damping_s);
      }
      if (sims.contains("pbd") && sims["pbd"].is_object()) {
        const Json& pbd = sims["pbd"];
        m.has_pbd = true;
        m.pbd_stiffness = NumberOr(pbd, "stiffness", NAN);
        m.pbd_damping_coefficient = NumberOr(pbd, "damping_coefficient", NAN);
        m.pbd_iterations = static_cast<int>(NumberOr(pbd, "iterations", 0));
        m.pbd_dt_s = NumberOr(pbd, "dt_s", NAN);
        m.pbd_resolution = static_cast<int>(NumberOr(pbd, "resolution", 0));
      }
    }
    if (!(m.youngs_modulus_pa > 0)) throw InputError("'youngs_modulus_pa' must be a positive number");
    if (!(m.density_kg_m3 > 0)) throw InputError("'density_kg_m3' must be a positive number");
    if (!(m.poisson_ratio > -1 && m.poisson_ratio < 0.5)) throw InputError("'poisson_ratio' must be in (-1, 0.5)");
    return m;
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": " + e.what());
  }
}

}  // namespace softlab
