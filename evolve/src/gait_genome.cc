#include "softlab/evolve/gait_genome.h"

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

GenomeRecord ParseGenome(const JsonField& record, const RobotModel& model) {
  RequireFormat(record, "softlab.genome/1", "genome");
  GenomeRecord genome;
  genome.robot = record["robot"].String();
  if (genome.robot != model.name) {
    record["robot"].Fail("the gait was evolved for robot '" + genome.robot + "', not '" + model.name + "'");
  }
  genome.robot_sha256 = record.StringOr("robot_sha256", "");
  genome.material = record.StringOr("material", "");
  const JsonField gait = record["gait"];
  genome.gait.period_s = gait["period_s"].PositiveNumber();
  const JsonField actuators = gait["actuators"];
  if (actuators.size() != model.actuators.size()) {
    actuators.Fail("switches " + std::to_string(actuators.size()) + " actuators; robot '" + model.name + "' has " +
                   std::to_string(model.actuators.size()));
  }
  for (size_t i = 0; i < actuators.size(); ++i) {
    const JsonField actuator = actuators.At(i);
    const std::string name = actuator["name"].String();
    if (name != model.actuators[i].name) {
      actuator["name"].Fail("expected actuator '" + model.actuators[i].name + "', found '" + name + "'");
    }
    genome.gait.on_fraction.push_back(actuator["on"].Number());
    genome.gait.off_fraction.push_back(actuator["off"].Number());
  }
  try {
    CheckGait(model, genome.gait);
  } catch (const InputError& e) {
    gait.Fail(e.what());
  }
  if (record.Has("evaluation")) genome.evaluation = ParseGaitOptions(record["evaluation"]);
  genome.fitness = record.NumberOr("fitness", 0.0);
  genome.generation = record.Has("generation") ? record["generation"].Integer() : 0;
  genome.rank = record.Has("rank") ? record["rank"].Integer() : 0;
  return genome;
}

}  // namespace

std::vector<GeneSpec> GaitGeneSpecs(const RobotModel& model, double min_period_s, double max_period_s) {
  if (!(min_period_s > 0 && max_period_s > min_period_s)) {
    throw InputError("the period range must be 0 < min < max, not " + FormatNumber(min_period_s) + " s to " +
                     FormatNumber(max_period_s) + " s");
  }
  std::vector<GeneSpec> specs{{"period_s", min_period_s, max_period_s, false}};
  for (const RobotActuator& actuator : model.actuators) {
    specs.push_back({actuator.name + ".on", 0.0, 1.0, true});
    specs.push_back({actuator.name + ".off", 0.0, 1.0, true});
  }
  return specs;
}

Gait GenesToGait(const RobotModel& model, const std::vector<double>& genes) {
  const size_t expected = 1 + 2 * model.actuators.size();
  if (genes.size() != expected) {
    throw InputError("a gait genome of robot '" + model.name + "' has " + std::to_string(expected) +
                     " genes, not " + std::to_string(genes.size()));
  }
  Gait gait;
  gait.period_s = genes[0];
  for (size_t i = 0; i < model.actuators.size(); ++i) {
    gait.on_fraction.push_back(genes[1 + 2 * i]);
    gait.off_fraction.push_back(genes[2 + 2 * i]);
  }
  return gait;
}

std::vector<double> GaitToGenes(const Gait& gait) {
  std::vector<double> genes{gait.period_s};
  for (size_t i = 0; i < gait.on_fraction.size(); ++i) {
    genes.push_back(gait.on_fraction[i]);
    genes.push_back(gait.off_fraction[i]);
  }
  return genes;
}

Evaluator GaitEvaluator(const RobotModel& model, const GaitOptions& options) {
  return [&model, options](const std::vector<double>& genes) {
    const GaitResult result = EvaluateGait(model, GenesToGait(model, genes), options);
    return Evaluation{result.distance_per_period_m, result.failed, result.failure};
  };
}

Json GaitOptionsJson(const GaitOptions& o) {
  Json json = {{"dt_s", o.dt_s},
          {"solver_iterations", o.solver_iterations},
          {"settle_s", o.settle_s},
          {"warmup_periods", o.warmup_periods},
          {"periods", o.periods},
          {"max_speed_m_s", o.max_speed_m_s},
          {"max_joint_error_m", o.max_joint_error_m}};
  // Written only for softlab-rigid: files and checkpoints from before it ran on Bullet.
  if (o.model != RobotEngine::kBullet) json["model"] = RobotEngineName(o.model);
  return json;
}

GaitOptions ParseGaitOptions(const JsonField& field) {
  GaitOptions o;
  o.model = RobotEngine::kBullet;
  if (field.Has("model")) {
    try {
      o.model = ParseRobotEngine(field["model"].String());
    } catch (const InputError& e) {
      field["model"].Fail(e.what());
    }
  }
  o.dt_s = field["dt_s"].PositiveNumber();
  o.solver_iterations = field["solver_iterations"].Integer();
  o.settle_s = field["settle_s"].NonNegativeNumber();
  o.warmup_periods = field["warmup_periods"].Integer();
  o.periods = field["periods"].Integer();
  o.max_speed_m_s = field["max_speed_m_s"].PositiveNumber();
  o.max_joint_error_m = field["max_joint_error_m"].PositiveNumber();
  std::string error;
  if (!o.IsValid(&error)) field.Fail(error);
  return o;
}

Json GenomeJson(const RobotModel& model, const std::string& material, const Gait& gait, const GaitOptions& options) {
  Json actuators = Json::array();
  for (size_t i = 0; i < model.actuators.size(); ++i) {
    actuators.push_back({{"name", model.actuators[i].name}, {"on", gait.on_fraction[i]}, {"off", gait.off_fraction[i]}});
  }
  return {{"format", "softlab.genome/1"},
          {"robot", model.name},
          {"robot_sha256", model.source_sha256},
          {"material", material},
          {"gait", {{"period_s", gait.period_s}, {"actuators", actuators}}},
          {"genes", GaitToGenes(gait)},
          {"fitness_unit", "m per period"},
          {"evaluation", GaitOptionsJson(options)}};
}

GenomeRecord ReadGenomeFile(const std::string& path, const RobotModel& model, int entry) {
  return ParseGenomeJson(ReadFileBytes(path), path, model, entry);
}

GenomeRecord ParseGenomeJson(const std::string& text, const std::string& origin, const RobotModel& model, int entry) {
  GenomeRecord genome;
  VisitGenomeEntry(text, origin, entry, [&](const JsonField& record) { genome = ParseGenome(record, model); });
  return genome;
}

int CountGenomes(const std::string& path) {
  const Json json = ParseJsonText(ReadFileBytes(path), path);
  const JsonField root(json, path);
  if (root.Has("format") && root.json()["format"] == "softlab.hall_of_fame/1") {
    return static_cast<int>(root["entries"].size());
  }
  return 1;
}

}  // namespace softlab
