// Known answers for identification: logs of gaits run on a robot perturbed by
// known scales (as `softlab synthesize mocap` makes them: a lead before the
// start, noise, dropouts) are fitted back to those scales.

#include "softlab/calib/identify.h"

#include <gtest/gtest.h>

#include <iostream>
#include <ostream>

#include "common/sanitized.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

// The rear-to-front wave over equal shares of the period, and one with two
// chambers at a time: different loads on the joints and the ground.
Gait Wave(double period_s, double share) {
  Gait gait{period_s, {}, {}};
  for (int i = 0; i < 4; ++i) {
    gait.on_fraction.push_back(i * 0.25);
    gait.off_fraction.push_back(std::fmod(i * 0.25 + share, 1.0));
  }
  return gait;
}

// One trial: the gait on the perturbed robot, 3 periods, recorded at 100 Hz with a 0.5 s lead.
IdentifyTrial Trial(const RobotModel& model, const RobotScales& truth, const Gait& gait, double noise_m,
                    double gaps, uint64_t seed) {
  GaitOptions options;
  options.periods = 3;
  LogDegradation degradation;
  degradation.lead_s = 0.5;
  degradation.noise_m = noise_m;
  degradation.gap_fraction = gaps;
  degradation.seed = seed;
  return StandInTrial(model, truth, gait, options, 100, degradation, "period " + std::to_string(gait.period_s));
}

// The caterpillar's trials: 2 s of crawling (controller steps of 10 ms).
constexpr int kSoftTrialSteps = 200;

RobotModel Pneumatic() { return ReadRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/pneumatic.json"); }

struct Known {
  RobotScales truth;
  double noise_m;
  double gaps;
  double tolerance;  // relative, on every scale
};

void PrintTo(const Known& k, std::ostream* out) {
  *out << "friction x " << k.truth.friction << ", force x " << k.truth.force << ", stiffness x " << k.truth.stiffness
       << ", noise " << k.noise_m << " m, gaps " << k.gaps;
}

class IdentifyTest : public ::testing::TestWithParam<Known> {};

TEST_P(IdentifyTest, RecoversTheScalesOfThePerturbedRobot) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const Known& k = GetParam();
  const RobotModel model = Pneumatic();
  const std::vector<IdentifyTrial> trials = {Trial(model, k.truth, Wave(0.8, 0.25), k.noise_m, k.gaps, 1),
                                             Trial(model, k.truth, Wave(1.3, 0.5), k.noise_m, k.gaps, 2)};
  IdentifyOptions options;
  options.parameters = {RobotParameter::kFriction, RobotParameter::kForce, RobotParameter::kStiffness};
  options.discretisation = false;  // (its own test below)
  const IdentifyResult result = IdentifyRobot(model, trials, options);
  EXPECT_NEAR(result.scales.friction / k.truth.friction, 1.0, k.tolerance);
  EXPECT_NEAR(result.scales.force / k.truth.force, 1.0, k.tolerance);
  EXPECT_NEAR(result.scales.stiffness / k.truth.stiffness, 1.0, k.tolerance);
  for (size_t t = 0; t < trials.size(); ++t) {
    EXPECT_LT(result.rmse_after_m[t], result.rmse_before_m[t]);
    EXPECT_NEAR(result.lag_s[t], 0.5, 0.011);
  }
  EXPECT_TRUE(result.not_identifiable.empty()) << result.not_identifiable[0];
}

INSTANTIATE_TEST_SUITE_P(Perturbations, IdentifyTest,
                         ::testing::Values(Known{{0.6, 0.8, 1.3, 1.0, 1.0}, 0.0, 0.0, 0.01},
                                           Known{{1.2, 0.7, 0.8, 1.0, 1.0}, 0.0, 0.0, 0.01},
                                           Known{{0.6, 0.8, 1.3, 1.0, 1.0}, 0.0002, 0.02, 0.05}));

// A parameter that does not change what the trials see is named, not
// reported as if known: the actuators' rise time scale of a robot whose
// chambers have none.
TEST(IdentifyTest, AParameterTheTrialsDoNotSeeIsNotIdentifiable) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  RobotModel model = Pneumatic();
  for (RobotActuator& actuator : model.actuators) actuator.rise_time_s = 0;
  RobotScales truth;
  truth.friction = 0.7;
  const std::vector<IdentifyTrial> trials = {Trial(model, truth, Wave(0.8, 0.25), 0.0, 0.0, 1)};
  IdentifyOptions options;
  options.parameters = {RobotParameter::kFriction, RobotParameter::kDelay};
  options.several_starts = false;
  options.discretisation = false;
  const IdentifyResult result = IdentifyRobot(model, trials, options);
  EXPECT_NEAR(result.scales.friction, 0.7, 0.007);
  ASSERT_EQ(result.not_identifiable.size(), 1u);
  EXPECT_EQ(result.not_identifiable[0].rfind("delay: ", 0), 0u) << result.not_identifiable[0];
}

// The same fit on 1 and 2 threads.
TEST(IdentifyTest, TheFitIsTheSameOnAnyThreadCount) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const RobotModel model = Pneumatic();
  RobotScales truth;
  truth.force = 0.8;
  const std::vector<IdentifyTrial> trials = {Trial(model, truth, Wave(1.0, 0.25), 0.0002, 0.02, 3)};
  IdentifyOptions options;
  options.parameters = {RobotParameter::kForce};
  options.several_starts = false;
  options.threads = 1;
  const IdentifyResult one = IdentifyRobot(model, trials, options);
  options.threads = 2;
  const IdentifyResult two = IdentifyRobot(model, trials, options);
  EXPECT_EQ(one.scales.force, two.scales.force);
  EXPECT_EQ(one.fit.sigmas, two.fit.sigmas);
  ASSERT_TRUE(one.discretisation.estimated);
  EXPECT_EQ(one.discretisation.systematic, two.discretisation.systematic);
  EXPECT_EQ(one.discretisation.levels[1].values, two.discretisation.levels[1].values);
  EXPECT_NEAR(one.scales.force, 0.8, 0.04);
}

// Logs of a robot simulated at an eighth of the step (0.5 ms), fitted at the
// default 4 ms: the discretisation estimate (the fit at 2 and 1 ms) must
// cover the truth with the total uncertainty, and stay within 3x the actual
// error. Measured: friction 0.633 (truth 0.7, -9.6%) +/- 0.014 statistical,
// total 0.087, extrapolated 0.702; the statistical sigma alone misses the
// truth by 5 sigma. Force 1.0000 +/- 0.0055, total 0.0055.
TEST(IdentifyTest, TotalUncertaintyCoversTheTruthOfAFinerStep) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  constexpr double kUsefulBound = 3.0;  // total / actual error, at most
  const RobotModel model = Pneumatic();
  RobotScales truth;
  truth.friction = 0.7;
  GaitOptions fine;
  fine.periods = 3;
  fine.dt_s = 0.0005;
  LogDegradation degradation;
  degradation.lead_s = 0.5;
  std::vector<IdentifyTrial> trials = {StandInTrial(model, truth, Wave(0.8, 0.25), fine, 100, degradation, "fine")};
  trials[0].options.dt_s = GaitOptions().dt_s;  // fitted at the default step
  IdentifyOptions options;
  options.parameters = {RobotParameter::kFriction, RobotParameter::kForce};
  options.several_starts = false;
  const IdentifyResult result = IdentifyRobot(model, trials, options);
  const DiscretisationError& d = result.discretisation;
  ASSERT_TRUE(d.estimated);
  std::cout << DiscretisationReport(d, result.fit.names, result.fit.values, result.fit.sigmas);
  ASSERT_EQ(d.levels.size(), 2u) << "a lumped robot has no mesh: the step levels only";
  EXPECT_DOUBLE_EQ(d.levels[0].dt_s, 0.002);
  EXPECT_DOUBLE_EQ(d.levels[1].dt_s, 0.001);
  const double truths[2] = {0.7, 1.0};
  double largest_error = 0;
  for (int i = 0; i < 2; ++i) {
    const double error = std::abs(result.fit.values[i] - truths[i]);
    largest_error = std::max(largest_error, error / result.fit.sigmas[i]);
    EXPECT_LE(error, d.total[i]) << result.fit.names[i];
    // (Where the actual error is below the statistical sigma, the total cannot be below that.)
    EXPECT_LE(d.total[i], kUsefulBound * std::max(error, result.fit.sigmas[i])) << result.fit.names[i];
    EXPECT_TRUE(d.levels[0].converged && d.levels[1].converged);
  }
  EXPECT_GT(largest_error, 3.0) << "the statistical sigma alone misses the truth";
}

// A log whose markers are not the robot's: one line naming the log.
TEST(IdentifyTest, ALogOfOtherMarkersIsNamed) {
  const RobotModel model = Pneumatic();
  IdentifyTrial trial = Trial(model, RobotScales(), Wave(0.8, 0.25), 0.0, 0.0, 1);
  trial.log_file = "arm.c3d";
  // 5 markers of other names against the robot's 6.
  MocapData five;
  five.rate_hz = 100;
  for (int m = 0; m < 5; ++m) five.labels.push_back("elbow" + std::to_string(m));
  for (int f = 0; f < 50; ++f) {
    for (int m = 0; m < 5; ++m) five.positions.push_back(Eigen::Vector3d(0.01 * m, 0, 0.02));
  }
  five.residuals_m.assign(five.positions.size(), 0.0);
  trial.measured = five;
  try {
    IdentifyRobot(model, {trial}, IdentifyOptions());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("arm.c3d: no marker names match, and the measured log has 5 markers", 0),
              0u)
        << e.what();
  }
}

TEST(IdentifyTest, UnknownParametersAreNamed) {
  EXPECT_EQ(ParseRobotParameters("friction,delay").size(), 2u);
  try {
    ParseRobotParameters("friction,stickiness");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--params: unknown parameter 'stickiness' (friction, force, stiffness, damping, delay)");
  }
  EXPECT_EQ(ParseRobotParameters("friction,heating,cooling", true).size(), 3u);
  try {
    ParseRobotParameters("friction,heating");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--params: a lumped robot has no 'heating' (friction, force, stiffness, damping, delay)");
  }
  try {
    ParseRobotParameters("delay", true);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "--params: a soft robot has no 'delay' (friction, force, stiffness, damping, heating, "
                           "cooling)");
  }
}

// ---- the soft caterpillar on softlab-fem ------------------------------------

SoftRobotModel Caterpillar() { return ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json"); }

// The hand-wired relay crawler (soft_gait.h), head first (forward) or tail
// first (backward), for `steps` controller steps of 10 ms on softlab-fem.
SoftTrialGait Relay(const SoftRobotModel& model, bool head_first, int steps) {
  const HandWiredController relay = RelayController(model, head_first);
  SoftTrialGait gait;
  gait.snn = relay.options;
  gait.genes = relay.genes;
  gait.options.sim.body = SoftBodyKind::kSoftlabFem;
  gait.options.steps = steps;
  return gait;
}

IdentifyTrial SoftTrial(const SoftRobotModel& model, const RobotScales& truth, bool head_first, double noise_m,
                        double gaps, uint64_t seed) {
  LogDegradation degradation;
  degradation.lead_s = 0.3;
  degradation.noise_m = noise_m;
  degradation.gap_fraction = gaps;
  degradation.seed = seed;
  return StandInTrial(model, truth, Relay(model, head_first, kSoftTrialSteps), 100, degradation,
                      head_first ? "head first" : "tail first");
}

// The caterpillar's wire cooling time, from a crawl of a caterpillar whose
// wires cool 25% slower than the model's.
TEST(IdentifySoftTest, RecoversTheCaterpillarsCoolingTime) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const SoftRobotModel model = Caterpillar();
  RobotScales truth;
  truth.cooling = 1.25;
  const std::vector<IdentifyTrial> trials = {SoftTrial(model, truth, true, 0.0, 0.0, 1)};
  IdentifyOptions options;
  options.parameters = {RobotParameter::kCooling};
  options.several_starts = false;
  options.discretisation = false;
  const IdentifyResult result = IdentifyRobot(model, trials, options);
  EXPECT_NEAR(result.scales.cooling / truth.cooling, 1.0, 0.02);
  EXPECT_LT(result.rmse_after_m[0], result.rmse_before_m[0]);
  EXPECT_NEAR(result.lag_s[0], 0.3, 0.011);
}

// A scale a robot does not have is refused, not ignored: the lumped robot has
// no wires to heat, the caterpillar's wires no rise time.
TEST(IdentifySoftTest, ScalesTheRobotDoesNotHaveAreRefused) {
  RobotScales heating;
  heating.heating = 1.1;
  try {
    ScaledRobot(Pneumatic(), heating);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "robot 'pneumatic' has no SMA wires whose heating or cooling time could be scaled");
  }
  RobotScales rise;
  rise.rise_time = 1.1;
  const SoftRobotModel caterpillar = Caterpillar();
  EXPECT_THROW(ScaledSoftRobot(caterpillar, rise), InputError);
  RobotScales scaled;
  scaled.friction = 0.5;
  scaled.force = 2;
  scaled.stiffness = 1.5;
  scaled.damping = 0.5;
  scaled.heating = 2;
  scaled.cooling = 0.25;
  const SoftRobotModel s = ScaledSoftRobot(caterpillar, scaled);
  EXPECT_DOUBLE_EQ(s.friction, caterpillar.friction * 0.5);
  EXPECT_DOUBLE_EQ(s.sma.max_force_n, caterpillar.sma.max_force_n * 2);
  EXPECT_DOUBLE_EQ(s.material.bulk.youngs_modulus_pa, caterpillar.material.bulk.youngs_modulus_pa * 1.5);
  EXPECT_DOUBLE_EQ(s.material.bulk.damping_s, caterpillar.material.bulk.damping_s * 0.5);
  EXPECT_DOUBLE_EQ(s.sma.heating_s, caterpillar.sma.heating_s * 2);
  EXPECT_DOUBLE_EQ(s.sma.cooling_s, caterpillar.sma.cooling_s * 0.25);
  IdentifyOptions options;
  options.parameters = {RobotParameter::kDelay};
  try {
    IdentifyRobot(caterpillar, {}, options);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("identify: robot 'caterpillar' has no 'delay'", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace softlab
