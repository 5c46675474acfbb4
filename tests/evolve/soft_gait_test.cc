// The caterpillar's closed loop: genome layout and its errors, determinism
// across thread counts through the GA, genome files, and that a controller
// that never fires leaves the robot where it was.

#include "softlab/evolve/soft_gait.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "common/sanitized.h"
#include "common/temp_folder.h"
#include "softlab/core/io.h"
#include "softlab/sim/peristaltic_wave.h"

namespace softlab {
namespace {

const SoftRobotModel& Caterpillar() {
  static const SoftRobotModel model =
      ReadSoftRobotFile(std::string(SOFTLAB_SOURCE_DIR) + "/data/robots/caterpillar.json");
  return model;
}

// How much further back than the centre of mass the front must come when
// every gap contracts for 2 s (m); on the position-based body it is 0.98 mm.
constexpr double kShorteningSeen = 1e-4;

SoftGaitOptions Short(int steps) {
  SoftGaitOptions o;
  o.steps = steps;
  o.settle_s = 0.1;
  return o;
}

TEST(SoftGaitTest, GenomeHoldsEveryNetworksWeights) {
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  const std::vector<GeneSpec> specs = SnnGeneSpecs(Caterpillar(), snn);
  EXPECT_EQ(specs.size(), 16u * (4 * snn.hidden + snn.hidden));
  EXPECT_EQ(specs.front().name, "gap1_top_left.w0_0");
  SnnOptions thresholds = snn;
  thresholds.evolve_thresholds = true;
  EXPECT_EQ(SnnGeneSpecs(Caterpillar(), thresholds).size(), 16u * (5 * snn.hidden + 2 * (snn.hidden + 1)));
  // The layout the networks read is the one the gene names describe.
  thresholds.neighbour_inputs = true;
  const std::vector<GeneSpec> named = SnnGeneSpecs(Caterpillar(), thresholds);
  const std::vector<double> values(named.size());
  const double* genes = values.data();
  const NetworkGenes<const double> layout = NetworkGeneLayout(thresholds, genes + GenesPerNetwork(thresholds));
  EXPECT_EQ(named[layout.input_weights - genes + NetworkInputs(thresholds) + 2].name, "gap1_top_right.w1_2");
  EXPECT_EQ(named[layout.output_weights - genes + 1].name, "gap1_top_right.v1");
  EXPECT_EQ(named[layout.thresholds - genes + 2 * snn.hidden + 1].name, "gap1_top_right.limit3");
  EXPECT_EQ(NetworkGeneLayout(snn, genes).thresholds, nullptr);
}

// A genome in which one end's gap is heated for good and every other gap
// fires only while a neighbour is contracted: with `from_tail`, the group
// behind it (before it in the file), otherwise the group ahead.
std::vector<double> RelayGenome(const SoftRobotModel& model, const SnnOptions& o, bool from_tail) {
  const int per = GenesPerNetwork(o);
  std::vector<double> genes(per * model.muscles.size(), 0.0);
  const int pacemaker = from_tail ? 0 : static_cast<int>(model.groups.size()) - 1;
  for (size_t g = 0; g < model.groups.size(); ++g) {
    for (int m : model.groups[g]) {
      const NetworkGenes<double> layout = NetworkGeneLayout(o, genes.data() + m * per);
      double *w = layout.input_weights, *v = layout.output_weights, *thresholds = layout.thresholds;
      for (int h = 0; h <= o.hidden; ++h) thresholds[2 * h + 1] = 1.0;
      v[0] = 1.0;
      thresholds[2 * o.hidden + 1] = 0.5;  // the output fires with hidden 0
      if (static_cast<int>(g) == pacemaker) {
        thresholds[0] = 1.0;  // hidden 0 fires every step
        thresholds[1] = 0.5;
      } else {
        // Fires every step once the neighbour's mean scaled length is below 0.85.
        w[o.inputs + (from_tail ? 0 : 1)] = -1.0;
        thresholds[0] = 0.9;
        thresholds[1] = 0.05;
      }
    }
  }
  return genes;
}

TEST(SoftGaitTest, NeighbourInputsPassAContractionFromGapToGapInEitherDirection) {
  SnnOptions o = ModelSnnOptions(Caterpillar());
  o.evolve_thresholds = true;
  o.neighbour_inputs = true;
  ASSERT_EQ(NetworkInputs(o), 6);
  const std::vector<GeneSpec> specs = SnnGeneSpecs(Caterpillar(), o);
  ASSERT_EQ(specs.size(), 16u * GenesPerNetwork(o));
  EXPECT_EQ(specs[5].name, "gap1_top_left.w0_5");  // input 5: the group ahead
  for (bool from_tail : {true, false}) {
    const SoftGaitResult r = EvaluateSoftGait(Caterpillar(), o, RelayGenome(Caterpillar(), o, from_tail), Short(600));
    ASSERT_FALSE(r.failed) << r.failure;
    // Each gap switches on later than the one before it in the relay, so it
    // is on for a smaller share of the run; the last one does switch on.
    std::vector<double> on;
    for (const std::vector<int>& group : Caterpillar().groups) on.push_back(r.on_fraction[group[0]]);
    if (!from_tail) std::reverse(on.begin(), on.end());
    for (size_t g = 1; g < on.size(); ++g) {
      EXPECT_LT(on[g], on[g - 1] - 0.02) << (from_tail ? "tail" : "head") << " first: gap " << g;
    }
    EXPECT_GT(on.back(), 0.05) << (from_tail ? "tail" : "head") << " first";
  }
}

TEST(SoftGaitTest, SharedNetworksRunOneGroupsGenesInEveryGroup) {
  SnnOptions own = ModelSnnOptions(Caterpillar());
  own.neighbour_inputs = true;
  SnnOptions shared = own;
  shared.shared_networks = true;
  const int per = GenesPerNetwork(own);
  ASSERT_EQ(ControllerGenes(Caterpillar(), shared), 4 * per);
  const std::vector<GeneSpec> specs = SnnGeneSpecs(Caterpillar(), shared);
  ASSERT_EQ(specs.size(), 4u * per);
  EXPECT_EQ(specs[per].name, "gap1_top_right.w0_0");
  // One group's genes, and the same genes written out for every group.
  std::vector<double> one(4 * per), tiled;
  for (size_t i = 0; i < one.size(); ++i) one[i] = 0.4 + 0.6 * std::sin(0.61 * i + 0.2);
  for (const std::vector<int>& group : Caterpillar().groups) {
    ASSERT_EQ(group.size(), 4u);
    tiled.insert(tiled.end(), one.begin(), one.end());
  }
  const SoftGaitResult a = EvaluateSoftGait(Caterpillar(), shared, one, Short(300));
  const SoftGaitResult b = EvaluateSoftGait(Caterpillar(), own, tiled, Short(300));
  ASSERT_FALSE(a.failed || b.failed) << a.failure << b.failure;
  EXPECT_GT(*std::max_element(a.on_fraction.begin(), a.on_fraction.end()), 0.0);  // something moves
  EXPECT_EQ(a.on_fraction, b.on_fraction);
  EXPECT_EQ(a.com_travel_m, b.com_travel_m);
  try {
    EvaluateSoftGait(Caterpillar(), shared, tiled, Short(10));
    FAIL() << "accepted one network per muscle as shared networks";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("has " + std::to_string(4 * per) + " genes (" + std::to_string(per) +
                                         " for each of 4 shared networks), not " + std::to_string(16 * per)),
              std::string::npos)
        << e.what();
  }
}

// The relay whose contraction starts at the head crawls forward, further than
// the hand-made tail-to-head wave in the same time (measured over 6 s:
// +0.73 mm against the wave's +0.5 mm); started at the tail it crawls back
// (-0.63 mm), by more than a tenth of a millimetre, far above what no
// actuation moves (NoActuationMeansNoTravel).
TEST(SoftGaitTest, TheHandWiredRelayCrawlsTheWayItsContractionRuns) {
  SOFTLAB_SKIP_WHEN_SANITIZED();  // three 6 s crawls on softlab-fem
  constexpr double kClearTravel = 1e-4;  // m
  SoftGaitOptions options = Short(600);
  options.sim.body = SoftBodyKind::kSoftlabFem;
  PeristalticWaveOptions wave;
  wave.settle_s = options.settle_s;
  wave.seconds = options.steps * SoftStep(Caterpillar(), options.sim);
  const double wave_travel = RunPeristalticWave(Caterpillar(), options.sim, wave).com_travel_m;
  EXPECT_GT(wave_travel, kClearTravel);
  for (bool head_first : {true, false}) {
    const HandWiredController relay = RelayController(Caterpillar(), head_first);
    const std::vector<GeneSpec> specs = SnnGeneSpecs(Caterpillar(), relay.options);
    ASSERT_EQ(specs.size(), relay.genes.size());
    for (size_t i = 0; i < specs.size(); ++i) {
      EXPECT_GE(relay.genes[i], specs[i].low) << specs[i].name;
      EXPECT_LE(relay.genes[i], specs[i].high) << specs[i].name;
    }
    const SoftGaitResult r = EvaluateSoftGait(Caterpillar(), relay.options, relay.genes, options);
    ASSERT_FALSE(r.failed) << r.failure;
    if (head_first) {
      EXPECT_GT(r.com_travel_m, wave_travel + kClearTravel);
    } else {
      EXPECT_LT(r.com_travel_m, -kClearTravel);
    }
  }
}

TEST(SoftGaitTest, AGenomeOfTheWrongLengthIsAnError) {
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  try {
    EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(7, 0.0), Short(10));
    FAIL() << "accepted 7 genes";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("has 240 genes (15 for each of 16 muscles), not 7"), std::string::npos)
        << e.what();
  }
}

TEST(SoftGaitTest, ScaledLengthIsOneAtRestAndZeroFullyContracted) {
  const SoftRobotModel& model = Caterpillar();
  const double rest = model.muscles[5].rest_length_m;
  EXPECT_NEAR(ScaledMuscleLength(model, 5, rest), 1.0, 1e-12);
  EXPECT_NEAR(ScaledMuscleLength(model, 5, rest * (1 - model.sma.strain)), 0.0, 1e-12);
}

TEST(SoftGaitTest, SilentControllersLeaveTheRobotInPlace) {
  // All weights zero and no offset: no node ever fires, no muscle heats.
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  const SoftGaitResult r = EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 0.0), Short(400));
  ASSERT_FALSE(r.failed) << r.failure;
  EXPECT_LT(std::abs(r.travel_m), 1e-4);
  for (double on : r.on_fraction) EXPECT_EQ(on, 0.0);
}

TEST(SoftGaitTest, ExcitedControllersSwitchTheirMuscles) {
  // Positive weights from every input: the hidden nodes fire often, the
  // output passes the 30% duty cycle and the muscles heat.
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  const SoftGaitResult r = EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 1.0), Short(400));
  ASSERT_FALSE(r.failed) << r.failure;
  for (double on : r.on_fraction) EXPECT_GT(on, 0.5);
}

TEST(SoftGaitTest, FitnessIsTheCentreOfMassTravelOrTheLeadingEdgesWhichAlsoSeesTheBodyShorten) {
  // Every muscle on: each gap contracts and the body shortens, which takes
  // its front back by about half the shortening while its centre of mass
  // stays about where it was.
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  SoftGaitOptions options = Short(400);
  ASSERT_EQ(options.fitness, SoftFitness::kCentreOfMass);
  const SoftGaitResult com = EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 1.0), options);
  options.fitness = SoftFitness::kLeadingEdge;
  const SoftGaitResult edge = EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 1.0), options);
  ASSERT_FALSE(com.failed || edge.failed) << com.failure << edge.failure;
  EXPECT_EQ(com.fitness_m, com.com_travel_m);
  EXPECT_EQ(edge.fitness_m, edge.travel_m);
  EXPECT_EQ(com.travel_m, edge.travel_m);  // the choice only picks the number
  EXPECT_LT(edge.travel_m, com.com_travel_m - kShorteningSeen);
}

TEST(SoftGaitTest, TheFitnessChoiceIsStoredAndOlderRecordsMeanTheLeadingEdge) {
  SoftGaitOptions options = Short(10);
  options.fitness = SoftFitness::kLeadingEdge;
  const Json stored = SoftGaitOptionsJson(options);
  EXPECT_EQ(stored["fitness"], "leading-edge");
  EXPECT_EQ(ParseSoftGaitOptions(JsonField(stored, "best.json", "/evaluation")).fitness, SoftFitness::kLeadingEdge);
  Json older = SoftGaitOptionsJson(Short(10));
  EXPECT_EQ(older["fitness"], "com");
  older.erase("fitness");
  EXPECT_EQ(ParseSoftGaitOptions(JsonField(older, "best.json", "/evaluation")).fitness, SoftFitness::kLeadingEdge);
  older["fitness"] = "tail";
  try {
    ParseSoftGaitOptions(JsonField(older, "best.json", "/evaluation"));
    FAIL() << "accepted fitness 'tail'";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("best.json: /evaluation/fitness: unknown fitness 'tail' (expected com or "
                                         "leading-edge)"),
              std::string::npos)
        << e.what();
  }
}

TEST(SoftGaitTest, ABlowUpFailsTheEvaluationWithWhatAndWhen) {
  // A speed limit nothing can meet: the first settling step trips it.
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  SoftGaitOptions options = Short(10);
  options.sim.max_speed_m_s = 1e-9;
  const SoftGaitResult r = EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 0.0), options);
  EXPECT_TRUE(r.failed);
  EXPECT_NE(r.failure.find("while settling: node "), std::string::npos) << r.failure;
  EXPECT_NE(r.failure.find("m/s (limit 1e-09) at t = 0.005 s"), std::string::npos) << r.failure;
  const Evaluation e = SoftGaitEvaluator(Caterpillar(), snn, options)(std::vector<double>(240, 0.0));
  EXPECT_TRUE(e.failed);
  EXPECT_EQ(e.failure, r.failure);
}

TEST(SoftGaitTest, ControllerStepsSpanWholeSimulationSteps) {
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  SoftGaitOptions options = Short(20);
  options.sim.dt_s = 0.001;
  options.control_dt_s = 0.005;
  const SoftGaitResult r = EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 1.0), options);
  ASSERT_FALSE(r.failed) << r.failure;
  EXPECT_NEAR(r.simulated_s, 0.1 + 20 * 0.005, 1e-9);  // settle, then 20 controller steps of 5 ms
  options.control_dt_s = 0.0025;
  try {
    EvaluateSoftGait(Caterpillar(), snn, std::vector<double>(240, 1.0), options);
    FAIL() << "accepted 2.5 simulation steps per controller step";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("the controller step (0.0025 s) must be a whole number of simulation steps "
                                         "(0.001 s)"),
              std::string::npos)
        << e.what();
  }
}

TEST(SoftGaitTest, EvolutionIsTheSameOnOneAndTwoThreads) {
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  const SoftGaitOptions scoring = Short(150);
  const std::vector<GeneSpec> specs = SnnGeneSpecs(Caterpillar(), snn);
  auto run = [&](int threads) {
    EvolutionOptions o;
    o.ga.population = 6;
    o.ga.generations = 2;
    o.ga.elites = 2;
    o.ga.seed = 11;
    o.threads = threads;
    o.progress = false;
    o.run_dir = testing::MakeTempFolder("soft_evolve") + "/run";
    o.problem = {{"robot", "caterpillar"}};
    RunEvolution(specs, SoftGaitEvaluator(Caterpillar(), snn, scoring),
                 [&](const std::vector<double>& genes) { return SoftGenomeJson(Caterpillar(), "", snn, scoring, genes); },
                 o);
    return testing::ReadText(o.run_dir + "/hall_of_fame.json");
  };
  const std::string one = run(1), two = run(2);
  ASSERT_FALSE(one.empty());
  EXPECT_EQ(one, two);
}

TEST(SoftGaitTest, GenomeFileRoundTripsAndNamesItsRobot) {
  const SnnOptions snn = ModelSnnOptions(Caterpillar());
  std::vector<double> genes(240);
  for (size_t i = 0; i < genes.size(); ++i) genes[i] = std::sin(0.37 * i);
  const std::string path = testing::MakeTempFolder("soft_genome") + "/best.json";
  WriteFileAtomic(path, SoftGenomeJson(Caterpillar(), "m", snn, Short(123), genes).dump(2));
  const SoftGenomeRecord record = ReadSoftGenomeFile(path, Caterpillar());
  EXPECT_EQ(record.genes, genes);
  EXPECT_EQ(record.evaluation.steps, 123);
  EXPECT_EQ(record.controller.hidden, snn.hidden);

  SoftRobotModel other = Caterpillar();
  other.name = "worm";
  try {
    ReadSoftGenomeFile(path, other);
    FAIL() << "accepted a genome of another robot";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": /robot: the controller was evolved for robot 'caterpillar', not 'worm'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace softlab
