#include "softlab/sim/reduced_file.h"

#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/sha256.h"
#include "softlab/sim/soft_world.h"

namespace softlab {
namespace {

constexpr char kFormat[] = "softlab.reduced/1";

std::string Short(const std::string& sha) { return sha.substr(0, 12); }

}  // namespace

std::string SoftMaterialSha256(const SoftRobotModel& model) {
  const RobotMaterial& m = model.material.bulk;
  const Json values = {{"density_kg_m3", m.density_kg_m3},
                       {"youngs_modulus_pa", m.youngs_modulus_pa},
                       {"poisson_ratio", m.poisson_ratio},
                       {"damping_s", m.damping_s}};
  return Sha256Hex(values.dump());
}

Json ReducedFileJson(const ReducedFile& f) {
  const ReducedBodyModel& body = *f.body;
  const ReductionOptions& t = f.training;
  const ReducedBodyOptions& b = body.options;
  Json failures = Json::array();
  for (const std::string& failure : f.report.failures) failures.push_back(failure);
  Json json = {{"format", kFormat},
               {"robot", f.robot},
               {"robot_sha256", f.robot_sha256},
               {"mesh_sha256", f.mesh_sha256},
               {"material", f.material},
               {"material_sha256", f.material_sha256},
               {"training",
                {{"runs", f.runs},
                 {"seconds", t.seconds},
                 {"dt_s", t.dt_s},
                 {"stride", t.stride},
                 {"seed", t.seed},
                 {"modes", t.modes},
                 {"ground_modes", t.ground_modes},
                 {"cubature_tolerance", t.cubature_tolerance},
                 {"max_elements", t.max_elements},
                 {"max_cubature_shapes", t.max_cubature_shapes}}},
               {"report",
                {{"snapshots", f.report.snapshots},
                 {"energy_captured", f.report.energy_captured},
                 {"ground_modes", f.report.ground_modes},
                 {"cubature_elements", f.report.elements},
                 {"cubature_error", f.report.cubature_error},
                 {"seconds", f.report.seconds},
                 {"failures", failures}}},
               {"body",
                {{"contact_stiffness_n_m", b.contact_stiffness_n_m},
                 {"friction_velocity_m_s", b.friction_velocity_m_s},
                 {"tolerance", b.tolerance},
                 {"max_iterations", b.max_iterations},
                 {"friction_passes", b.friction_passes}}}};
  if (f.has_check) {
    const ReducedComparison& c = f.check;
    json["check"] = {{"activity", "wave of 0.35 s phases, tail to head"},
                     {"seconds", c.seconds},
                     {"marker_rms_m", c.marker_rms_m},
                     {"marker_max_m", c.marker_max_m},
                     {"lead_travel_full_m", c.lead_full_m},
                     {"lead_travel_reduced_m", c.lead_reduced_m},
                     {"com_travel_full_m", c.com_full_m},
                     {"com_travel_reduced_m", c.com_reduced_m},
                     {"full_steps_per_s", c.full_steps_per_s},
                     {"reduced_steps_per_s", c.reduced_steps_per_s},
                     {"failure", c.failure}};
  }
  json["nodes"] = body.full->num_nodes;
  json["num_modes"] = body.num_modes();
  // Mode by mode, each node-major (x, y, z of node 0, then node 1, ...).
  std::vector<double> modes(body.modes.data(), body.modes.data() + body.modes.size());
  json["modes"] = modes;
  json["cubature"] = {{"elements", body.cubature.elements},
                      {"weights", body.cubature.weights},
                      {"training_error", body.cubature.training_error}};
  return json;
}

void WriteReducedFile(const std::string& path, const ReducedFile& file) {
  WriteFileAtomic(path, ReducedFileJson(file).dump() + "\n");
}

ReducedFile ReadReducedFile(const std::string& path, const SoftRobotModel& model) {
  return ParseReducedJson(ReadFileBytes(path), path, model);
}

ReducedFile ParseReducedJson(const std::string& text, const std::string& path, const SoftRobotModel& model) {
  const Json json = ParseJsonText(text, path);
  const JsonField root(json, path);
  RequireFormat(root, kFormat, "reduced body");
  ReducedFile f;
  f.robot = root["robot"].String();
  f.robot_sha256 = root.StringOr("robot_sha256", "");
  f.mesh_sha256 = root["mesh_sha256"].String();
  f.material = root.StringOr("material", "");
  f.material_sha256 = root["material_sha256"].String();
  if (f.mesh_sha256 != model.mesh_sha256) {
    root["mesh_sha256"].Fail("made from the mesh " + Short(f.mesh_sha256) + "..., not robot '" + model.name +
                             "'s mesh " + Short(model.mesh_sha256) + "... (" + model.mesh_path +
                             "): make it again with softlab reduce");
  }
  const std::string material = SoftMaterialSha256(model);
  if (f.material_sha256 != material) {
    root["material_sha256"].Fail("made for another material than robot '" + model.name + "'s '" +
                                 model.material.bulk.name + "' (E " +
                                 FormatNumber(model.material.bulk.youngs_modulus_pa) +
                                 " Pa): make it again with softlab reduce and the same --material");
  }
  const int nodes = root["nodes"].Integer();
  if (nodes != model.num_nodes()) {
    root["nodes"].Fail(std::to_string(nodes) + " nodes, but the robot's mesh has " + std::to_string(model.num_nodes()));
  }
  const JsonField t = root["training"];
  f.runs = t["runs"].Integer();
  f.training.seconds = t["seconds"].PositiveNumber();
  f.training.dt_s = t["dt_s"].PositiveNumber();
  f.training.stride = t["stride"].Integer();
  f.training.seed = static_cast<uint64_t>(t["seed"].Count());
  f.training.modes = t["modes"].Integer();
  f.training.ground_modes = t.Has("ground_modes") ? t["ground_modes"].Integer() : 0;
  f.training.cubature_tolerance = t["cubature_tolerance"].PositiveNumber();
  f.training.max_elements = t["max_elements"].Integer();
  f.training.max_cubature_shapes = t["max_cubature_shapes"].Integer();
  const JsonField r = root["report"];
  f.report.runs = f.runs;
  f.report.snapshots = r["snapshots"].Integer();
  f.report.energy_captured = r["energy_captured"].Number();
  f.report.ground_modes = r.Has("ground_modes") ? r["ground_modes"].Integer() : 0;
  f.report.elements = r["cubature_elements"].Integer();
  f.report.cubature_error = r["cubature_error"].Number();
  f.report.seconds = r["seconds"].Number();
  const JsonField failures = r["failures"];
  for (size_t i = 0; i < failures.size(); ++i) f.report.failures.push_back(failures.At(i).String());
  const JsonField b = root["body"];
  ReducedBodyOptions& o = f.training.body;
  o.contact_stiffness_n_m = b["contact_stiffness_n_m"].NonNegativeNumber();
  o.friction_velocity_m_s = b["friction_velocity_m_s"].PositiveNumber();
  o.tolerance = b["tolerance"].PositiveNumber();
  o.max_iterations = b["max_iterations"].Integer();
  o.friction_passes = b["friction_passes"].Integer();
  if (root.Has("check")) {
    const JsonField c = root["check"];
    f.has_check = true;
    f.check.seconds = c["seconds"].Number();
    f.check.marker_rms_m = c["marker_rms_m"].Number();
    f.check.marker_max_m = c["marker_max_m"].Number();
    f.check.lead_full_m = c["lead_travel_full_m"].Number();
    f.check.lead_reduced_m = c["lead_travel_reduced_m"].Number();
    f.check.com_full_m = c["com_travel_full_m"].Number();
    f.check.com_reduced_m = c["com_travel_reduced_m"].Number();
    f.check.full_steps_per_s = c["full_steps_per_s"].Number();
    f.check.reduced_steps_per_s = c["reduced_steps_per_s"].Number();
    f.check.failure = c.StringOr("failure", "");
  }
  const int k = root["num_modes"].Integer();
  if (k < 1) root["num_modes"].Fail("at least one mode is needed");
  const std::vector<double> values = root["modes"].Numbers(static_cast<size_t>(3) * nodes * k);
  const Eigen::MatrixXd modes = Eigen::Map<const Eigen::MatrixXd>(values.data(), 3 * nodes, k);
  const JsonField cubature = root["cubature"];
  const size_t elements = cubature["elements"].size();
  Cubature c;
  c.weights = cubature["weights"].Numbers(elements);
  for (size_t j = 0; j < elements; ++j) {
    const int e = cubature["elements"].At(j).Integer();
    if (e < 0 || e >= static_cast<int>(model.mesh.T.rows())) {
      cubature["elements"].At(j).Fail("no tet " + std::to_string(e) + " in a mesh of " +
                                      std::to_string(model.mesh.T.rows()));
    }
    c.elements.push_back(e);
  }
  c.training_error = cubature["training_error"].Number();
  std::string error;
  if (!f.training.IsValid(&error)) t.Fail(error);
  try {
    f.body = MakeReducedBodyModel(SoftFemBodyModel(model, f.training.dt_s, SoftSimOptions().softlab_fem_tolerance),
                                  modes, c, o);
  } catch (const InputError& e) {
    root.Fail(e.what());
  }
  return f;
}

}  // namespace softlab
