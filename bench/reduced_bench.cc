// The reduced body against softlab-fem on the bundled caterpillar: trains a
// reduced body (soft_reduction.h: waves both ways, single wires, random
// switching), then runs both bodies side by side under activity not used in
// training (a tail-to-head wave of 0.35 s phases, and random switching of
// another seed) and prints the markers' RMS difference, the leading edge's
// and the centre of mass's travel on each, and each body's steps per second.
// Run: build/bench/reduced_bench [MODES | FILE.reduced] [CUBATURE_TOLERANCE] [SECONDS] [FRICTION_VELOCITY] [FRICTION_PASSES]
//                               [NEWTON_TOLERANCE] [all: every element, no cubature | ecsw]
//                               [GROUND_STIFFNESS: a multiple of the default]

#include <cstdio>
#include <cstdlib>
#include <string>

#include "softlab/sim/reduced_file.h"
#include "softlab/sim/soft_reduction.h"

using namespace softlab;

int main(int argc, char** argv) {
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  ReductionOptions options;
  if (argc > 1) options.modes = std::atoi(argv[1]);
  if (argc > 2) options.cubature_tolerance = std::atof(argv[2]);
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
  if (argc > 8) {  // the ground's stiffness, a multiple of the default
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
  std::printf("caterpillar, %d nodes: %d training runs of %.1f s, %d snapshots, %d modes (%.6f of the energy), "
              "%d cubature elements of %d (training error %.2e), %.1f s\n",
              model.num_nodes(), report.runs, options.seconds, report.snapshots, report.modes, report.energy_captured,
              report.elements, static_cast<int>(reduced->full->T.rows()), report.cubature_error, report.seconds);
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
