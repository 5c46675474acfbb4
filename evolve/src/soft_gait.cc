#include "softlab/evolve/soft_gait.h"

#include <chrono>
#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

const char* SoftFitnessName(SoftFitness fitness) {
  return fitness == SoftFitness::kCentreOfMass ? "com" : "leading-edge";
}

SoftFitness ParseSoftFitness(const std::string& name) {
  for (SoftFitness f : {SoftFitness::kCentreOfMass, SoftFitness::kLeadingEdge}) {
    if (name == SoftFitnessName(f)) return f;
  }
  throw InputError("unknown fitness '" + name + "' (expected com or leading-edge)");
}

bool SoftGaitOptions::IsValid(std::string* error) const {
  if (!sim.IsValid(error)) return false;
  std::ostringstream why;
  if (steps < 1 || steps > 10000000) {
    why << "scored steps must be 1 to 1e7 (got " << steps << ")";
  } else if (!(settle_s >= 0) || !std::isfinite(settle_s)) {
    why << "settling time must be zero or positive (got " << settle_s << " s)";
  } else if (!(control_dt_s >= 0) || !std::isfinite(control_dt_s)) {
    why << "the controller step must be positive, or 0 for the simulation step (got " << control_dt_s << " s)";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

Json SoftGaitOptionsJson(const SoftGaitOptions& o) {
  Json json = {{"model", SoftBodyKindName(o.sim.body)},
          {"fitness", SoftFitnessName(o.fitness)},
          {"dt_s", o.sim.dt_s},
          {"pbd_iterations", o.sim.pbd_iterations},
          {"fem_tolerance", o.sim.fem_tolerance},
          {"softlab_fem_tolerance", o.sim.softlab_fem_tolerance},
          {"fem_iterations", o.sim.fem_iterations},
          {"max_speed_m_s", o.sim.max_speed_m_s},
          {"steps", o.steps},
          {"settle_s", o.settle_s},
          {"control_dt_s", o.control_dt_s}};
  if (o.sim.body == SoftBodyKind::kReduced) {
    json["reduced_file"] = o.reduced_file;
    json["reduced_sha256"] = o.reduced_sha256;
  }
  return json;
}

SoftGaitOptions ParseSoftGaitOptions(const JsonField& field) {
  SoftGaitOptions o;
  try {
    o.sim.body = ParseSoftBodyKind(field.StringOr("model", "pbd"));
  } catch (const InputError& e) {
    field["model"].Fail(e.what());
  }
  // Records written before the choice existed were scored on the leading edge.
  try {
    o.fitness = ParseSoftFitness(field.StringOr("fitness", SoftFitnessName(SoftFitness::kLeadingEdge)));
  } catch (const InputError& e) {
    field["fitness"].Fail(e.what());
  }
  o.sim.dt_s = field.NumberOr("dt_s", o.sim.dt_s);
  if (field.Has("pbd_iterations")) o.sim.pbd_iterations = field["pbd_iterations"].Integer();
  o.sim.fem_tolerance = field.NumberOr("fem_tolerance", o.sim.fem_tolerance);
  // Files written before the field was stored were solved at 1e-4.
  o.sim.softlab_fem_tolerance = field.NumberOr("softlab_fem_tolerance", 1e-4);
  if (field.Has("fem_iterations")) o.sim.fem_iterations = field["fem_iterations"].Integer();
  o.sim.max_speed_m_s = field.NumberOr("max_speed_m_s", o.sim.max_speed_m_s);
  if (field.Has("steps")) o.steps = field["steps"].Integer();
  o.settle_s = field.NumberOr("settle_s", o.settle_s);
  o.control_dt_s = field.NumberOr("control_dt_s", o.control_dt_s);
  if (o.sim.body == SoftBodyKind::kReduced) {
    o.reduced_file = field["reduced_file"].String();
    o.reduced_sha256 = field["reduced_sha256"].String();
  }
  std::string error;
  if (!o.IsValid(&error)) field.Fail(error);
  return o;
}

SnnOptions ModelSnnOptions(const SoftRobotModel& model) {
  return ParseSnnOptions(JsonField(model.controller, model.source_path, "/controller"));
}

namespace {

void CheckGroups(const SoftRobotModel& model, const SnnOptions& options) {
  for (const std::vector<int>& group : model.groups) {
    if (static_cast<int>(group.size()) != options.inputs) {
      throw InputError(model.source_path + ": muscle group '" + model.muscles[group[0]].group + "' has " +
                       std::to_string(group.size()) + " muscles; each network takes " +
                       std::to_string(options.inputs) + " inputs, one per muscle of its group");
    }
  }
}

}  // namespace

int ControllerGenes(const SoftRobotModel& model, const SnnOptions& o) {
  const size_t networks = o.shared_networks && !model.groups.empty() ? model.groups[0].size() : model.muscles.size();
  return GenesPerNetwork(o) * static_cast<int>(networks);
}

std::vector<GeneSpec> SnnGeneSpecs(const SoftRobotModel& model, const SnnOptions& o) {
  CheckGroups(model, o);
  std::vector<GeneSpec> specs;
  std::vector<int> named;  // the muscles whose networks hold genes
  if (o.shared_networks) {
    if (!model.groups.empty()) named = model.groups[0];
  } else {
    for (size_t m = 0; m < model.muscles.size(); ++m) named.push_back(static_cast<int>(m));
  }
  for (int index : named) {
    const SoftMuscle& muscle = model.muscles[index];
    for (int h = 0; h < o.hidden; ++h) {
      for (int i = 0; i < NetworkInputs(o); ++i) {
        specs.push_back({muscle.name + ".w" + std::to_string(h) + "_" + std::to_string(i), -o.weight_range,
                         o.weight_range, false});
      }
    }
    for (int h = 0; h < o.hidden; ++h) {
      specs.push_back({muscle.name + ".v" + std::to_string(h), -o.weight_range, o.weight_range, false});
    }
    if (o.evolve_thresholds) {
      for (int h = 0; h <= o.hidden; ++h) {
        specs.push_back({muscle.name + ".offset" + std::to_string(h), -o.offset_range, o.offset_range, false});
        specs.push_back({muscle.name + ".limit" + std::to_string(h), o.min_limit, o.max_limit, false});
      }
    }
  }
  return specs;
}

double ScaledMuscleLength(const SoftRobotModel& model, int muscle, double length_m) {
  const double rest = model.muscles[muscle].rest_length_m;
  const double strain = model.sma.strain;
  return (length_m - rest * (1.0 - strain)) / (rest * strain);
}

SoftController::SoftController(const SoftRobotModel& model, const SnnOptions& options,
                               const std::vector<double>& genes)
    : model_(model) {
  CheckGroups(model, options);
  const size_t per = GenesPerNetwork(options), expected = ControllerGenes(model, options);
  if (genes.size() != expected) {
    throw InputError("a controller genome of robot '" + model.name + "' has " + std::to_string(expected) + " genes (" +
                     std::to_string(per) + " for each of " + std::to_string(expected / per) +
                     (options.shared_networks ? " shared networks" : " muscles") + "), not " +
                     std::to_string(genes.size()));
  }
  inputs_.resize(model.muscles.size());
  group_of_.resize(model.muscles.size());
  std::vector<size_t> network_of(model.muscles.size());  // whose genes each muscle's network runs
  for (size_t g = 0; g < model.groups.size(); ++g) {
    for (size_t place = 0; place < model.groups[g].size(); ++place) {
      const int m = model.groups[g][place];
      network_of[m] = options.shared_networks ? place : m;
      group_of_[m] = static_cast<int>(g);
      inputs_[m].push_back(m);
      for (int other : model.groups[g]) {
        if (other != m) inputs_[m].push_back(other);
      }
    }
  }
  neighbour_inputs_ = options.neighbour_inputs;
  for (size_t m = 0; m < model.muscles.size(); ++m) {
    networks_.emplace_back(options, genes.data() + network_of[m] * per);
    duty_.emplace_back(options.window_steps, options.duty_threshold);
  }
  on_steps_.assign(model.muscles.size(), 0);
}

void SoftController::Step(SoftRobotWorld* world) {
  const int count = static_cast<int>(networks_.size());
  std::vector<double> scaled(count);
  for (int m = 0; m < count; ++m) scaled[m] = ScaledMuscleLength(model_, m, world->MuscleLength(m));
  // Past either end the missing neighbour reads 0: no signal, whatever its weight.
  const int groups = static_cast<int>(model_.groups.size());
  std::vector<double> group_mean(groups + 2, 0.0);
  for (int g = 0; neighbour_inputs_ && g < groups; ++g) {
    double sum = 0.0;
    for (int m : model_.groups[g]) sum += scaled[m];
    group_mean[g + 1] = sum / static_cast<double>(model_.groups[g].size());
  }
  std::vector<double> in;
  for (int m = 0; m < count; ++m) {
    in.clear();
    for (int source : inputs_[m]) in.push_back(scaled[source]);
    if (neighbour_inputs_) {
      in.push_back(group_mean[group_of_[m]]);      // the group behind (before it in the file)
      in.push_back(group_mean[group_of_[m] + 2]);  // the group ahead
    }
    const bool on = duty_[m].Push(networks_[m].Step(in.data()));
    world->SetMuscle(m, on);
    on_steps_[m] += on ? 1 : 0;
  }
  ++steps_;
}

std::vector<double> SoftController::OnFraction() const {
  std::vector<double> fraction;
  for (long on : on_steps_) fraction.push_back(steps_ > 0 ? static_cast<double>(on) / steps_ : 0.0);
  return fraction;
}

namespace {

// The run behind EvaluateSoftGait and TraceSoftGait; `sample(world)` is
// called at t = 0 and after every simulation step.
template <typename Sample>
SoftGaitResult RunSoftGait(const SoftRobotModel& model, const SnnOptions& snn, const std::vector<double>& genes,
                           const SoftGaitOptions& options, Sample sample) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  const auto start = std::chrono::steady_clock::now();
  SoftController controller(model, snn, genes);
  SoftRobotWorld world(model, options.sim);
  SoftGaitResult result;
  auto finish = [&](const std::string& failure) {
    result.failed = !failure.empty();
    result.failure = failure;
    result.simulated_s = world.time_s();
    result.on_fraction = controller.OnFraction();
    result.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (const FemTotals* totals = world.SolverTotals()) result.solver = *totals;
    return result;
  };
  result.dt_s = world.dt_s();
  result.control_dt_s = ControlStep(model, options);
  const long substeps = std::lround(result.control_dt_s / result.dt_s);
  sample(world);
  // Settle with the muscles cold.
  const long settle_steps = std::lround(options.settle_s / world.dt_s());
  for (long s = 0; s < settle_steps; ++s) {
    world.Step();
    sample(world);
    const std::string health = world.CheckHealth();
    if (!health.empty()) return finish("while settling: " + health);
  }
  const double edge0 = world.LeadingEdgeX();
  const Eigen::Vector3d com0 = world.CenterOfMass();
  for (int s = 0; s < options.steps; ++s) {
    controller.Step(&world);
    for (long k = 0; k < substeps; ++k) {
      world.Step();
      sample(world);
      const std::string health = world.CheckHealth();
      if (!health.empty()) return finish(health);
    }
  }
  result.travel_m = world.LeadingEdgeX() - edge0;
  const Eigen::Vector3d com = world.CenterOfMass();
  result.com_travel_m = com.x() - com0.x();
  result.fitness_m = options.fitness == SoftFitness::kCentreOfMass ? result.com_travel_m : result.travel_m;
  result.lateral_m = std::abs(com.y() - com0.y());
  return finish("");
}

}  // namespace

double ControlStep(const SoftRobotModel& model, const SoftGaitOptions& options) {
  const double dt = SoftStep(model, options.sim);
  if (options.control_dt_s == 0.0) return dt;
  if (!(dt > 0)) return options.control_dt_s;  // no pbd block: the world itself refuses to run
  const double ratio = options.control_dt_s / dt;
  if (!(std::lround(ratio) >= 1 && std::abs(ratio - std::lround(ratio)) < 1e-6)) {
    throw InputError("the controller step (" + FormatNumber(options.control_dt_s) +
                     " s) must be a whole number of simulation steps (" + FormatNumber(dt) + " s)");
  }
  return options.control_dt_s;
}

SoftGaitResult EvaluateSoftGait(const SoftRobotModel& model, const SnnOptions& snn, const std::vector<double>& genes,
                                const SoftGaitOptions& options) {
  return RunSoftGait(model, snn, genes, options, [](const SoftRobotWorld&) {});
}

SoftGaitTrace TraceSoftGait(const SoftRobotModel& model, const SnnOptions& snn, const std::vector<double>& genes,
                            const SoftGaitOptions& options, double sample_rate_hz) {
  if (!(sample_rate_hz > 0)) throw InputError("the sample rate must be positive, not " + FormatNumber(sample_rate_hz));
  SoftGaitTrace trace;
  double next_sample_s = 0.0;
  trace.result = RunSoftGait(model, snn, genes, options, [&](const SoftRobotWorld& world) {
    if (world.time_s() + 1e-9 < next_sample_s) return;
    trace.samples.Add(model, world);
    next_sample_s = trace.samples.time_s.size() / sample_rate_hz;
  });
  return trace;
}

Evaluator SoftGaitEvaluator(const SoftRobotModel& model, const SnnOptions& snn, const SoftGaitOptions& options) {
  return [&model, snn, options](const std::vector<double>& genes) {
    const SoftGaitResult r = EvaluateSoftGait(model, snn, genes, options);
    Evaluation e;
    e.fitness = r.fitness_m;
    e.failed = r.failed;
    e.failure = r.failure;
    return e;
  };
}

HandWiredController RelayController(const SoftRobotModel& model, bool head_first) {
  HandWiredController c;
  c.options = ModelSnnOptions(model);
  c.options.neighbour_inputs = true;
  c.options.evolve_thresholds = true;
  c.options.shared_networks = false;
  const SnnOptions& o = c.options;
  const int per = GenesPerNetwork(o);
  CheckGroups(model, o);
  c.genes.assign(ControllerGenes(model, o), 0.0);
  const int groups = static_cast<int>(model.groups.size());
  const int pacemaker = head_first ? groups - 1 : 0;
  for (int g = 0; g < groups; ++g) {
    for (int m : model.groups[g]) {
      const NetworkGenes<double> layout = NetworkGeneLayout(o, c.genes.data() + m * per);
      double *w = layout.input_weights, *v = layout.output_weights, *thresholds = layout.thresholds;
      for (int h = 0; h <= o.hidden; ++h) thresholds[2 * h + 1] = 1.0;  // idle nodes never fire
      v[0] = 1.0;
      thresholds[2 * o.hidden + 1] = 0.5;
      const bool leads = g == pacemaker;
      for (int i = 0; i < o.inputs; ++i) w[i] = leads ? 0.3 : 0.25;
      if (!leads) w[o.inputs + (head_first ? 1 : 0)] = -1.0;  // the gap ahead (head first) or behind
      thresholds[0] = leads ? -0.5 : 0.0;
      thresholds[1] = 0.1;
    }
  }
  return c;
}

Json SoftGenomeJson(const SoftRobotModel& model, const std::string& material, const SnnOptions& snn,
                    const SoftGaitOptions& options, const std::vector<double>& genes) {
  Json muscles = Json::array();
  for (const SoftMuscle& muscle : model.muscles) muscles.push_back(muscle.name);
  return {{"format", "softlab.snn_genome/1"},
          {"robot", model.name},
          {"robot_sha256", model.source_sha256},
          {"mesh_sha256", model.mesh_sha256},
          {"material", material},
          {"controller", SnnOptionsJson(snn)},
          {"muscles", muscles},
          {"evaluation", SoftGaitOptionsJson(options)},
          {"fitness_unit", options.fitness == SoftFitness::kCentreOfMass ? "m of centre-of-mass travel"
                                                                         : "m of leading-edge travel"},
          {"genes", genes}};
}

SoftGenomeRecord ReadSoftGenomeFile(const std::string& path, const SoftRobotModel& model, int entry) {
  return ParseSoftGenomeJson(ReadFileBytes(path), path, model, entry);
}

SoftGenomeRecord ParseSoftGenomeJson(const std::string& text, const std::string& origin, const SoftRobotModel& model,
                                     int entry) {
  SoftGenomeRecord genome;
  VisitGenomeEntry(text, origin, entry, [&](const JsonField& record) {
    RequireFormat(record, "softlab.snn_genome/1", "controller genome");
    genome.robot = record["robot"].String();
    if (genome.robot != model.name) {
      record["robot"].Fail("the controller was evolved for robot '" + genome.robot + "', not '" + model.name + "'");
    }
    genome.robot_sha256 = record.StringOr("robot_sha256", "");
    genome.material = record.StringOr("material", "");
    genome.controller = ParseSnnOptions(record["controller"]);
    genome.evaluation = ParseSoftGaitOptions(record["evaluation"]);
    const JsonField genes = record["genes"];
    const size_t expected = ControllerGenes(model, genome.controller);
    if (genes.size() != expected) {
      genes.Fail("has " + std::to_string(genes.size()) + " genes; robot '" + model.name + "' with this controller needs " +
                 std::to_string(expected));
    }
    genome.genes = genes.Numbers(expected);
    genome.fitness = record.NumberOr("fitness", 0.0);
    genome.generation = record.Has("generation") ? record["generation"].Integer() : 0;
    genome.rank = record.Has("rank") ? record["rank"].Integer() : 0;
  });
  return genome;
}

}  // namespace softlab
