#include "softlab/sim/gait.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "softlab/sim/gait_run.h"
#include "softlab/sim/robot_world.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/parallel.h"

namespace softlab {
namespace {

// One gait on softlab's engines, with the solver's totals.
template <typename Sample>
GaitResult RunGait(const RobotModel& model, const Gait& gait, const GaitOptions& options, Sample sample) {
  CheckGait(model, gait);
  RobotWorld world(model, {options.dt_s, options.solver_iterations, options.model});
  GaitResult result = RunGaitIn(&world, model, gait, options, sample);
  result.solver = world.SolverSummary();
  return result;
}

}  // namespace

bool IsActuatorOn(const Gait& gait, int actuator, double gait_time_s) {
  if (gait_time_s < 0) return false;
  const double on = gait.on_fraction[actuator], off = gait.off_fraction[actuator];
  double phase = gait_time_s / gait.period_s;
  phase -= std::floor(phase);
  if (on <= off) return phase >= on && phase < off;
  return phase >= on || phase < off;
}

double TimeToSwitch(const Gait& gait, int actuator, double gait_time_s) {
  const double on = gait.on_fraction[actuator], off = gait.off_fraction[actuator];
  if (on == off) return std::numeric_limits<double>::infinity();
  if (gait_time_s < 0) {
    if (IsActuatorOn(gait, actuator, 0.0)) return -gait_time_s;
    return -gait_time_s + TimeToSwitch(gait, actuator, 0.0);
  }
  double phase = gait_time_s / gait.period_s;
  phase -= std::floor(phase);
  double next = 2.0;
  for (double boundary : {on, off}) {
    double ahead = boundary - phase;
    if (ahead <= 1e-12) ahead += 1.0;
    next = std::min(next, ahead);
  }
  return next * gait.period_s;
}

double DefaultGaitStep(RobotEngine engine) { return engine == RobotEngine::kSoftlabRigid ? 0.004 : 0.0005; }

bool GaitOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& what) {
    *error = what;
    return false;
  };
  if (!(dt_s > 0 && dt_s <= 0.05)) return fail("the step must be in (0, 50 ms], not " + FormatNumber(dt_s) + " s");
  if (solver_iterations < 1) return fail("solver iterations must be at least 1");
  if (!(settle_s >= 0)) return fail("the settling time must not be negative");
  if (warmup_periods < 0) return fail("warm-up periods must not be negative");
  if (periods < 1) return fail("at least one scored period is needed");
  if (!(max_speed_m_s > 0) || !(max_joint_error_m > 0)) return fail("blow-up limits must be positive");
  return true;
}

void CheckGait(const RobotModel& model, const Gait& gait) {
  const size_t n = model.actuators.size();
  if (gait.on_fraction.size() != n || gait.off_fraction.size() != n) {
    throw InputError("the gait switches " + std::to_string(gait.on_fraction.size()) + " actuators but robot '" +
                     model.name + "' has " + std::to_string(n));
  }
  if (!(gait.period_s > 0) || !std::isfinite(gait.period_s)) {
    throw InputError("the gait period must be positive, not " + FormatNumber(gait.period_s) + " s");
  }
  for (size_t i = 0; i < n; ++i) {
    for (double f : {gait.on_fraction[i], gait.off_fraction[i]}) {
      if (!(f >= 0 && f < 1)) {
        throw InputError("actuator '" + model.actuators[i].name + "': switching fractions must be in [0, 1), not " +
                         FormatNumber(f));
      }
    }
  }
}

GaitResult EvaluateGait(const RobotModel& model, const Gait& gait, const GaitOptions& options) {
  return RunGait(model, gait, options, [](const RobotWorld&) {});
}

GaitTrace TraceGait(const RobotModel& model, const Gait& gait, const GaitOptions& options, double sample_rate_hz) {
  if (!(sample_rate_hz > 0)) throw InputError("the sample rate must be positive");
  // Samples at exactly k / rate: the state after every step, interpolated
  // between the steps around each sample time (linearly, rotations by slerp),
  // so the rate holds whether or not the step divides the sample period.
  struct State {
    double time_s{0.0};
    std::vector<Eigen::Vector3d> markers;
    std::vector<BodyPose> bodies;
  };
  auto state_of = [&](const RobotWorld& world) {
    State state;
    state.time_s = world.time_s();
    for (size_t i = 0; i < model.markers.size(); ++i) {
      state.markers.push_back(world.MarkerPosition(static_cast<int>(i)));
    }
    for (size_t i = 0; i < model.bodies.size(); ++i) {
      state.bodies.push_back({world.BodyPosition(static_cast<int>(i)), world.BodyRotation(static_cast<int>(i))});
    }
    return state;
  };
  GaitTrace trace;
  State previous;
  long next = 0;  // the next sample's index
  auto sample = [&](const RobotWorld& world) {
    const State now = state_of(world);
    if (next == 0) previous = now;
    for (double t = next / sample_rate_hz; t <= now.time_s + 1e-9; t = ++next / sample_rate_hz) {
      const double span = now.time_s - previous.time_s;
      const double w = span > 0 ? (t - previous.time_s) / span : 1.0;
      trace.time_s.push_back(t);
      std::vector<Eigen::Vector3d> markers;
      for (size_t i = 0; i < now.markers.size(); ++i) {
        markers.push_back((1 - w) * previous.markers[i] + w * now.markers[i]);
      }
      trace.markers.push_back(markers);
      std::vector<BodyPose> bodies;
      for (size_t i = 0; i < now.bodies.size(); ++i) {
        bodies.push_back({(1 - w) * previous.bodies[i].position_m + w * now.bodies[i].position_m,
                          previous.bodies[i].rotation.slerp(w, now.bodies[i].rotation)});
      }
      trace.bodies.push_back(bodies);
      std::vector<bool> on;
      for (size_t i = 0; i < model.actuators.size(); ++i) {
        on.push_back(IsActuatorOn(gait, static_cast<int>(i), t - options.settle_s));
      }
      trace.actuators_on.push_back(on);
    }
    previous = now;
  };
  trace.result = RunGait(model, gait, options, sample);
  return trace;
}

std::string MarkerTraceCsv(const std::vector<std::string>& names, const std::vector<double>& time_s,
                           const std::vector<std::vector<Eigen::Vector3d>>& markers) {
  CsvTable table;
  table.header.push_back("time_s");
  for (const std::string& name : names) {
    for (const char* axis : {"_x", "_y", "_z"}) table.header.push_back(name + axis);
  }
  for (size_t s = 0; s < time_s.size(); ++s) {
    std::vector<std::string> row{FormatNumber(time_s[s])};
    for (const Eigen::Vector3d& p : markers[s]) {
      for (int k = 0; k < 3; ++k) row.push_back(FormatNumber(p[k]));
    }
    table.rows.push_back(row);
  }
  return table.ToString();
}

std::string TraceCsv(const RobotModel& model, const GaitTrace& trace) {
  std::vector<std::string> names;
  for (const RobotMarker& marker : model.markers) names.push_back(marker.name);
  return MarkerTraceCsv(names, trace.time_s, trace.markers);
}

std::vector<GaitResult> SweepPeriod(const RobotModel& model, const Gait& gait, const GaitOptions& options,
                                    const std::vector<double>& scales, int threads) {
  CheckGait(model, gait);
  for (double scale : scales) {
    if (!(scale > 0)) throw InputError("period scales must be positive, not " + FormatNumber(scale));
  }
  std::vector<GaitResult> results(scales.size());
  ParallelFor(static_cast<int>(scales.size()), threads, [&](int i) {
    Gait scaled = gait;
    scaled.period_s *= scales[i];
    results[i] = EvaluateGait(model, scaled, options);
  });
  return results;
}

}  // namespace softlab
