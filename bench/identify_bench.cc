// softlab identify's cost and accuracy, on stand-in robots perturbed by known
// scales and recorded as `softlab synthesize mocap` records them (100 Hz, a
// lead, 0.2 mm noise, 2% dropouts). Prints each scale against the truth, the
// simulations, the Ceres iterations and the wall time on this machine's cores.
//   pneumatic (the default): 10 hand-made gaits (waves of 0.6-1.5 s, one or
//     two chambers at a time), friction x 0.6, force x 0.8, modulus x 1.3
//     (synthesize's defaults); fitted with the default three parameters and
//     with all five, from three starts.
//   caterpillar: the hand-wired relay crawler (soft_gait.h) head first and
//     tail first, 3 s each on softlab-fem, friction x 0.7, cooling time x
//     1.25 (the rest as the model's); fitted with friction and the heating and
//     cooling times from one start (about 33 minutes on 2 cores).
// Run: build/bench/identify_bench [pneumatic|caterpillar]

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "softlab/calib/identify.h"

using namespace softlab;

namespace {

LogDegradation Degradation(double lead_s, int seed) {
  LogDegradation degradation;
  degradation.lead_s = lead_s;
  degradation.noise_m = 0.0002;
  degradation.gap_fraction = 0.02;
  degradation.seed = static_cast<uint64_t>(seed);
  return degradation;
}

template <class Model>
void Fit(const Model& model, const std::vector<IdentifyTrial>& trials, const RobotScales& truth,
         const std::vector<RobotParameter>& parameters, bool several_starts) {
  IdentifyOptions options;
  options.parameters = parameters;
  options.several_starts = several_starts;
  const IdentifyResult result = IdentifyRobot(model, trials, options);
  const std::vector<double> expected = ScalesOf(truth, parameters);
  std::printf("\n%zu parameters: %d simulations, %d iterations, %.1f s wall, RMSE %.4f mm (before %.4f mm)\n",
              parameters.size(), result.simulations, result.iterations, result.seconds, result.fit.rmse * 1e3,
              result.rmse_before_m[0] * 1e3);
  for (size_t i = 0; i < parameters.size(); ++i) {
    std::printf("  %-9s x %.4f +/- %.4f  (truth %.2f, error %+.2f%%)\n", RobotParameterName(parameters[i]),
                result.fit.values[i], result.fit.sigmas[i], expected[i],
                100 * (result.fit.values[i] / expected[i] - 1));
  }
  for (const std::string& warning : result.not_identifiable) std::printf("  not identifiable: %s\n", warning.c_str());
  std::fflush(stdout);
}

void Pneumatic() {
  const RobotModel model = ReadRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/pneumatic.json");
  RobotScales truth;
  truth.friction = 0.6;
  truth.force = 0.8;
  truth.stiffness = 1.3;
  std::vector<IdentifyTrial> trials;
  for (int t = 0; t < 10; ++t) {
    const double period = 0.6 + 0.1 * t;
    const double share = t % 2 == 0 ? 0.25 : 0.5;
    Gait gait{period, {}, {}};
    for (int i = 0; i < 4; ++i) {
      gait.on_fraction.push_back(i * 0.25);
      gait.off_fraction.push_back(std::fmod(i * 0.25 + share, 1.0));
    }
    GaitOptions options;
    options.periods = 3;
    char label[40];
    std::snprintf(label, sizeof label, "wave %.1f s", period);
    trials.push_back(StandInTrial(model, truth, gait, options, 100, Degradation(0.5, t + 1), label));
  }
  std::printf("pneumatic robot, %zu trials, truth: friction x 0.6, force x 0.8, stiffness x 1.3\n", trials.size());
  using P = RobotParameter;
  Fit(model, trials, truth, {P::kFriction, P::kForce, P::kStiffness}, true);
  Fit(model, trials, truth, {P::kFriction, P::kForce, P::kStiffness, P::kDamping, P::kDelay}, true);
}

void Caterpillar() {
  const SoftRobotModel model = ReadSoftRobotFile(SOFTLAB_SOURCE_DIR "/data/robots/caterpillar.json");
  RobotScales truth;
  truth.friction = 0.7;
  truth.cooling = 1.25;
  std::vector<IdentifyTrial> trials;
  for (bool head_first : {true, false}) {
    const HandWiredController relay = RelayController(model, head_first);
    SoftTrialGait gait;
    gait.snn = relay.options;
    gait.genes = relay.genes;
    gait.options.sim.body = SoftBodyKind::kSoftlabFem;
    gait.options.steps = 300;
    trials.push_back(StandInTrial(model, truth, gait, 100, Degradation(0.3, head_first ? 1 : 2),
                                  head_first ? "relay, head first" : "relay, tail first"));
  }
  std::printf("caterpillar on softlab-fem, %zu trials of 3 s, truth: friction x 0.7, cooling x 1.25\n", trials.size());
  using P = RobotParameter;
  Fit(model, trials, truth, {P::kFriction, P::kHeating, P::kCooling}, false);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string robot = argc > 1 ? argv[1] : "pneumatic";
  if (robot == "pneumatic") {
    Pneumatic();
  } else if (robot == "caterpillar") {
    Caterpillar();
  } else {
    std::fprintf(stderr, "usage: identify_bench [pneumatic|caterpillar]\n");
    return 2;
  }
  return 0;
}
