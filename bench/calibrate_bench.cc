// Calibration speed: tensile fits per second (SRMD Ecoflex 00-30, Neo-Hookean),
// the three-sheet FEM creep fit (time and simulations, goal under a minute on
// 2 cores), the same fit on softlab-fem (goal: E within 1%, 10x faster) and
// a pbd bridge fit. Run: build/bench/calibrate_bench

#include <chrono>
#include <cstdio>
#include <random>

#include "common/shared_data.h"
#include "softlab/calib/simulation_fit.h"
#include "softlab/calib/tensile_fit.h"
#include "softlab/calib/test_data.h"

namespace {

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// The paper's three sheets, 10 g, 69 kPa, damping 0.02 s, 1 s sampled every 20 ms, 1% noise.
std::vector<softlab::CreepCurve> ThreeSheets() {
  std::mt19937 random(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<softlab::CreepCurve> curves;
  for (const softlab::SpecimenSize& specimen :
       {softlab::SpecimenSize{0.005, 0.05, 0.20}, softlab::SpecimenSize{0.005, 0.10, 0.20},
        softlab::SpecimenSize{0.005, 0.05, 0.30}}) {
    softlab::StretchOptions setup;
    setup.specimen = specimen;
    setup.resolution = 4;
    setup.dt_s = 0.01;
    setup.duration_s = 1.0;
    setup.solver_tolerance = 1e-14;
    const softlab::StretchResult truth = softlab::RunStretch(setup);
    softlab::CreepCurve curve;
    curve.label = softlab::SpecimenLabel(specimen);
    curve.setup = setup;
    for (double t = 0.02; t <= 1.0 + 1e-9; t += 0.02) {
      curve.time_s.push_back(t);
      curve.length_m.push_back(softlab::InterpolateLength(truth.curve, t) +
                               0.01 * truth.summary.elongation_m * gauss(random));
    }
    curves.push_back(curve);
  }
  return curves;
}

}  // namespace

int main() {
  const std::string folder = softlab::testing::SharedDataDir("materials");
  if (!folder.empty()) {
    const softlab::MaterialTest test = softlab::ReadMaterialTest(folder + "/srmd_ecoflex_00-30.csv");
    const auto stretch = softlab::StretchOf(test), stress = softlab::NominalStressOf(test);
    const int fits = 200;
    const double t0 = Now();
    double e = 0;
    for (int i = 0; i < fits; ++i) e = softlab::FitTensile(stretch, stress, {}).youngs_modulus_pa;
    std::printf("tensile fit (Ecoflex 00-30, Neo-Hookean, %zu rows): %.0f fits/s, E = %.1f kPa\n", stretch.size(),
                fits / (Now() - t0), e / 1e3);
  }
  const auto curves = ThreeSheets();
  const softlab::SimulationFitSummary creep = softlab::FitCreepFem(curves, {});
  std::printf("three-sheet FEM creep fit: %.1f s, %d simulations, %d iterations; E = %.0f Pa (truth 69000), "
              "damping = %.4f s (truth 0.02)\n",
              creep.wall_seconds, creep.simulations, creep.iterations, creep.fit.values[0], creep.fit.values[1]);
  // The same curves fitted on softlab-fem (the same material mapping, so the same E).
  std::vector<softlab::CreepCurve> own_curves = curves;
  for (softlab::CreepCurve& c : own_curves) c.setup.model = softlab::StretchModel::kSoftlabFem;
  const softlab::SimulationFitSummary own = softlab::FitCreepFem(own_curves, {});
  std::printf("the same fit on softlab-fem: %.1f s (%.1fx faster), %d simulations, %d iterations; E = %.0f Pa "
              "(%+.2f%% from the fem fit), damping = %.4f s\n",
              own.wall_seconds, creep.wall_seconds / own.wall_seconds, own.simulations, own.iterations,
              own.fit.values[0], 100.0 * (own.fit.values[0] / creep.fit.values[0] - 1.0), own.fit.values[1]);
  std::vector<softlab::CreepCurve> target = {curves[0]};
  target[0].setup.model = softlab::StretchModel::kPbd;
  target[0].setup.pbd_iterations = 64;
  const softlab::SimulationFitSummary bridge = softlab::FitPbdBridge(target, {});
  std::printf("pbd bridge (0.5x5x20 cm, 64 iterations, dt 10 ms): %.1f s, %d simulations; stiffness %.4f, "
              "damping coefficient %.4f, RMSE %.3f mm\n",
              bridge.wall_seconds, bridge.simulations, bridge.fit.values[0], bridge.fit.values[1],
              bridge.fit.rmse * 1e3);
  // The discretisation estimate of each (calib/discretisation.h): its cost
  // beside the fit's, and the systematic part beside the statistical sigma.
  const struct {
    const char* name;
    const softlab::SimulationFitSummary* summary;
  } fits[] = {{"fem creep", &creep}, {"softlab-fem creep", &own}, {"pbd bridge", &bridge}};
  for (const auto& f : fits) {
    const softlab::DiscretisationError& d = f.summary->discretisation;
    if (!d.estimated) continue;
    std::printf("%s: the discretisation estimate took %d of the %d simulations, %.1f of %.1f s; %s = %.6g +/- %.3g "
                "(statistical) +/- %.3g (systematic)\n",
                f.name, d.simulations, f.summary->simulations, d.wall_seconds, f.summary->wall_seconds,
                f.summary->fit.names[0].c_str(), f.summary->fit.values[0], f.summary->fit.sigmas[0], d.systematic[0]);
    std::printf("%s", softlab::DiscretisationReport(d, f.summary->fit.names, f.summary->fit.values,
                                                    f.summary->fit.sigmas).c_str());
  }
  return 0;
}
