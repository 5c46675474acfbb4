// softlab identify's cost and accuracy on the pneumatic robot: 10 trials of
// hand-made gaits (waves of 0.6-1.5 s, one or two chambers at a time) on the
// robot perturbed as `softlab synthesize mocap` perturbs it (friction x 0.6,
// force x 0.8, modulus x 1.3), recorded at 100 Hz with a 0.5 s lead, 0.2 mm
// noise and 2% dropouts; fitted with the default three parameters and with
// all five. Prints each scale against the truth, the simulations, the Ceres
// iterations and the wall time on this machine's cores.
// Run: build/bench/identify_bench

#include <chrono>
#include <cmath>
#include <cstdio>

#include "softlab/calib/identify.h"

using namespace softlab;

int main() {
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
    LogDegradation degradation;
    degradation.lead_s = 0.5;
    degradation.noise_m = 0.0002;
    degradation.gap_fraction = 0.02;
    degradation.seed = static_cast<uint64_t>(t + 1);
    char label[40];
    std::snprintf(label, sizeof label, "wave %.1f s", period);
    trials.push_back(StandInTrial(model, truth, gait, options, 100, degradation, label));
  }
  std::printf("pneumatic robot, %zu trials, truth: friction x 0.6, force x 0.8, stiffness x 1.3\n", trials.size());
  for (const std::vector<RobotParameter>& parameters :
       {std::vector<RobotParameter>{RobotParameter::kFriction, RobotParameter::kForce, RobotParameter::kStiffness},
        std::vector<RobotParameter>{RobotParameter::kFriction, RobotParameter::kForce, RobotParameter::kStiffness,
                                    RobotParameter::kDamping, RobotParameter::kDelay}}) {
    IdentifyOptions options;
    options.parameters = parameters;
    const IdentifyResult result = IdentifyRobot(model, trials, options);
    const std::vector<double> expected = ScalesOf(truth, parameters);
    std::printf("\n%zu parameters: %d simulations, %d iterations, %.1f s wall, RMSE %.3f mm\n", parameters.size(),
                result.simulations, result.iterations, result.seconds, result.fit.rmse * 1e3);
    for (size_t i = 0; i < parameters.size(); ++i) {
      std::printf("  %-9s x %.4f +/- %.4f  (truth %.2f, error %+.2f%%)\n", RobotParameterName(parameters[i]),
                  result.fit.values[i], result.fit.sigmas[i], expected[i],
                  100 * (result.fit.values[i] / expected[i] - 1));
    }
    for (const std::string& warning : result.not_identifiable) std::printf("  not identifiable: %s\n", warning.c_str());
    std::fflush(stdout);
  }
  return 0;
}
