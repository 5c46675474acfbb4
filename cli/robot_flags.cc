#include "robot_flags.h"

#include <dirent.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.h"
#include "softlab/calib/material_file.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/sha256.h"
#include "softlab/core/units.h"
#include "softlab/sim/reduced_file.h"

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
  c->add_option("--robot", robot,
                "robot: a name in data/robots/ (pneumatic, caterpillar) or a robot JSON file (lumped or soft)")
      ->capture_default_str();
  c->add_option("--material", material,
                "material.json from softlab calibrate: body masses from its density and joint springs "
                "from its E, nu and damping (default: the robot file's own material)");
  c->add_option("--dt", dt, "simulation step (s, ms); lumped robots: default 4 ms (softlab-rigid) or 0.5 ms (bullet); "
                "soft robots: 10 ms (softlab-fem), 1 ms (fem) or the material's pbd step (pbd); replay: the "
                "genome's, unless --model names another body")
      ->capture_default_str();
  c->add_option("--solver-iterations", solver_iterations,
                "lumped robots on --model bullet: constraint-solver iterations per step")
      ->capture_default_str();
  c->add_option("--settle", settle, "time at rest on the ground before the gait starts (s, ms)")
      ->capture_default_str();
  c->add_option("--warmup-periods", warmup_periods, "gait periods run before scoring starts")
      ->capture_default_str();
  c->add_option("--periods", periods, "scored gait periods (fitness = travel / periods)")->capture_default_str();
  const SoftGaitOptions soft;
  steps = soft.steps;
  c->add_option("--model", body_model,
                "lumped robots: softlab-rigid (softlab's rigid bodies in reduced coordinates, the default) or "
                "bullet (Bullet's rigid bodies); soft robots: softlab-fem (softlab's FEM body, the default), fem "
                "(Bullet's FEM), pbd (position-based, the material's pbd block) or reduced (a reduced body trained by "
                "softlab reduce, --reduced); replay: the genome's unless given");
  c->add_option("--steps", steps, "soft robots: scored steps (fitness = forward travel over them)")
      ->capture_default_str();
  fitness = SoftFitnessName(soft.fitness);
  c->add_option("--fitness", fitness,
                "soft robots: forward travel of the centre of mass (com) or of the leading edge (leading-edge), "
                "which also moves when the body shortens")
      ->capture_default_str();
  c->add_option("--pbd-iterations", pbd_iterations, "soft robots: position-solver iterations, 0 = the material's")
      ->capture_default_str();
  softlab_fem_tolerance = soft.sim.softlab_fem_tolerance;
  c->add_option("--softlab-fem-tolerance", softlab_fem_tolerance,
                "soft robots: softlab-fem's solver tolerance, relative to the displacement each step's forces make "
                "(replay: the genome's)")
      ->capture_default_str();
  c->add_option("--reduced", reduced,
                "soft robots on --model reduced: the reduced body's file from softlab reduce (replay: the genome's "
                "unless given)");
  c->add_option("--control-dt", control_dt,
                "soft robots: controller step (s, ms), a whole number of simulation steps (default: evolve uses the "
                "simulation step; replay the genome's)");
}

bool RobotFlags::IsSoft() const { return IsSoftRobotFile(ResolveRobotPath(robot)); }

namespace {

// The bulk properties of a material file over `base`; a material without
// fitted damping keeps the robot file's damping time.
RobotMaterial BulkMaterial(const Material& m, RobotMaterial base) {
  base.name = m.name;
  base.density_kg_m3 = m.density_kg_m3;
  base.youngs_modulus_pa = m.youngs_modulus_pa;
  base.poisson_ratio = m.poisson_ratio;
  if (std::isfinite(m.damping_s)) base.damping_s = m.damping_s;
  return base;
}

}  // namespace

SoftRobotModel RobotFlags::LoadSoftModel(std::string* material_name) const {
  SoftRobotModel model = ReadSoftRobotFile(ResolveRobotPath(robot));
  material_name->clear();
  if (material.empty()) return model;
  const Material m = ReadMaterialFile(material);
  SoftMaterial soft;
  soft.bulk = BulkMaterial(m, model.material.bulk);
  // The position-based body runs only with the material's own calibration.
  soft.has_pbd = m.has_pbd;
  soft.pbd_stiffness = m.pbd_stiffness;
  soft.pbd_damping = m.pbd_damping_coefficient;
  soft.pbd_iterations = m.pbd_iterations;
  soft.pbd_dt_s = m.pbd_dt_s;
  if (!soft.has_pbd && ParseSoftBodyKind(body_model) == SoftBodyKind::kPbd) {
    throw InputError(material + ": no simulators.pbd block, which --model pbd needs (calibrate with --sim pbd, "
                     "or use --model softlab-fem or fem)");
  }
  *material_name = m.name.empty() ? material : m.name;
  return WithSoftMaterial(model, soft);
}

SoftGaitOptions RobotFlags::ToSoftGaitOptions(const SoftGaitOptions& defaults) const {
  SoftGaitOptions o = defaults;
  auto given = [this](const char* flag) { return command_ && command_->count(flag) > 0; };
  if (given("--model")) {
    const SoftBodyKind body = ParseSoftBodyKind(body_model);
    // A step chosen for one body (a genome evolved with --dt) is not another's: Bullet's fem diverges at
    // softlab-fem's 10 ms. Another body starts from its own default step, the controller's step kept.
    if (body != o.sim.body) o.sim.dt_s = 0.0;
    o.sim.body = body;
  }
  if (given("--dt")) o.sim.dt_s = ParseQuantity(dt, Dimension::kTime, "--dt");
  if (given("--pbd-iterations")) o.sim.pbd_iterations = pbd_iterations;
  if (given("--softlab-fem-tolerance")) o.sim.softlab_fem_tolerance = softlab_fem_tolerance;
  if (given("--settle")) o.settle_s = ParseQuantity(settle, Dimension::kTime, "--settle");
  if (given("--steps")) o.steps = steps;
  if (given("--fitness")) {
    try {
      o.fitness = ParseSoftFitness(fitness);
    } catch (const InputError& e) {
      throw InputError(std::string("--fitness: ") + e.what());
    }
  }
  if (given("--control-dt")) o.control_dt_s = ParseQuantity(control_dt, Dimension::kTime, "--control-dt");
  for (const char* lumped : {"--solver-iterations", "--warmup-periods", "--periods"}) {
    if (given(lumped)) throw InputError(std::string(lumped) + " applies to lumped robots, not the soft robot '" + robot + "'");
  }
  std::string error;
  if (!o.IsValid(&error)) throw InputError(error);
  return o;
}

void RobotFlags::AttachReducedBody(const SoftRobotModel& model, SoftGaitOptions* o,
                                   const std::string& genome_path) const {
  const bool given = command_ && command_->count("--reduced") > 0;
  if (o->sim.body != SoftBodyKind::kReduced) {
    if (given) throw InputError("--reduced applies to --model reduced");
    return;
  }
  std::string path = reduced;
  if (!given) {
    if (o->reduced_file.empty()) throw InputError("--model reduced needs --reduced FILE (made by softlab reduce)");
    path = o->reduced_file;
    if (!FileExists(path) && !genome_path.empty()) {
      const std::string beside = BesideTable(genome_path, path.substr(path.find_last_of('/') + 1));
      if (FileExists(beside)) path = beside;
    }
  }
  const std::string bytes = ReadFileBytes(path);  // read once: parsed and hashed
  const ReducedFile file = ParseReducedJson(bytes, path, model);
  const std::string sha = Sha256Hex(bytes);
  if (!given && !o->reduced_sha256.empty() && sha != o->reduced_sha256) {
    std::cerr << "softlab: warning: " << path << ": the reduced body changed since " << genome_path << " was evolved\n";
  }
  o->sim.reduced = file.body;
  if (o->sim.dt_s == 0) o->sim.dt_s = file.training.dt_s;  // stored resolved, as the genome's step
  o->reduced_file = path;
  o->reduced_sha256 = sha;
}

double StepChange(double scored_m, double halved_m) {
  return (halved_m - scored_m) / std::max(std::abs(scored_m), 1e-12);
}

std::string StepCheckText(double scored_m, double halved_m, double step_s, const std::string& unit) {
  char line[256];
  std::snprintf(line, sizeof(line), "%+.4g %s at the %s ms step, %+.4g at %s ms (%+.1f%%)", scored_m * 1e3,
                unit.c_str(), FormatNumber(step_s * 1e3).c_str(), halved_m * 1e3,
                FormatNumber(step_s * 0.5e3).c_str(), 100 * StepChange(scored_m, halved_m));
  return line;
}

std::string Millimetres(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%+.3f", metres * 1e3);
  return text;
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
    model = WithMaterial(model, BulkMaterial(m, model.material));
    *material_name = m.name.empty() ? material : m.name;
  }
  return model;
}

GaitOptions RobotFlags::ToGaitOptions(const GaitOptions& defaults) const {
  GaitOptions o = defaults;
  auto given = [this](const char* flag) { return command_ && command_->count(flag) > 0; };
  if (given("--model")) {
    RobotEngine engine = RobotEngine::kBullet;
    try {
      engine = ParseRobotEngine(body_model);
    } catch (const InputError& e) {
      throw InputError(std::string("--model: ") + e.what());
    }
    // A step chosen for one engine is not the other's: another engine starts from its own default.
    if (engine != o.model) o.dt_s = DefaultGaitStep(engine);
    o.model = engine;
  }
  if (given("--dt")) o.dt_s = ParseQuantity(dt, Dimension::kTime, "--dt");
  if (given("--solver-iterations")) {
    if (o.model != RobotEngine::kBullet) throw InputError("--solver-iterations applies to --model bullet");
    o.solver_iterations = solver_iterations;
  }
  if (given("--settle")) o.settle_s = ParseQuantity(settle, Dimension::kTime, "--settle");
  if (given("--warmup-periods")) o.warmup_periods = warmup_periods;
  if (given("--periods")) o.periods = periods;
  for (const char* soft : {"--steps", "--fitness", "--pbd-iterations", "--control-dt"}) {
    if (given(soft)) throw InputError(std::string(soft) + " applies to soft robots, not the lumped robot '" + robot + "'");
  }
  std::string error;
  if (!o.IsValid(&error)) throw InputError(error);
  return o;
}

}  // namespace softlab
