#include "robot_flags.h"

#include <dirent.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "softlab/calib/material_file.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/units.h"

#ifndef SOFTLAB_DATA_DIR
#define SOFTLAB_DATA_DIR "data"
#endif

namespace softlab {

void RobotFlags::Register(CLI::App* c) {
  command_ = c;
  // The shown defaults are GaitOptions' own.
  const GaitOptions defaults;
  dt = FormatNumber(defaults.dt_s * 1e3) + "ms";
  solver_iterations = defaults.solver_iterations;
  settle = FormatNumber(defaults.settle_s) + "s";
  warmup_periods = defaults.warmup_periods;
  periods = defaults.periods;
  c->add_option("--robot", robot, "robot: a name in data/robots/ (pneumatic) or a robot JSON file")
      ->capture_default_str();
  c->add_option("--material", material,
                "material.json from softlab calibrate: body masses from its density and joint springs "
                "from its E, nu and damping (default: the robot file's own material)");
  c->add_option("--dt", dt, "simulation step (s, ms)")->capture_default_str();
  c->add_option("--solver-iterations", solver_iterations, "constraint-solver iterations per step")
      ->capture_default_str();
  c->add_option("--settle", settle, "time at rest on the ground before the gait starts (s, ms)")
      ->capture_default_str();
  c->add_option("--warmup-periods", warmup_periods, "gait periods run before scoring starts")
      ->capture_default_str();
  c->add_option("--periods", periods, "scored gait periods (fitness = travel / periods)")->capture_default_str();
}

std::string ResolveRobotPath(const std::string& name_or_path) {
  if (std::ifstream(name_or_path).good() && name_or_path.find('/') != std::string::npos) return name_or_path;
  const std::string folder = JoinPath(SOFTLAB_DATA_DIR, "robots");
  const std::string bundled = JoinPath(folder, name_or_path + ".json");
  if (std::ifstream(bundled).good()) return bundled;
  if (std::ifstream(name_or_path).good()) return name_or_path;
  std::vector<std::string> names;
  if (DIR* dir = opendir(folder.c_str())) {
    while (dirent* entry = readdir(dir)) {
      const std::string file = entry->d_name;
      if (file.size() > 5 && file.substr(file.size() - 5) == ".json") names.push_back(file.substr(0, file.size() - 5));
    }
    closedir(dir);
  }
  std::sort(names.begin(), names.end());
  std::string list;
  for (const std::string& name : names) list += (list.empty() ? "" : ", ") + name;
  throw InputError("--robot: no robot file or bundled robot '" + name_or_path + "' (bundled: " + list + ")");
}

RobotModel RobotFlags::LoadModel(std::string* material_name) const {
  RobotModel model = ReadRobotFile(ResolveRobotPath(robot));
  material_name->clear();
  if (!material.empty()) {
    const Material m = ReadMaterialFile(material);
    RobotMaterial robot_material = model.material;
    robot_material.name = m.name;
    robot_material.density_kg_m3 = m.density_kg_m3;
    robot_material.youngs_modulus_pa = m.youngs_modulus_pa;
    robot_material.poisson_ratio = m.poisson_ratio;
    // A material without fitted damping keeps the robot file's damping time.
    if (std::isfinite(m.damping_s)) robot_material.damping_s = m.damping_s;
    model = WithMaterial(model, robot_material);
    *material_name = m.name.empty() ? material : m.name;
  }
  return model;
}

GaitOptions RobotFlags::ToGaitOptions(const GaitOptions& defaults) const {
  GaitOptions o = defaults;
  auto given = [this](const char* flag) { return command_ && command_->count(flag) > 0; };
  if (given("--dt")) o.dt_s = ParseQuantity(dt, Dimension::kTime, "--dt");
  if (given("--solver-iterations")) o.solver_iterations = solver_iterations;
  if (given("--settle")) o.settle_s = ParseQuantity(settle, Dimension::kTime, "--settle");
  if (given("--warmup-periods")) o.warmup_periods = warmup_periods;
  if (given("--periods")) o.periods = periods;
  std::string error;
  if (!o.IsValid(&error)) throw InputError(error);
  return o;
}

}  // namespace softlab
