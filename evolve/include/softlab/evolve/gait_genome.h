#pragma once
// The genome of an open-loop gait and its files. Genes: the period (s,
// bounded) and, per actuator, the on and off fractions of the period
// (periodic in [0, 1)). best.json and each hall_of_fame.json entry
// ("format": "softlab.genome/1") name the robot, the gait by actuator name,
// the fitness and how it was scored, so replay and period-sweep reproduce it.

#include <string>
#include <vector>

#include "softlab/core/json.h"
#include "softlab/evolve/evolution.h"
#include "softlab/evolve/genetic_algorithm.h"
#include "softlab/sim/gait.h"
#include "softlab/sim/robot.h"

namespace softlab {

/// Genes: [period_s, on_1, off_1, ..., on_n, off_n] for the n actuators.
std::vector<GeneSpec> GaitGeneSpecs(const RobotModel& model, double min_period_s, double max_period_s);

/// InputError unless genes has 1 + 2 #actuators entries.
Gait GenesToGait(const RobotModel& model, const std::vector<double>& genes);
std::vector<double> GaitToGenes(const Gait& gait);

/// The GA's fitness of a gait genome: distance per period under `options`.
/// Holds `model` by reference: it must outlive the evaluator.
Evaluator GaitEvaluator(const RobotModel& model, const GaitOptions& options);

/// The options a fitness was computed with, as stored in genome files and checkpoints.
Json GaitOptionsJson(const GaitOptions& options);
GaitOptions ParseGaitOptions(const JsonField& field);

/// A genome record without fitness: format, robot, robot_sha256, material, gait, genes, evaluation.
Json GenomeJson(const RobotModel& model, const std::string& material, const Gait& gait, const GaitOptions& options);

struct GenomeRecord {
  std::string robot;
  std::string robot_sha256;
  std::string material;
  Gait gait;
  GaitOptions evaluation;
  double fitness{0.0};
  int generation{0};
  int rank{0};
};

/// Reads best.json (a genome) or one entry of hall_of_fame.json (`entry` is
/// 0-based; a genome file has only entry 0). InputError "path: /pointer: what"
/// when the file is malformed, names another robot, or does not switch
/// exactly the robot's actuators.
GenomeRecord ReadGenomeFile(const std::string& path, const RobotModel& model, int entry = 0);

/// ReadGenomeFile on text already in memory; `origin` names it in errors.
GenomeRecord ParseGenomeJson(const std::string& text, const std::string& origin, const RobotModel& model,
                             int entry = 0);

/// Number of genomes in a genome (1) or hall-of-fame file.
int CountGenomes(const std::string& path);

}  // namespace softlab
