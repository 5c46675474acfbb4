// The reduced body against softlab-fem on the bundled caterpillar: trains a
// reduced body (soft_reduction.h: waves both ways, single wires, random
// switching), then runs both bodies side by side under activity not used in
// training (a tail-to-head wave of 0.35 s phases, and random switching of
// another seed) and prints the markers' RMS difference, the leading edge's
// and the centre of mass's travel on each, and each body's steps per second.
// Run: build/bench/reduced_bench [MODES] [CUBATURE_TOLERANCE] [SECONDS] [FRICTION_VELOCITY] [FRICTION_PASSES]
//                               [NEWTON_TOLERANCE]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "softlab/sim/soft_reduction.h"
#include "softlab/sim/soft_world.h"

using namespace softlab;

namespace {

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// Held-out activity: 0 a tail-to-head wave of 0.35 s phases, 1 random switching of seed 99.
std::vector<bool> HeldOut(const SoftRobotModel& model, int which, double t) {
  if (which == 1) return TrainingActivity(model, 3, t, 99);
  std::vector<bool> on(model.muscles.size(), false);
  const int groups = static_cast<int>(model.groups.size());
  const int slot = static_cast<int>(std::floor(t / 0.35)) % (groups + 1);
  if (slot < groups) {
    for (int m : model.groups[slot]) on[m] = true;
  }
  return on;
}

}  // namespace

int main(int argc, char** argv) {
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  ReductionOptions options;
  if (argc > 1) options.modes = std::atoi(argv[1]);
  if (argc > 2) options.cubature_tolerance = std::atof(argv[2]);
  const double seconds = argc > 3 ? std::atof(argv[3]) : 10.0;
  if (argc > 4) options.body.friction_velocity_m_s = std::atof(argv[4]);
  if (argc > 5) options.body.friction_passes = std::atoi(argv[5]);
  if (argc > 6) options.body.tolerance = std::atof(argv[6]);
  ReductionReport report;
  const auto reduced = ReduceSoftRobot(model, options, 5, &report);
  std::printf("caterpillar, %d nodes: %d training runs of %.1f s, %d snapshots, %d modes (%.6f of the energy), "
              "%d cubature elements of %d (training error %.2e), %.1f s\n",
              model.num_nodes(), report.runs, options.seconds, report.snapshots, report.modes, report.energy_captured,
              report.elements, static_cast<int>(reduced->full->T.rows()), report.cubature_error, report.seconds);
  for (const std::string& f : report.failures) std::printf("  training run failed: %s\n", f.c_str());
  for (int which = 0; which < 2; ++which) {
    SoftSimOptions full_sim, reduced_sim;
    full_sim.body = SoftBodyKind::kSoftlabFem;
    full_sim.dt_s = options.dt_s;
    reduced_sim.body = SoftBodyKind::kReduced;
    reduced_sim.reduced = reduced;
    SoftRobotWorld a(model, full_sim), b(model, reduced_sim);
    const long settle = std::lround(0.25 / options.dt_s), steps = std::lround(seconds / options.dt_s);
    double wall_a = 0, wall_b = 0, squares = 0, worst = 0;
    long samples = 0;
    double lead_a0 = 0, lead_b0 = 0, com_a0 = 0, com_b0 = 0;
    std::string failure;
    for (long s = 0; s < settle + steps && failure.empty(); ++s) {
      if (s == settle) {
        lead_a0 = a.LeadingEdgeX();
        lead_b0 = b.LeadingEdgeX();
        com_a0 = a.CenterOfMass().x();
        com_b0 = b.CenterOfMass().x();
      }
      if (s >= settle) {
        const std::vector<bool> on = HeldOut(model, which, (s - settle) * options.dt_s);
        for (size_t m = 0; m < on.size(); ++m) {
          a.SetMuscle(static_cast<int>(m), on[m]);
          b.SetMuscle(static_cast<int>(m), on[m]);
        }
      }
      double t0 = Now();
      a.Step();
      wall_a += Now() - t0;
      t0 = Now();
      b.Step();
      wall_b += Now() - t0;
      failure = b.CheckHealth();
      for (size_t k = 0; k < model.markers.size(); ++k) {
        const double d = (a.MarkerPosition(static_cast<int>(k)) - b.MarkerPosition(static_cast<int>(k))).norm();
        squares += d * d;
        worst = std::max(worst, d);
        ++samples;
      }
    }
    std::printf("\n%s, %.1f s:%s%s\n", which == 0 ? "wave of 0.35 s phases, tail to head" : "random switching (seed 99)",
                seconds, failure.empty() ? "" : " reduced failed: ", failure.c_str());
    std::printf("  markers: RMS difference %.4f mm, largest %.4f mm\n", std::sqrt(squares / std::max(samples, 1L)) * 1e3,
                worst * 1e3);
    std::printf("  leading edge: softlab-fem %+.4f mm, reduced %+.4f mm; centre of mass %+.4f / %+.4f mm\n",
                (a.LeadingEdgeX() - lead_a0) * 1e3, (b.LeadingEdgeX() - lead_b0) * 1e3,
                (a.CenterOfMass().x() - com_a0) * 1e3, (b.CenterOfMass().x() - com_b0) * 1e3);
    std::printf("  steps/s: softlab-fem %.1f, reduced %.1f (%.1fx)\n", (settle + steps) / wall_a,
                (settle + steps) / wall_b, wall_a / wall_b);
    std::fflush(stdout);
  }
  return 0;
}
