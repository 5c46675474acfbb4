#pragma once
// The schedule and scoring of one gait evaluation, on any world with
// RobotWorld's stepping interface: what EvaluateGait and TraceGait run on
// softlab's engines, and what a peer simulator runs to be scored the same
// way (bench/lumped_peer). The world needs SetActuator(i, on,
// switch_after_s), Step(), CheckHealth(max_speed_m_s, max_joint_error_m)
// and CenterOfMass().

#include <cmath>
#include <limits>
#include <string>

#include "softlab/sim/gait.h"

namespace softlab {

/// Settles, warms up and runs the scored periods on `world`, calling
/// sample(world) at t = 0 and after every step. The valves switch at the
/// gait's times (passed to the world as a switch within the step), and the
/// travel is scored between the exact start and end of the scored periods,
/// the centre of mass interpolated between steps. A blow-up (checked every
/// 10 steps) ends the run with failed = true; it never throws for one.
template <typename World, typename Sample>
GaitResult RunGaitIn(World* world, const RobotModel& model, const Gait& gait, const GaitOptions& options,
                     Sample sample) {
  CheckGait(model, gait);
  const double h = options.dt_s;
  const double score_from = options.settle_s + options.warmup_periods * gait.period_s;
  const double score_to = options.duration_s(gait);
  const long total = static_cast<long>(std::ceil(score_to / h - 1e-9));
  GaitResult result;
  Eigen::Vector3d previous = world->CenterOfMass(), start = previous, end = previous;
  sample(*world);
  for (long step = 0; step < total; ++step) {
    const double gait_time = step * h - options.settle_s;
    for (size_t i = 0; i < model.actuators.size(); ++i) {
      const int a = static_cast<int>(i);
      const double next = TimeToSwitch(gait, a, gait_time);
      world->SetActuator(a, gait_time >= 0 && IsActuatorOn(gait, a, gait_time),
                         next < h ? next : std::numeric_limits<double>::infinity());
    }
    world->Step();
    result.steps = step + 1;
    // Checking every 10 steps catches a blow-up long before it can turn into
    // a plausible-looking distance.
    if ((step + 1) % 10 == 0 || step + 1 == total) {
      const std::string problem = world->CheckHealth(options.max_speed_m_s, options.max_joint_error_m);
      if (!problem.empty()) {
        result.failed = true;
        result.failure = problem;
        break;
      }
    }
    const Eigen::Vector3d now = world->CenterOfMass();
    const double t0 = step * h, t1 = (step + 1) * h;
    if (t0 <= score_from && score_from <= t1) start = previous + (now - previous) * ((score_from - t0) / h);
    if (t0 <= score_to && score_to <= t1) end = previous + (now - previous) * ((score_to - t0) / h);
    previous = now;
    sample(*world);
  }
  result.simulated_s = result.steps * h;
  if (!result.failed) {
    const Eigen::Vector3d travel = end - start;
    result.distance_m = travel.x();
    result.lateral_m = travel.y();
    result.distance_per_period_m = travel.x() / options.periods;
  }
  return result;
}

}  // namespace softlab
