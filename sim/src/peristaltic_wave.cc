#include "softlab/sim/peristaltic_wave.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <vector>

#include "softlab/core/error.h"

namespace softlab {

bool PeristalticWaveOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(phase_s > 0) || !std::isfinite(phase_s)) {
    why << "the wave's phase must be positive (got " << phase_s << " s)";
  } else if (!(seconds > 0) || !std::isfinite(seconds)) {
    why << "the wave's duration must be positive (got " << seconds << " s)";
  } else if (!(settle_s >= 0) || !std::isfinite(settle_s)) {
    why << "the settling time must be zero or positive (got " << settle_s << " s)";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

PeristalticWaveResult RunPeristalticWave(const SoftRobotModel& model, const SoftSimOptions& sim,
                                         const PeristalticWaveOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError(error);
  const int groups = static_cast<int>(model.groups.size());
  if (groups == 0) throw InputError("soft robot '" + model.name + "' has no muscle groups for a wave");
  SoftRobotWorld world(model, sim);
  const double dt = world.dt_s();
  const long settle = std::lround(options.settle_s / dt), steps = std::lround(options.seconds / dt);
  PeristalticWaveResult r;
  for (long s = 0; s < settle && r.failure.empty(); ++s) {
    world.Step();
    r.failure = world.CheckHealth();
  }
  if (!r.failure.empty()) {
    r.failure = "while settling: " + r.failure;
    return r;
  }
  const double edge0 = world.LeadingEdgeX(), com0 = world.CenterOfMass().x();
  std::vector<double> rest(model.muscles.size());
  for (size_t m = 0; m < rest.size(); ++m) rest[m] = world.MuscleLength(static_cast<int>(m));
  double contraction_sum = 0;
  long contraction_samples = 0;
  const auto start = std::chrono::steady_clock::now();
  for (long s = 0; s < steps && r.failure.empty(); ++s) {
    const long phase = std::lround(std::floor(s * dt / options.phase_s));
    const int slot = static_cast<int>(phase % (groups + 1));  // the last slot rests
    const int active = slot == groups ? -1 : (options.tail_to_head ? slot : groups - 1 - slot);
    for (int g = 0; g < groups; ++g) {
      for (int m : model.groups[g]) world.SetMuscle(m, g == active);
    }
    world.Step();
    // The heated group's contraction at the end of its phase.
    const long next = std::lround(std::floor((s + 1) * dt / options.phase_s));
    if (active >= 0 && next != phase) {
      for (int m : model.groups[active]) contraction_sum += rest[m] - world.MuscleLength(m);
      contraction_samples += static_cast<long>(model.groups[active].size());
      if (active == (options.tail_to_head ? groups - 1 : 0)) ++r.waves;
    }
    r.failure = world.CheckHealth();
  }
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  r.simulated_s = world.time_s();
  r.travel_m = world.LeadingEdgeX() - edge0;
  r.com_travel_m = world.CenterOfMass().x() - com0;
  r.contraction_m = contraction_samples > 0 ? contraction_sum / contraction_samples : 0.0;
  if (const FemTotals* totals = world.SolverTotals()) r.solver = *totals;
  return r;
}

}  // namespace softlab
