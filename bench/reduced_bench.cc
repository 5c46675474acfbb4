// The reduced body against softlab-fem on the bundled caterpillar: trains a
// reduced body (soft_reduction.h: waves both ways, single wires, random
// switching), then runs both bodies side by side under activity not used in
// training (a tail-to-head wave of 0.35 s phases, and random switching of
// another seed) and prints the markers' RMS difference, the leading edge's
// and the centre of mass's travel on each, and each body's steps per second.
// Or: build/bench/reduced_bench sweep [SECONDS] [PNG]: 12 to 60 components, with the underside's modes and
// without, a table and a plot. SOFTLAB_GROUND_MODES=N sets the underside's modes of a training run.
// Run: build/bench/reduced_bench [MODES | FILE.reduced] [CUBATURE_TOLERANCE] [SECONDS] [FRICTION_VELOCITY]
//                               [FRICTION_PASSES]
//                               [NEWTON_TOLERANCE] [all: every element, no cubature | ecsw]
//                               [GROUND_STIFFNESS: a multiple of the default] [DT (s)]

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "softlab/reports/plot.h"
#include "softlab/sim/reduced_file.h"
#include "softlab/sim/soft_reduction.h"
#include "softlab/sim/soft_world.h"

using namespace softlab;

namespace {

// How accuracy and speed change with the modes: reduced bodies of 12 to 60
// principal components, with the underside's 8 modes and without (ECSW at
// 1%), against softlab-fem on both held-out activities over `seconds`; a
// table on stdout, and a plot of each one's travel error and markers' RMS
// against its speed-up.
int Sweep(const SoftRobotModel& model, double seconds, const std::string& png) {
  std::printf("| modes: components + underside | cubature elements | training (s) | wave: markers RMS (max) | wave: "
              "centre-of-mass travel, softlab-fem / reduced | random: markers RMS | steps/s, softlab-fem / reduced "
              "(wave; random) | Newton iterations a step |\n|---|---|---|---|---|---|---|---|\n");
  PlotSeries rms[2] = {{"markers' RMS difference (micrometres), components only", {}, {}, true},
                       {"the same with the underside's 8 modes", {}, {}, true}};
  PlotSeries travel[2] = {{"centre-of-mass travel over softlab-fem's (% more), components only", {}, {}, true},
                          {"the same with the underside's 8 modes", {}, {}, true}};
  for (const auto& [modes, ground] : std::vector<std::pair<int, int>>{
           {12, 0}, {24, 0}, {40, 0}, {60, 0}, {12, 8}, {24, 8}, {40, 8}}) {
    ReductionOptions options;
    options.modes = modes;
    options.ground_modes = ground;
    ReductionReport report;
    const auto reduced = ReduceSoftRobot(model, options, 5, &report);
    ReducedComparison c[2];
    for (int which = 0; which < 2; ++which) {
      c[which] = CompareWithFull(model, reduced, [&](double t) { return HeldOutActivity(model, which, t); }, seconds);
    }
    std::printf("| %d + %d | %d | %.1f | %.3f (%.3f) mm | %+.3f / %+.3f mm | %.3f mm | %.0f / %.0f (%.1fx); %.0f / "
                "%.0f (%.1fx) | %.2f; %.2f |\n",
                modes, report.ground_modes, report.elements, report.seconds, c[0].marker_rms_m * 1e3,
                c[0].marker_max_m * 1e3,
                c[0].com_full_m * 1e3, c[0].com_reduced_m * 1e3, c[1].marker_rms_m * 1e3, c[0].full_steps_per_s,
                c[0].reduced_steps_per_s, c[0].reduced_steps_per_s / c[0].full_steps_per_s, c[1].full_steps_per_s,
                c[1].reduced_steps_per_s, c[1].reduced_steps_per_s / c[1].full_steps_per_s, c[0].reduced_iterations,
                c[1].reduced_iterations);
    std::fflush(stdout);
    const double speedup = c[0].reduced_steps_per_s / c[0].full_steps_per_s;
    const int with = ground > 0 ? 1 : 0;
    rms[with].x.push_back(speedup);
    rms[with].y.push_back(c[0].marker_rms_m * 1e6);
    travel[with].x.push_back(speedup);
    travel[with].y.push_back(100 * (c[0].com_reduced_m - c[0].com_full_m) / std::abs(c[0].com_full_m));
  }
  travel[0].dashed = travel[1].dashed = true;
  Plot plot;
  plot.title = "Reduced caterpillar, 12 to 60 components (right to left), held-out wave";
  plot.x_label = "speed-up over softlab-fem (x)";
  plot.y_label = "difference from softlab-fem (um; %)";
  plot.series = {rms[0], rms[1], travel[0], travel[1]};
  WritePlotPng(plot, png);
  std::printf("-> %s\n", png.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  if (argc > 1 && std::string(argv[1]) == "sweep") {
    return Sweep(model, argc > 2 ? std::atof(argv[2]) : 5.0, argc > 3 ? argv[3] : "reduced_modes.png");
  }
  ReductionOptions options;
  if (argc > 1) options.modes = std::atoi(argv[1]);
  if (argc > 2) options.cubature_tolerance = std::atof(argv[2]);
  // The underside's modes besides (default: ReductionOptions'); SOFTLAB_GROUND_MODES=0 for none.
  if (const char* ground = std::getenv("SOFTLAB_GROUND_MODES")) options.ground_modes = std::atoi(ground);
  const double seconds = argc > 3 ? std::atof(argv[3]) : 10.0;
  ReductionReport report;
  std::shared_ptr<const ReducedBodyModel> reduced;
  const std::string first = argc > 1 ? argv[1] : "";
  if (first.size() > 8 && first.substr(first.size() - 8) == ".reduced") {  // made by softlab reduce
    const ReducedFile file = ReadReducedFile(first, model);
    report = file.report;
    options = file.training;
    reduced = MakeReducedBodyModel(file.body->full, file.body->modes, file.body->cubature, options.body);
  } else {
    reduced = ReduceSoftRobot(model, options, 5, &report);
  }
  {
    ReducedBodyOptions body = reduced->options;
    if (argc > 4) body.friction_velocity_m_s = std::atof(argv[4]);
    if (argc > 5) body.friction_passes = std::atoi(argv[5]);
    if (argc > 6) body.tolerance = std::atof(argv[6]);
    reduced = MakeReducedBodyModel(reduced->full, reduced->modes, reduced->cubature, body);
  }
  if (argc > 9) {  // another step: the same modes and cubature on the full model at that step
    const double dt = std::atof(argv[9]);
    reduced = MakeReducedBodyModel(SoftFemBodyModel(model, dt, SoftSimOptions().softlab_fem_tolerance),
                                   reduced->modes, reduced->cubature, reduced->options);
  }
  if (argc > 8 && std::atof(argv[8]) != 1) {  // the ground's stiffness, a multiple of the default
    ReducedBodyOptions body = reduced->options;
    body.contact_stiffness_n_m = reduced->contact_stiffness_n_m * std::atof(argv[8]);
    reduced = MakeReducedBodyModel(reduced->full, reduced->modes, reduced->cubature, body);
  }
  if (argc > 7 && std::string(argv[7]) == "all") {  // the whole mesh in place of the cubature: the modes' own error
    Cubature every;
    for (int e = 0; e < reduced->full->T.rows(); ++e) {
      every.elements.push_back(e);
      every.weights.push_back(1.0);
    }
    reduced = MakeReducedBodyModel(reduced->full, reduced->modes, every, reduced->options);
    report.elements = static_cast<int>(every.elements.size());
  }
  std::printf("caterpillar, %d nodes: %d training runs of %.1f s, %d snapshots, %d modes (%d principal components "
              "with %.6f of the energy, %d of the underside), %d cubature elements of %d (training error %.2e), "
              "%.1f s\n",
              model.num_nodes(), report.runs, options.seconds, report.snapshots, report.modes,
              report.modes - report.ground_modes, report.energy_captured, report.ground_modes, report.elements,
              static_cast<int>(reduced->full->T.rows()), report.cubature_error, report.seconds);
  for (const std::string& f : report.failures) std::printf("  training run failed: %s\n", f.c_str());
  for (int which = 0; which < 2; ++which) {
    const ReducedComparison c =
        CompareWithFull(model, reduced, [&](double t) { return HeldOutActivity(model, which, t); }, seconds);
    std::printf("\n%s, %.1f s:%s%s\n", which == 0 ? "wave of 0.35 s phases, tail to head" : "random switching (seed 99)",
                seconds, c.failure.empty() ? "" : " reduced failed: ", c.failure.c_str());
    std::printf("  markers: RMS difference %.4f mm, largest %.4f mm\n", c.marker_rms_m * 1e3, c.marker_max_m * 1e3);
    std::printf("  leading edge: softlab-fem %+.4f mm, reduced %+.4f mm; centre of mass %+.4f / %+.4f mm\n",
                c.lead_full_m * 1e3, c.lead_reduced_m * 1e3, c.com_full_m * 1e3, c.com_reduced_m * 1e3);
    std::printf("  steps/s: softlab-fem %.1f, reduced %.1f (%.1fx); reduced: %.2f Newton iterations a step\n",
                c.full_steps_per_s, c.reduced_steps_per_s, c.reduced_steps_per_s / c.full_steps_per_s,
                c.reduced_iterations);
    std::fflush(stdout);
  }
  return 0;
}
