// softlab synthesize: stand-in measurements for trying the chain before a
// lab has its own, each file labelled synthetic.
//   materials: a tensile curve and the paper's three hanging-weight curves
//              of a known material, with sensor noise (data/materials/synthetic);
//   mocap:     a gait run on a perturbed copy of the robot (other friction,
//              actuator force and material) and recorded as a motion-capture
//              system would: a lead before the start, noise and dropouts.

#include <functional>
#include <iostream>
#include <utility>

#include "commands.h"
#include "robot_flags.h"
#include "softlab/calib/synthetic_tests.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/units.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/validate/mocap.h"
#include "softlab/validate/mocap_files.h"
#include "softlab/validate/synthetic_log.h"

namespace softlab {
namespace {

bool EndsWith(const std::string& text, const std::string& end) {
  return text.size() >= end.size() && text.compare(text.size() - end.size(), end.size(), end) == 0;
}

// What the stand-in robot differs in from the model the gait was evolved on.
struct RobotPerturbation {
  RobotScales scales;
  RobotPerturbation() {
    scales.friction = kStandInFrictionScale;
    scales.force = kStandInForceScale;
    scales.stiffness = kStandInStiffnessScale;
  }

  std::string Describe() const {
    std::string text = "friction x " + FormatNumber(scales.friction) + ", actuator force x " +
                       FormatNumber(scales.force) + ", Young's modulus x " + FormatNumber(scales.stiffness);
    if (scales.heating != 1) text += ", heating time x " + FormatNumber(scales.heating);
    if (scales.cooling != 1) text += ", cooling time x " + FormatNumber(scales.cooling);
    return text;
  }
};

// Each registers its subcommand and returns what runs it.
std::pair<CLI::App*, std::function<void()>> AddMaterials(CLI::App* parent) {
  CLI::App* command = parent->add_subcommand(
      "materials", "A tensile curve and the paper's three hanging-weight curves (0.5x5x20, 0.5x10x20, 0.5x5x30 cm, "
                   "10 g) of a known material, with sensor noise");
  struct Args {
    std::string output_dir;
    std::string youngs{"150kPa"}, damping{"30ms"}, load{"10g"};
    double stress_noise{0.01};
    std::string length_noise{"0.02mm"};
    uint64_t seed{1};
  };
  auto args = std::make_shared<Args>();
  command->add_option("-o,--output-dir", args->output_dir, "folder for tensile.csv and hanging_<sheet>.csv")
      ->required();
  command->add_option("--youngs", args->youngs, "the true small-strain Young's modulus (Pa, kPa, MPa)")
      ->capture_default_str();
  command->add_option("--damping", args->damping, "the true damping time (s, ms)")->capture_default_str();
  command->add_option("--load", args->load, "hanging mass (kg, g)")->capture_default_str();
  command->add_option("--stress-noise", args->stress_noise, "tensile: relative noise on stress")->capture_default_str();
  command->add_option("--length-noise", args->length_noise, "hanging: noise on length (m, mm)")->capture_default_str();
  command->add_option("--seed", args->seed, "noise seed")->capture_default_str();
  return {command, [args]() {
    SyntheticMaterial m;
    m.youngs_modulus_pa = ParseQuantity(args->youngs, Dimension::kPressure, "--youngs");
    m.damping_s = ParseQuantity(args->damping, Dimension::kTime, "--damping");
    m.stress_noise = args->stress_noise;
    m.length_noise_m = ParseQuantity(args->length_noise, Dimension::kLength, "--length-noise");
    m.seed = args->seed;
    const double load = ParseQuantity(args->load, Dimension::kMass, "--load");
    MakeDirectories(args->output_dir);
    const std::string tensile = JoinPath(args->output_dir, "tensile.csv");
    CheckWritable(tensile);
    WriteFileAtomic(tensile, SyntheticTensileCsv(m));
    std::cout << "synthesize: " << tensile << "\n";
    const SpecimenSize sheets[] = {{0.005, 0.05, 0.20}, {0.005, 0.10, 0.20}, {0.005, 0.05, 0.30}};
    for (int i = 0; i < 3; ++i) {
      const std::string path = JoinPath(args->output_dir, "hanging_" + SpecimenLabel(sheets[i]) + ".csv");
      WriteFileAtomic(path, SyntheticHangingCsv(m, sheets[i], load, i));
      std::cout << "synthesize: " << path << "\n";
    }
  }};
}

std::pair<CLI::App*, std::function<void()>> AddMocap(CLI::App* parent) {
  CLI::App* command = parent->add_subcommand(
      "mocap", "A gait on a perturbed copy of the robot, recorded as motion capture (C3D or Vicon Nexus CSV) with "
               "a lead, noise and dropouts");
  struct Args {
    RobotFlags robot;
    std::string genome, output, noise{"0.2mm"}, lead{"0.5s"}, rate{"100"};
    int entry{1};
    RobotPerturbation perturbation;
    double gaps{0.02};
    int gap_frames{10};
    uint64_t seed{1};
  };
  auto args = std::make_shared<Args>();
  command->add_option("genome", args->genome, "best.json, or hall_of_fame.json with --entry")->required();
  command->add_option("--entry", args->entry, "rank of the genome in a hall_of_fame.json (1 = best)")
      ->capture_default_str();
  command->add_option("-o,--output", args->output, "LOG.c3d or LOG.csv (Nexus export), by extension")->required();
  args->robot.Register(command);
  RobotScales& scales = args->perturbation.scales;
  command->add_option("--friction-scale", scales.friction, "stand-in robot: ground friction x")->capture_default_str();
  command->add_option("--force-scale", scales.force, "stand-in robot: actuator force (soft: wire pull) x")
      ->capture_default_str();
  command->add_option("--stiffness-scale", scales.stiffness, "stand-in robot: Young's modulus x")
      ->capture_default_str();
  command->add_option("--heating-scale", scales.heating, "soft stand-in robot: wire heating time x")
      ->capture_default_str();
  command->add_option("--cooling-scale", scales.cooling, "soft stand-in robot: wire cooling time x")
      ->capture_default_str();
  command->add_option("--noise", args->noise, "marker noise per coordinate (m, mm)")->capture_default_str();
  command->add_option("--gaps", args->gaps, "fraction of each marker's frames lost")->capture_default_str();
  command->add_option("--gap-frames", args->gap_frames, "frames per dropout")->capture_default_str();
  command->add_option("--lead", args->lead, "recording starts this long before the robot (s, ms)")
      ->capture_default_str();
  command->add_option("--rate", args->rate, "frames per second (Hz)")->capture_default_str();
  command->add_option("--seed", args->seed, "noise and dropout seed")->capture_default_str();
  return {command, [args, command]() {
    const bool c3d = EndsWith(args->output, ".c3d");
    if (!c3d && !EndsWith(args->output, ".csv")) {
      throw UsageError("-o must end in .c3d or .csv (a Vicon Nexus export), not '" + args->output + "'");
    }
    CheckWritable(args->output);
    const double rate = ParseQuantity(args->rate, Dimension::kDimensionless, "--rate");
    if (!(rate > 0)) throw InputError("--rate must be positive");
    const std::string label = "synthetic: softlab synthesize mocap, " + args->perturbation.Describe();
    std::vector<std::string> labels;
    std::vector<std::vector<Eigen::Vector3d>> markers;
    std::string travel;
    if (args->robot.IsSoft()) {
      std::string material;
      const SoftRobotModel model = args->robot.LoadSoftModel(&material);
      const SoftGenomeRecord genome = ReadSoftGenomeFile(args->genome, model, args->entry - 1);
      SoftGaitOptions options = args->robot.ToSoftGaitOptions(genome.evaluation);
      args->robot.AttachReducedBody(model, &options, args->genome);
      const SoftRobotModel stand_in = ScaledSoftRobot(model, args->perturbation.scales);
      const SoftGaitTrace trace = TraceSoftGait(stand_in, genome.controller, genome.genes, options, rate);
      if (trace.result.failed) throw SimulationError(args->genome + ": the stand-in robot blew up: " + trace.result.failure);
      for (const SoftMarker& marker : model.markers) labels.push_back("Robot:" + marker.name);
      markers = trace.samples.markers;
      travel = FormatNumber(trace.result.com_travel_m * 1e3) + " mm (centre of mass) in " +
               FormatNumber(trace.result.simulated_s) + " s";
    } else {
      std::string material;
      const RobotModel model = args->robot.LoadModel(&material);
      const GenomeRecord genome = ReadGenomeFile(args->genome, model, args->entry - 1);
      GaitOptions defaults = genome.evaluation;
      if (command->count("--periods") == 0) defaults.periods = 5;
      const GaitOptions options = args->robot.ToGaitOptions(defaults);
      const RobotModel stand_in = ScaledRobot(model, args->perturbation.scales);
      const GaitTrace trace = TraceGait(stand_in, genome.gait, options, rate);
      if (trace.result.failed) throw SimulationError(args->genome + ": the stand-in robot blew up: " + trace.result.failure);
      for (const RobotMarker& marker : model.markers) labels.push_back("Robot:" + marker.name);
      markers = trace.markers;
      travel = FormatNumber(trace.result.distance_per_period_m * 1e3) + " mm per period";
    }
    const MocapData clean = MarkerLog(rate, labels, markers, label, "mm");
    LogDegradation degradation;
    degradation.noise_m = ParseQuantity(args->noise, Dimension::kLength, "--noise");
    degradation.lead_s = ParseQuantity(args->lead, Dimension::kTime, "--lead");
    degradation.gap_fraction = args->gaps;
    degradation.gap_frames = args->gap_frames;
    degradation.seed = args->seed;
    const MocapData log = DegradeLog(clean, degradation);
    if (c3d) {
      WriteC3d(log, C3dWriteOptions(), args->output);
    } else {
      WriteFileAtomic(args->output, NexusCsv(log, label));
    }
    std::cout << "synthesize: " << log.num_frames() << " frames of " << log.num_markers() << " markers ("
              << args->perturbation.Describe() << "; the stand-in travelled " << travel << ") -> " << args->output
              << "\n";
  }};
}

}  // namespace

CommandRunner AddSynthesizeCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "synthesize", "Stand-in measurements, labelled synthetic: material test curves, or motion capture of a gait "
                    "on a perturbed robot");
  command->require_subcommand(1);
  const auto materials = AddMaterials(command);
  const auto mocap = AddMocap(command);
  return [materials, mocap]() {
    for (const auto& [subcommand, run] : {materials, mocap}) {
      if (subcommand->parsed()) run();
    }
    return 0;
  };
}

}  // namespace softlab
