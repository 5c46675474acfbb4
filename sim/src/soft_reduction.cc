#include "softlab/sim/soft_reduction.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/parallel.h"
#include "softlab/core/random.h"
#include "softlab/sim/soft_world.h"

namespace softlab {

bool ReductionOptions::IsValid(std::string* error) const {
  std::ostringstream why;
  if (modes < 1) {
    why << "at least one mode is needed (got " << modes << ")";
  } else if (ground_modes < 0) {
    why << "ground modes must be 0 or more (got " << ground_modes << ")";
  } else if (!(cubature_tolerance > 0 && cubature_tolerance < 1) || max_elements < 1 || max_cubature_shapes < 1) {
    why << "the cubature's tolerance must be in (0, 1) and its limits positive";
  } else if (!(seconds > 0) || !(dt_s > 0) || stride < 1) {
    why << "training seconds, step and stride must be positive";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

std::vector<bool> TrainingActivity(const SoftRobotModel& model, int run, double t_s, uint64_t seed) {
  const int muscles = static_cast<int>(model.muscles.size());
  std::vector<bool> on(muscles, false);
  const int groups = static_cast<int>(model.groups.size());
  if (run <= 1 && groups > 0) {
    const int slot = static_cast<int>(std::floor(t_s / 0.5)) % (groups + 1);  // the last slot rests
    const int active = slot == groups ? -1 : (run == 0 ? slot : groups - 1 - slot);
    if (active >= 0) {
      for (int m : model.groups[active]) on[m] = true;
    }
  } else if (run == 2) {
    on[static_cast<int>(std::floor(t_s / 0.3)) % muscles] = true;
  } else {
    // A fresh stream per window: the same activity whatever was asked before.
    const long window = static_cast<long>(std::floor(t_s / 0.2));
    Random random(seed * 1000003ULL + static_cast<uint64_t>(run) * 7919ULL + static_cast<uint64_t>(window));
    for (int m = 0; m < muscles; ++m) on[m] = random.Uniform() < 0.3;
  }
  return on;
}

std::shared_ptr<const ReducedBodyModel> ReduceSoftRobot(const SoftRobotModel& model, const ReductionOptions& options,
                                                        int runs, ReductionReport* report) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.IsValid(&error)) throw InputError("reduce: " + error);
  if (model.muscles.empty()) throw InputError("reduce: soft robot '" + model.name + "' has no muscles");
  if (runs < 1) throw InputError("reduce: at least one training run is needed");
  const auto full = SoftFemBodyModel(model, options.dt_s, SoftSimOptions().softlab_fem_tolerance);
  SoftSimOptions sim;
  sim.body = SoftBodyKind::kSoftlabFem;
  sim.dt_s = options.dt_s;
  std::vector<std::vector<Eigen::VectorXd>> snapshots(runs);
  std::vector<std::string> failures(runs);
  ParallelFor(runs, options.threads, [&](int run) {
    SoftRobotWorld world(model, sim);
    const long settle = std::lround(0.25 / options.dt_s), steps = std::lround(options.seconds / options.dt_s);
    for (long s = 0; s < settle + steps; ++s) {
      if (s >= settle) {
        const std::vector<bool> on = TrainingActivity(model, run, (s - settle) * options.dt_s, options.seed);
        for (size_t m = 0; m < on.size(); ++m) world.SetMuscle(static_cast<int>(m), on[m]);
      }
      world.Step();
      const std::string health = world.CheckHealth();
      if (!health.empty()) {
        failures[run] = "run " + std::to_string(run) + ": " + health;
        break;
      }
      if ((s + 1) % options.stride == 0) snapshots[run].push_back(LocalDisplacement(*full, world.NodePositions()));
    }
  });
  std::vector<Eigen::VectorXd> all;
  ReductionReport r;
  r.runs = runs;
  for (int run = 0; run < runs; ++run) {
    all.insert(all.end(), snapshots[run].begin(), snapshots[run].end());
    if (!failures[run].empty()) r.failures.push_back(failures[run]);
  }
  PodModes pod = ComputePodModes(*full, all, options.modes);
  int ground_modes = 0;
  if (options.ground_modes > 0) {
    // The nodes of the body's underside: the surface within 1 mm of its lowest point at rest.
    std::vector<int> underside;
    const double lowest = full->rest.col(2).minCoeff();
    for (int i = 0; i < full->num_nodes; ++i) {
      if (full->rest(i, 2) < lowest + 1e-3) underside.push_back(i);
    }
    const Eigen::MatrixXd extra = GroundResponseModes(*full, pod.modes, underside, options.ground_modes);
    Eigen::MatrixXd both(pod.modes.rows(), pod.modes.cols() + extra.cols());
    both << pod.modes, extra;
    ground_modes = static_cast<int>(extra.cols());
    pod.modes = both;
  }
  // The snapshots' shapes in the modes (mass-weighted projection), evenly thinned for the cubature.
  std::vector<Eigen::VectorXd> shapes;
  const size_t every = std::max<size_t>(1, all.size() / static_cast<size_t>(options.max_cubature_shapes));
  for (size_t s = 0; s < all.size(); s += every) shapes.push_back(ModalCoordinates(*full, pod.modes, all[s]));
  const Cubature cubature = EcswCubature(*full, pod.modes, shapes, options.cubature_tolerance, options.max_elements);
  r.snapshots = static_cast<int>(all.size());
  r.ground_modes = ground_modes;
  r.modes = static_cast<int>(pod.modes.cols());
  r.energy_captured = pod.energy_captured;
  r.elements = static_cast<int>(cubature.elements.size());
  r.cubature_error = cubature.training_error;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (report != nullptr) *report = r;
  return MakeReducedBodyModel(full, pod.modes, cubature, options.body);
}

std::vector<bool> HeldOutActivity(const SoftRobotModel& model, int which, double t_s) {
  if (which == 1) return TrainingActivity(model, 3, t_s, 99);
  std::vector<bool> on(model.muscles.size(), false);
  const int groups = static_cast<int>(model.groups.size());
  if (groups == 0) return on;
  const int slot = static_cast<int>(std::floor(t_s / 0.35)) % (groups + 1);
  if (slot < groups) {
    for (int m : model.groups[slot]) on[m] = true;
  }
  return on;
}

ReducedComparison CompareWithFull(const SoftRobotModel& model, std::shared_ptr<const ReducedBodyModel> reduced,
                                  const MuscleActivity& activity, double seconds) {
  SoftSimOptions full_sim, reduced_sim;
  reduced_sim.body = SoftBodyKind::kReduced;
  reduced_sim.reduced = std::move(reduced);
  full_sim.body = SoftBodyKind::kSoftlabFem;
  SoftRobotWorld b(model, reduced_sim);
  full_sim.dt_s = b.dt_s();
  SoftRobotWorld a(model, full_sim);
  const double dt = b.dt_s();
  const long settle = std::lround(0.25 / dt), steps = std::lround(seconds / dt);
  ReducedComparison c;
  c.seconds = steps * dt;
  double wall_a = 0, wall_b = 0, squares = 0, lead_a0 = 0, lead_b0 = 0, com_a0 = 0, com_b0 = 0;
  long samples = 0;
  using Clock = std::chrono::steady_clock;
  for (long s = 0; s < settle + steps; ++s) {
    if (s == settle) {
      lead_a0 = a.LeadingEdgeX();
      lead_b0 = b.LeadingEdgeX();
      com_a0 = a.CenterOfMass().x();
      com_b0 = b.CenterOfMass().x();
    }
    if (s >= settle) {
      const std::vector<bool> on = activity((s - settle) * dt);
      for (size_t m = 0; m < on.size(); ++m) {
        a.SetMuscle(static_cast<int>(m), on[m]);
        b.SetMuscle(static_cast<int>(m), on[m]);
      }
    }
    auto t0 = Clock::now();
    a.Step();
    auto t1 = Clock::now();
    b.Step();
    auto t2 = Clock::now();
    wall_a += std::chrono::duration<double>(t1 - t0).count();
    wall_b += std::chrono::duration<double>(t2 - t1).count();
    c.failure = b.CheckHealth();
    if (!c.failure.empty()) break;
    for (size_t k = 0; k < model.markers.size(); ++k) {
      const double d = (a.MarkerPosition(static_cast<int>(k)) - b.MarkerPosition(static_cast<int>(k))).norm();
      squares += d * d;
      c.marker_max_m = std::max(c.marker_max_m, d);
      ++samples;
    }
  }
  c.marker_rms_m = std::sqrt(squares / std::max(samples, 1L));
  c.lead_full_m = a.LeadingEdgeX() - lead_a0;
  c.lead_reduced_m = b.LeadingEdgeX() - lead_b0;
  c.com_full_m = a.CenterOfMass().x() - com_a0;
  c.com_reduced_m = b.CenterOfMass().x() - com_b0;
  c.full_steps_per_s = (settle + steps) / std::max(wall_a, 1e-12);
  c.reduced_steps_per_s = (settle + steps) / std::max(wall_b, 1e-12);
  c.reduced_iterations = static_cast<double>(b.Reduced()->total_iterations()) / std::max(b.Reduced()->steps(), 1L);
  return c;
}

}  // namespace softlab
