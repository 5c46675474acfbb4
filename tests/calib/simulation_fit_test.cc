// Fits through the simulator: E and damping recovered from FEM curves with
// noise, jointly over the paper's three sheets; a PBD bridge that reproduces
// its target curve.

#include "softlab/calib/simulation_fit.h"

#include <gtest/gtest.h>

#include <iostream>
#include <random>

#include "common/sanitized.h"
#include "softlab/core/error.h"
#include "softlab/sim/stretch.h"

namespace softlab {
namespace {

constexpr double kModulusTolerance = 0.02;  // E from curves with 1% noise
constexpr double kDampingTolerance = 0.10;
constexpr double kBridgeTolerance = 0.02;   // PBD curve against its target, fraction of the elongation

SimulationFitOptions WithoutEstimate() {
  SimulationFitOptions options;
  options.discretisation = false;
  return options;
}

// The paper's sheets, 10 g, simulated with `truth`, sampled every 20 ms to
// `duration_s`, with Gaussian noise of `noise` x the final elongation.
std::vector<CreepCurve> Curves(StretchModel model, double youngs, double damping, double duration_s, double noise,
                               unsigned seed) {
  std::mt19937 random(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<CreepCurve> curves;
  for (const SpecimenSize& specimen : {SpecimenSize{0.005, 0.05, 0.20}, SpecimenSize{0.005, 0.10, 0.20},
                                       SpecimenSize{0.005, 0.05, 0.30}}) {
    StretchOptions setup;
    setup.model = model;
    setup.specimen = specimen;
    setup.resolution = 4;
    setup.dt_s = 0.01;
    setup.solver_tolerance = 1e-14;  // as the fit runs it: every step the default 50 iterations
    setup.duration_s = duration_s;
    setup.youngs_modulus_pa = youngs;
    setup.damping_s = damping;
    const StretchResult truth = RunStretch(setup);
    CreepCurve curve;
    curve.label = SpecimenLabel(specimen);
    curve.setup = setup;
    const double elongation = truth.summary.elongation_m;
    for (double t = 0.02; t <= duration_s + 1e-9; t += 0.02) {
      curve.time_s.push_back(t);
      curve.length_m.push_back(InterpolateLength(truth.curve, t) + noise * elongation * gauss(random));
    }
    curves.push_back(curve);
  }
  return curves;
}

TEST(SimulationFitTest, FemCreepRecoversModulusAndDampingJointly) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  const double youngs = 69e3, damping = 0.02;
  std::vector<CreepCurve> curves = Curves(StretchModel::kFem, youngs, damping, 1.0, 0.01, 7);
  // Start the fit away from the truth: the first guess is the analytic one.
  // (The discretisation estimate has its own test.)
  const SimulationFitSummary s = FitCreepFem(curves, WithoutEstimate());
  EXPECT_NEAR(s.fit.values[0] / youngs, 1.0, kModulusTolerance) << s.fit.BriefReport();
  EXPECT_NEAR(s.fit.values[1] / damping, 1.0, kDampingTolerance) << s.fit.BriefReport();
  EXPECT_GT(s.fit.sigmas[0], 0.0);
  EXPECT_GT(s.simulations, 0);
  std::cout << s.fit.BriefReport() << "start " << s.start[0] << " " << s.start[1] << "; " << s.simulations << " simulations, " << s.iterations << " iterations, " << s.wall_seconds << " s\n";
  // The analytic first guess is already close for E (within 20%).
  EXPECT_NEAR(s.start[0] / youngs, 1.0, 0.2);
}

// softlab-fem and Bullet's fem share the material's Lame mapping, so a fit on
// softlab-fem to curves made by fem (no noise) gives the E they were made
// with, as the fem fit does (measured: 68989 Pa from 69000;
// build/bench/calibrate_bench compares the two fits in one run).
TEST(SimulationFitTest, SoftlabFemCreepFitGivesTheModulusOfFemCurves) {
  SOFTLAB_SKIP_WHEN_SANITIZED();
  constexpr double kBodyAgreement = 0.01;  // relative, the goal
  const double youngs = 69e3, damping = 0.02;
  std::vector<CreepCurve> curves = Curves(StretchModel::kFem, youngs, damping, 1.0, 0.0, 3);
  for (CreepCurve& c : curves) c.setup.model = StretchModel::kSoftlabFem;
  const SimulationFitSummary own = FitCreepFem(curves, WithoutEstimate());
  EXPECT_NEAR(own.fit.values[0] / youngs, 1.0, kBodyAgreement) << own.fit.BriefReport();
  EXPECT_NEAR(own.fit.values[1] / damping, 1.0, kDampingTolerance) << own.fit.BriefReport();
  std::cout << "softlab-fem: E " << own.fit.values[0] << " Pa, damping " << own.fit.values[1] << " s in "
            << own.wall_seconds << " s\n";
}

TEST(SimulationFitTest, PbdBridgeReproducesItsTarget) {
  // Target: the FEM sheet with a silicone's E; the bridge finds PBD parameters for it.
  // A soft silicone (10 kPa): within reach of 4 PBD iterations at this mesh.
  std::vector<CreepCurve> target = Curves(StretchModel::kFem, 10e3, 0.02, 1.0, 0.0, 1);
  target.resize(1);
  target[0].setup.model = StretchModel::kPbd;
  const SimulationFitSummary s = FitPbdBridge(target, WithoutEstimate());
  StretchOptions check = target[0].setup;
  check.pbd_stiffness = s.fit.values[0];
  check.pbd_damping = s.fit.values[1];
  check.duration_s = 1.0;
  const StretchResult pbd = RunStretch(check);
  const double elongation = target[0].length_m.back() - check.specimen.length_m;
  EXPECT_NEAR(pbd.summary.final_length_m, target[0].length_m.back(), kBridgeTolerance * elongation)
      << s.fit.BriefReport();
}

// Refits from a fit that stopped before converging would measure the
// optimiser's remaining steps, not the discretisation: the estimate is not
// made, the summary and the printed report say why, and nothing is simulated
// for it.
TEST(SimulationFitTest, AnUnconvergedFitGetsNoDiscretisationEstimate) {
  std::vector<CreepCurve> curves = Curves(StretchModel::kFem, 69e3, 0.02, 0.5, 0.01, 5);
  curves.resize(1);
  SimulationFitOptions options;
  options.max_iterations = 1;
  const SimulationFitSummary s = FitCreepFem(curves, options);
  ASSERT_FALSE(s.fit.converged) << s.fit.termination;
  EXPECT_FALSE(s.discretisation.estimated);
  EXPECT_EQ(s.discretisation.not_estimated, kNotConvergedFit);
  EXPECT_EQ(DiscretisationReport(s.discretisation, s.fit.names, s.fit.values, s.fit.sigmas),
            std::string("discretisation not estimated: ") + kNotConvergedFit + "\n");
  EXPECT_TRUE(DiscretisationJson(s.discretisation, s.fit.names).is_null());
  // Not asked for: nothing printed.
  options.discretisation = false;
  EXPECT_EQ(DiscretisationReport(FitCreepFem(curves, options).discretisation, s.fit.names, s.fit.values, s.fit.sigmas),
            "");
}

// The estimate's meshes are three sizes even from one cell across (1, 2,
// 3), and one too fine for the sheet is refused before the fit, naming the
// curve and the largest resolution the estimate takes.
TEST(SimulationFitTest, TheEstimatesMeshesAreThreeSizesTheSheetTakes) {
  std::vector<CreepCurve> curves = Curves(StretchModel::kSoftlabFem, 69e3, 0.02, 0.5, 0.0, 7);
  curves.resize(1);
  curves[0].setup.resolution = 40;
  try {
    FitCreepFem(curves, {});
    ADD_FAILURE() << "resolution 40 is refitted at 80";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "fit: " + curves[0].label +
                                         ": the discretisation estimate refits resolution 40 at 80, above 64 (at "
                                         "most 32 with the estimate)");
  }
  curves[0].setup.resolution = 1;
  const SimulationFitSummary s = FitCreepFem(curves, {});
  ASSERT_TRUE(s.discretisation.estimated) << s.fit.termination;
  EXPECT_EQ(s.discretisation.levels[0].resolution, 2);
  EXPECT_EQ(s.discretisation.levels[1].resolution, 3);
  EXPECT_DOUBLE_EQ(s.discretisation.levels[1].size, 1.0 / 3.0);
}

// The issue the estimate answers: a curve made by a finer body (resolution 12
// at 1 ms, 0.02 mm noise) fitted at the defaults (resolution 4, 5 ms). The
// statistical sigma alone is far too small; the total covers the truth, and
// is at most 3x the actual error. Measured: E 48.3 kPa (-3.4%), sigma 0.02
// kPa, total 3.1 kPa; damping -14%, total 1.5x the error.
TEST(SimulationFitTest, TotalUncertaintyCoversTheTruthOfAFinerBody) {
  // (7.5 minutes under the sanitizers, for the fine curve; the estimate's
  // code runs there in CliCalibrateTest and DiscretisationTest.)
  SOFTLAB_SKIP_WHEN_SANITIZED();
  constexpr double kUsefulBound = 3.0;  // total / actual error, at most
  const double youngs = 50e3, damping = 0.02;
  StretchOptions fine;
  fine.model = StretchModel::kSoftlabFem;
  fine.resolution = 12;
  fine.dt_s = 0.001;
  fine.duration_s = 2.0;
  fine.youngs_modulus_pa = youngs;
  fine.damping_s = damping;
  const StretchResult truth = RunStretch(fine);
  std::mt19937 random(11);
  std::normal_distribution<double> noise(0.0, 2e-5);
  CreepCurve curve;
  curve.label = "fine";
  curve.setup = fine;
  curve.setup.resolution = 4;
  curve.setup.dt_s = 0.005;
  for (double t = 0.02; t <= fine.duration_s + 1e-9; t += 0.02) {
    curve.time_s.push_back(t);
    curve.length_m.push_back(InterpolateLength(truth.curve, t) + noise(random));
  }
  const SimulationFitSummary s = FitCreepFem({curve}, {});
  const DiscretisationError& d = s.discretisation;
  ASSERT_TRUE(d.estimated);
  std::cout << s.fit.BriefReport() << DiscretisationReport(d, s.fit.names, s.fit.values, s.fit.sigmas);
  EXPECT_EQ(d.resolution, 4);
  EXPECT_EQ(d.levels.size(), 4u);
  const double truths[2] = {youngs, damping};
  for (int i = 0; i < 2; ++i) {
    const double error = std::abs(s.fit.values[i] - truths[i]);
    EXPECT_GT(error, 3 * s.fit.sigmas[i]) << s.fit.names[i] << ": the statistical sigma alone misses the truth";
    EXPECT_LE(error, d.total[i]) << s.fit.names[i];
    EXPECT_LE(d.total[i], kUsefulBound * std::max(error, s.fit.sigmas[i])) << s.fit.names[i];
    EXPECT_LT(std::abs(d.extrapolated[i] - truths[i]), error) << s.fit.names[i] << ": extrapolation moves toward it";
    for (const RefinedFit& level : d.levels) EXPECT_TRUE(level.converged) << level.refined << " " << level.dt_s;
  }
  // Finer meshes are softer: the mesh refits raise E; smaller steps damp less numerically: they raise the damping.
  EXPECT_GT(d.levels[1].values[0], d.levels[0].values[0]);
  EXPECT_GT(d.levels[0].values[0], s.fit.values[0]);
  EXPECT_GT(d.levels[3].values[1], d.levels[2].values[1]);
  EXPECT_GT(d.simulations, 0);
  EXPECT_LE(d.simulations, s.simulations / 2) << "the estimate must cost less than the fit";
}

}  // namespace
}  // namespace softlab
