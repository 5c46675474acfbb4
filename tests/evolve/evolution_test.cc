// The genetic algorithm: its operators, determinism across thread counts,
// resume and extension equal to an uninterrupted run, and its run folder.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "common/temp_folder.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/evolve/evolution.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/genetic_algorithm.h"
#include "softlab/core/random.h"

namespace softlab {
namespace {

using softlab::testing::MakeTempFolder;
using softlab::testing::ReadText;

TEST(RandomTest, SameSeedSameStreamAndStateRoundTrips) {
  Random a(7), b(7), c(8);
  EXPECT_EQ(a.Next(), b.Next());
  EXPECT_NE(a.Next(), c.Next());
  Random d(1);
  for (int i = 0; i < 5; ++i) d.Next();
  Random e(99);
  e.LoadState(d.SaveState());
  for (int i = 0; i < 10; ++i) EXPECT_EQ(d.Next(), e.Next());
  EXPECT_THROW(e.LoadState({"0", "1", "2", "3"}), InputError);
}

TEST(RandomTest, DistributionsHaveTheirMoments) {
  Random random(3);
  const int n = 200000;
  double sum = 0, squares = 0, uniform = 0;
  int counts[5] = {};
  for (int i = 0; i < n; ++i) {
    const double x = random.Normal();
    sum += x;
    squares += x * x;
    uniform += random.Uniform();
    ++counts[random.UniformInt(5)];
  }
  // Standard errors: 1/sqrt(n) = 0.0022 for the mean; 5 of them as tolerance.
  EXPECT_NEAR(sum / n, 0.0, 0.011);
  EXPECT_NEAR(squares / n, 1.0, 0.016);
  EXPECT_NEAR(uniform / n, 0.5, 0.0033);
  for (int count : counts) EXPECT_NEAR(count, n / 5.0, 5 * std::sqrt(n * 0.2 * 0.8));
}

TEST(GeneticAlgorithmTest, GenesWrapOrReflectIntoRange) {
  const GeneSpec phase{"on", 0.0, 1.0, true};
  const GeneSpec period{"period_s", 0.2, 2.0, false};
  EXPECT_DOUBLE_EQ(ConstrainGene(phase, 1.25), 0.25);
  EXPECT_DOUBLE_EQ(ConstrainGene(phase, -0.25), 0.75);
  EXPECT_DOUBLE_EQ(ConstrainGene(period, 2.3), 1.7);
  EXPECT_DOUBLE_EQ(ConstrainGene(period, 0.1), 0.3);
  EXPECT_DOUBLE_EQ(ConstrainGene(period, 1.0), 1.0);
}

std::vector<Individual> Population(const std::vector<double>& fitness) {
  std::vector<Individual> population;
  for (size_t i = 0; i < fitness.size(); ++i) {
    Individual individual;
    individual.genes = {0.1 * static_cast<double>(i)};
    individual.fitness = fitness[i];
    individual.evaluated = true;
    population.push_back(individual);
  }
  return population;
}

TEST(GeneticAlgorithmTest, RouletteHandlesNegativeFitnessAndFailures) {
  std::vector<Individual> population = Population({-0.03, -0.01, 0.02, -0.05});
  population[1].failed = true;
  const std::vector<double> weights = RouletteWeights(population);
  EXPECT_EQ(weights[1], 0.0);  // failed: never selected
  for (double w : weights) EXPECT_GE(w, 0.0);
  EXPECT_GT(weights[3], 0.0);  // the worst valid one keeps a small chance
  EXPECT_GT(weights[2], weights[0]);
  EXPECT_GT(weights[0], weights[3]);
  // Spins follow the weights.
  Random random(5);
  std::vector<int> hits(4, 0);
  for (int i = 0; i < 100000; ++i) ++hits[SpinRoulette(weights, &random)];
  EXPECT_EQ(hits[1], 0);
  const double total = weights[0] + weights[2] + weights[3];
  EXPECT_NEAR(hits[2] / 100000.0, weights[2] / total, 0.01);
}

TEST(GeneticAlgorithmTest, RankWeightsKeepThePressureWhenOneGenomeWalksFarBackwards) {
  // One genome far behind: the shifted roulette weights of the others are
  // nearly equal, the best drawn less than 1.01 times as often as the worst
  // of them; ranks draw it 4 / 2 times as often, whatever the spread.
  std::vector<Individual> population = Population({0.002, -1.0, 0.001, 0.003, 0.001, -0.5});
  population[5].failed = true;
  const std::vector<double> roulette = SelectionWeights(population, SelectionKind::kRoulette);
  EXPECT_LT(roulette[3] / roulette[2], 1.01);
  const std::vector<double> rank = SelectionWeights(population, SelectionKind::kRank);
  EXPECT_EQ(rank, (std::vector<double>{4.0, 1.0, 2.5, 5.0, 2.5, 0.0}));  // equal fitness share ranks 2 and 3
  // Scaling and shifting the fitness leaves the rank weights alone.
  std::vector<Individual> scaled = population;
  for (Individual& individual : scaled) individual.fitness = 1e3 * individual.fitness + 7.0;
  EXPECT_EQ(RankWeights(scaled), rank);
  for (Individual& individual : scaled) individual.failed = true;
  EXPECT_EQ(RankWeights(scaled), std::vector<double>(6, 1.0));  // nothing valid: uniform
  EXPECT_EQ(ParseSelection("rank"), SelectionKind::kRank);
  EXPECT_STREQ(SelectionName(ParseSelection("roulette")), "roulette");
  EXPECT_THROW(ParseSelection("tournament"), InputError);
}

TEST(GeneticAlgorithmTest, ElitesAreTheBestDistinctGenomesCopiedUnchanged) {
  std::vector<Individual> population = Population({0.1, 0.5, 0.3, 0.5, 0.2, -1.0});
  population[3].genes = population[1].genes;  // a duplicate of the best
  population[5].failed = true;
  const std::vector<GeneSpec> specs{{"x", 0.0, 1.0, false}};
  GaOptions options;
  options.population = 6;
  options.elites = 3;
  Random random(1);
  const std::vector<Individual> next = Breed(population, specs, options, &random);
  ASSERT_EQ(next.size(), 6u);
  EXPECT_EQ(next[0].genes, population[1].genes);
  EXPECT_EQ(next[1].genes, population[2].genes);
  EXPECT_EQ(next[2].genes, population[4].genes);
  EXPECT_TRUE(next[0].evaluated);
  EXPECT_EQ(next[0].fitness, 0.5);
  for (size_t i = 3; i < next.size(); ++i) {
    EXPECT_FALSE(next[i].evaluated);
    EXPECT_GE(next[i].genes[0], 0.0);
    EXPECT_LE(next[i].genes[0], 1.0);
  }
}

// A smooth test problem with its optimum at (0.3, 0.7, 0.5), negative elsewhere.
Evaluation Sphere(const std::vector<double>& x) {
  double d = 0;
  const double target[3] = {0.3, 0.7, 0.5};
  for (int i = 0; i < 3; ++i) d += (x[i] - target[i]) * (x[i] - target[i]);
  // Genomes in one corner "blow up", to exercise failure handling.
  if (x[0] > 0.95 && x[1] > 0.95) return {0.0, true, "blew up"};
  return {0.01 - d, false, ""};
}

const std::vector<GeneSpec> kSpecs{{"a", 0.0, 1.0, false}, {"b", 0.0, 1.0, false}, {"c", 0.0, 1.0, true}};

Json Describe(const std::vector<double>& genes) { return {{"format", "test.genome/1"}, {"genes", genes}}; }

EvolutionOptions Options(const std::string& folder, int generations, int threads) {
  EvolutionOptions options;
  options.ga.population = 24;
  options.ga.elites = 4;
  options.ga.generations = generations;
  options.ga.seed = 11;
  options.threads = threads;
  options.run_dir = folder;
  options.progress = false;
  options.problem = {{"test", "sphere"}};
  return options;
}

// log.csv without the wall-time column.
std::string LogWithoutWallTime(const std::string& folder) {
  const std::string log = ReadText(JoinPath(folder, "log.csv"));
  std::string result, line;
  std::stringstream lines(log);
  while (std::getline(lines, line)) result += line.substr(0, line.rfind(',')) + "\n";
  return result;
}

TEST(EvolutionTest, SameSeedSameRunWhateverTheThreadCount) {
  const std::string one = MakeTempFolder("evolve_one"), two = MakeTempFolder("evolve_two");
  const EvolutionSummary a = RunEvolution(kSpecs, Sphere, Describe, Options(one, 6, 1));
  const EvolutionSummary b = RunEvolution(kSpecs, Sphere, Describe, Options(two, 6, 2));
  EXPECT_EQ(ReadText(JoinPath(one, "hall_of_fame.json")), ReadText(JoinPath(two, "hall_of_fame.json")));
  EXPECT_EQ(LogWithoutWallTime(one), LogWithoutWallTime(two));
  EXPECT_EQ(a.evaluations, 24 + 5 * 20);  // elites are not evaluated again
  // The GA improves on its random start.
  EXPECT_GT(a.log.back().best, a.log.front().best);
  EXPECT_GT(a.log.back().best, 0.0);
}

TEST(EvolutionTest, ResumeEqualsAnUninterruptedRunAndExtendsAFinishedOne) {
  const std::string whole = MakeTempFolder("evolve_whole"), parts = MakeTempFolder("evolve_parts");
  RunEvolution(kSpecs, Sphere, Describe, Options(whole, 8, 2));
  RunEvolution(kSpecs, Sphere, Describe, Options(parts, 3, 2));
  EvolutionOptions resume = Options(parts, 5, 1);
  resume.resume = true;
  const EvolutionSummary middle = RunEvolution(kSpecs, Sphere, Describe, resume);
  EXPECT_EQ(middle.resumed_from, 3);
  EXPECT_EQ(middle.generations_run, 2);
  resume.ga.generations = 8;  // extend the finished 5-generation run
  RunEvolution(kSpecs, Sphere, Describe, resume);
  EXPECT_EQ(ReadText(JoinPath(whole, "hall_of_fame.json")), ReadText(JoinPath(parts, "hall_of_fame.json")));
  EXPECT_EQ(ReadText(JoinPath(whole, "best.json")), ReadText(JoinPath(parts, "best.json")));
  EXPECT_EQ(LogWithoutWallTime(whole), LogWithoutWallTime(parts));
  // Resuming a finished run changes nothing.
  const EvolutionSummary again = RunEvolution(kSpecs, Sphere, Describe, resume);
  EXPECT_EQ(again.generations_run, 0);
  EXPECT_EQ(ReadText(JoinPath(whole, "best.json")), ReadText(JoinPath(parts, "best.json")));
}

TEST(EvolutionTest, FailedEvaluationsAreCountedAndNeverElite) {
  const std::string folder = MakeTempFolder("evolve_failures");
  const Evaluator half_fail = [](const std::vector<double>& x) {
    if (x[0] > 0.5) return Evaluation{1e9, true, "blew up"};
    return Sphere(x);
  };
  const EvolutionSummary summary = RunEvolution(kSpecs, half_fail, Describe, Options(folder, 3, 2));
  EXPECT_GT(summary.failures, 0);
  EXPECT_GT(summary.log[0].failures, 0);
  for (int i : summary.hall_of_fame) {
    EXPECT_FALSE(summary.population[i].failed);
    EXPECT_LE(summary.population[i].genes[0], 0.5);
  }
  EXPECT_LT(summary.log.back().best, 1.0);  // the failures' huge "fitness" was never scored
}

TEST(EvolutionTest, RunFoldersAreNeverOverwrittenOrMixedUp) {
  const std::string folder = MakeTempFolder("evolve_guard");
  RunEvolution(kSpecs, Sphere, Describe, Options(folder, 2, 2));
  try {
    RunEvolution(kSpecs, Sphere, Describe, Options(folder, 2, 2));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already holds a run"), std::string::npos);
  }
  EvolutionOptions other = Options(folder, 4, 2);
  other.resume = true;
  other.ga.elites = 5;
  try {
    RunEvolution(kSpecs, Sphere, Describe, other);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/options/elites: the run used 4, this call asks for 5"), std::string::npos)
        << e.what();
  }
  other = Options(folder, 4, 2);
  other.resume = true;
  other.problem = {{"test", "another"}};
  EXPECT_THROW(RunEvolution(kSpecs, Sphere, Describe, other), InputError);
  EvolutionOptions missing = Options(MakeTempFolder("evolve_empty"), 2, 2);
  missing.resume = true;
  EXPECT_THROW(RunEvolution(kSpecs, Sphere, Describe, missing), InputError);
}

TEST(EvolutionTest, RankSelectionIsKeptInTheCheckpointAndOlderCheckpointsDrewByRoulette) {
  const std::string folder = MakeTempFolder("evolve_rank"), roulette_folder = MakeTempFolder("evolve_roulette");
  EvolutionOptions rank = Options(folder, 3, 2);
  rank.ga.selection = SelectionKind::kRank;
  RunEvolution(kSpecs, Sphere, Describe, rank);
  const EvolutionOptions roulette = Options(roulette_folder, 3, 2);
  RunEvolution(kSpecs, Sphere, Describe, roulette);
  const std::string path = JoinPath(folder, "checkpoint.json");
  const std::string text = ReadText(path);
  // The same seed breeds other parents.
  const Json other = Json::parse(ReadText(JoinPath(roulette_folder, "checkpoint.json")));
  EXPECT_NE(Json::parse(text)["population"], other["population"]);
  EXPECT_EQ(ParseCheckpoint(text, path, rank, kSpecs.size()).generation, 3);
  EXPECT_THROW(ParseCheckpoint(text, path, roulette, kSpecs.size()), InputError);
  Json older = Json::parse(text);
  older["options"].erase("selection");
  EXPECT_EQ(ParseCheckpoint(older.dump(), path, roulette, kSpecs.size()).generation, 3);
  try {
    ParseCheckpoint(older.dump(), path, rank, kSpecs.size());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("drew parents by roulette, this call asks for \"rank\""), std::string::npos)
        << e.what();
  }
}

// Sphere's score plus an error that a second scoring does not repeat: a
// genome with b > 0.8 scores 1 more than it is worth (a simulation's error
// the GA would select for), and the second scoring gives its true worth.
Evaluation NoisySphere(const std::vector<double>& x) {
  Evaluation e = Sphere(x);
  if (x[1] > 0.8) e.fitness += 1.0;
  return e;
}

TEST(EvolutionTest, RescoredElitesKeepTheLowerScoreAndSurviveACheckpoint) {
  const std::string folder = MakeTempFolder("evolve_rescore"), unchecked = MakeTempFolder("evolve_unchecked");
  const std::string parts = MakeTempFolder("evolve_rescore_parts");
  auto options = [&](const std::string& dir, int generations, bool rescore) {
    EvolutionOptions o = Options(dir, generations, 2);
    o.ga.rescore_elites = rescore;
    o.rescore = Sphere;
    return o;
  };
  // Without rescoring, the error wins.
  const EvolutionSummary fooled = RunEvolution(kSpecs, NoisySphere, Describe, options(unchecked, 6, false));
  EXPECT_GT(fooled.population[fooled.hall_of_fame[0]].genes[1], 0.8);
  EXPECT_GT(fooled.log.back().best, 0.5);
  // With it, every elite carries both scores and the lower, and the best is
  // a true one.
  const EvolutionSummary run = RunEvolution(kSpecs, NoisySphere, Describe, options(folder, 6, true));
  ASSERT_EQ(run.hall_of_fame.size(), 4u);
  for (int i : run.hall_of_fame) {
    const Individual& elite = run.population[i];
    ASSERT_TRUE(elite.rescored);
    EXPECT_EQ(elite.fitness, std::min(elite.fitness_scored, elite.fitness_rescored));
    EXPECT_EQ(elite.fitness_rescored, Sphere(elite.genes).fitness);
    EXPECT_LE(elite.fitness, 0.01);
  }
  int rescored = 0;
  for (const GenerationStats& s : run.log) rescored += s.rescored;
  EXPECT_GE(rescored, 4);
  EXPECT_EQ(run.evaluations, 24 + 5 * 20);  // rescoring is counted apart
  const Json hall = Json::parse(ReadText(JoinPath(folder, "hall_of_fame.json")));
  EXPECT_EQ(hall["entries"][0]["fitness"].get<double>(),
            std::min(hall["entries"][0]["fitness_scored"].get<double>(),
                     hall["entries"][0]["fitness_rescored"].get<double>()));
  // Resumed from a checkpoint, the run is the same.
  RunEvolution(kSpecs, NoisySphere, Describe, options(parts, 3, true));
  EvolutionOptions resume = options(parts, 6, true);
  resume.resume = true;
  RunEvolution(kSpecs, NoisySphere, Describe, resume);
  EXPECT_EQ(ReadText(JoinPath(folder, "hall_of_fame.json")), ReadText(JoinPath(parts, "hall_of_fame.json")));
  EXPECT_EQ(LogWithoutWallTime(folder), LogWithoutWallTime(parts));
  // A checkpoint from before the option did not rescore, and asking it to is refused.
  const std::string path = JoinPath(unchecked, "checkpoint.json");
  Json older = Json::parse(ReadText(path));
  older["options"].erase("rescore_elites");
  EXPECT_EQ(ParseCheckpoint(older.dump(), path, options(unchecked, 8, false), kSpecs.size()).generation, 6);
  EXPECT_THROW(ParseCheckpoint(older.dump(), path, options(unchecked, 8, true), kSpecs.size()), InputError);
  // Rescoring needs its scoring.
  EvolutionOptions missing = options(MakeTempFolder("evolve_rescore_missing"), 2, true);
  missing.rescore = nullptr;
  EXPECT_THROW(RunEvolution(kSpecs, NoisySphere, Describe, missing), InputError);
}

TEST(EvolutionTest, DamagedCheckpointsNameTheFieldAndTheFile) {
  const std::string folder = MakeTempFolder("evolve_damaged");
  RunEvolution(kSpecs, Sphere, Describe, Options(folder, 2, 2));
  const std::string path = JoinPath(folder, "checkpoint.json");
  const std::string text = ReadText(path);
  const EvolutionOptions options = Options(folder, 3, 2);
  EXPECT_EQ(ParseCheckpoint(text, path, options, kSpecs.size()).generation, 2);
  // Each damage, and the error it must give (a field, its pointer, the file).
  auto expect_error = [&](Json damaged, const std::string& expected) {
    try {
      ParseCheckpoint(damaged.dump(), path, options, kSpecs.size());
      ADD_FAILURE() << "no error for " << expected;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path + ": " + expected, 0), 0u) << e.what();
    }
  };
  const Json good = Json::parse(text);
  Json damaged = good;
  damaged["evaluations"] = 1e300;
  expect_error(damaged, "/evaluations: must be a whole number of at least 0");
  damaged = good;
  damaged["random_state"][2] = "not hex";
  expect_error(damaged, "/random_state: random state word 'not hex' is not 16 lower-case hex digits");
  damaged = good;
  damaged["random_state"] = {"0000000000000000", "0000000000000000", "0000000000000000", "0000000000000000"};
  expect_error(damaged, "/random_state: random state must not be all zero");
  damaged = good;
  damaged["generation"] = 0;
  expect_error(damaged, "/generation: must be at least 1");
  damaged = good;
  damaged["population"][0]["genes"] = {0.5};
  expect_error(damaged, "/population/0/genes: must be an array of 3 numbers");
}

TEST(GaitGenomeTest, GenomesOfTheWrongLengthAreRejected) {
  const RobotModel model = ReadRobotFile(std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/pneumatic.json");
  const std::vector<GeneSpec> specs = GaitGeneSpecs(model, 0.2, 2.0);
  ASSERT_EQ(specs.size(), 9u);
  try {
    GenesToGait(model, {1.0, 0.1, 0.2});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "a gait genome of robot 'pneumatic' has 9 genes, not 3");
  }
  // A genome file that switches too few actuators.
  const std::string folder = MakeTempFolder("genome");
  Json genome = GenomeJson(model, "", GenesToGait(model, {1, 0, 0.5, 0.25, 0.75, 0.5, 0, 0.75, 0.25}), GaitOptions());
  const std::string good = JoinPath(folder, "good.json");
  WriteFileAtomic(good, genome.dump());
  EXPECT_EQ(ReadGenomeFile(good, model).gait.off_fraction[3], 0.25);
  genome["gait"]["actuators"].erase(3);
  const std::string bad = JoinPath(folder, "bad.json");
  WriteFileAtomic(bad, genome.dump());
  try {
    ReadGenomeFile(bad, model);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), bad + ": /gait/actuators: switches 3 actuators; robot 'pneumatic' has 4");
  }
}

}  // namespace
}  // namespace softlab
