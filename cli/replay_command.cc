// softlab replay: an evolved gait (lumped or soft robot) as marker trajectories
// (trace.csv) and video;
// softlab period-sweep: the paper's Figure 5, distance per cycle against period.

#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.h"
#include "list_flags.h"
#include "robot_flags.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/units.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/reports/gait_video.h"
#include "softlab/reports/plot.h"

namespace softlab {
namespace {

// The genome, the model it runs on and the scoring options: those of the
// genome file unless given on the command line.
struct Loaded {
  RobotModel model;
  GenomeRecord genome;
  GaitOptions options;
};

Loaded Load(const RobotFlags& flags, const std::string& genome_path, int entry, CLI::App* command,
            int default_periods) {
  Loaded loaded;
  std::string material;
  loaded.model = flags.LoadModel(&material);
  loaded.genome = ReadGenomeFile(genome_path, loaded.model, entry - 1);
  if (!loaded.genome.robot_sha256.empty() && loaded.genome.robot_sha256 != loaded.model.source_sha256) {
    std::cerr << "softlab: warning: " << genome_path << ": the robot file changed since this gait was evolved\n";
  }
  GaitOptions defaults = loaded.genome.evaluation;
  if (default_periods > 0 && command->count("--periods") == 0) defaults.periods = default_periods;
  loaded.options = flags.ToGaitOptions(defaults);
  return loaded;
}

// Warns when a gait runs at another simulation step than it was evolved at:
// its travel is then not the one its fitness reports.
void WarnOnOtherStep(const std::string& genome_path, double evolved_s, double replayed_s) {
  if (!(evolved_s > 0) || std::abs(replayed_s - evolved_s) <= 1e-9 * evolved_s) return;
  std::cerr << "softlab: warning: " << genome_path << ": evolved at a " << FormatNumber(evolved_s * 1e3)
            << " ms step, replayed at " << FormatNumber(replayed_s * 1e3)
            << " ms: its travel may differ from its fitness\n";
}

// --check-step: the replay's score beside the same gait's at half the step.
// Returns the exit code: 1 when the change exceeds the tolerance or the run
// at half the step blows up.
int ReportStepCheck(const std::string& genome_path, double scored_m, double halved_m, bool halved_failed,
                    const std::string& failure, double step_s, const std::string& unit, double tolerance) {
  if (halved_failed) {
    std::cerr << "softlab: error: " << genome_path << ": the gait blows up at half the step ("
              << FormatNumber(step_s * 0.5e3) << " ms): " << failure << "\n";
    return 1;
  }
  const double change = StepChange(scored_m, halved_m);
  std::cout << "replay: step check: " << StepCheckText(scored_m, halved_m, step_s, unit) << "\n";
  if (std::abs(change) <= tolerance) return 0;
  char percent[64];
  std::snprintf(percent, sizeof(percent), "%.1f%%, more than the tolerance of %.3g%%", 100 * std::abs(change),
                100 * tolerance);
  std::cerr << "softlab: error: " << genome_path << ": halving the step changes the score by " << percent
            << ": the travel is not converged in the step\n";
  return 1;
}

void AddGenomeArguments(CLI::App* command, std::string* genome, int* entry) {
  command->add_option("genome", *genome, "best.json, or hall_of_fame.json with --entry")->required();
  command->add_option("--entry", *entry, "rank of the genome in a hall_of_fame.json (1 = best)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
}

}  // namespace

CommandRunner AddReplayCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "replay", "Replay an evolved gait: marker trajectories (trace.csv, m) for softlab validate, and a video");
  struct Args {
    RobotFlags robot;
    std::string genome;
    int entry{1};
    double rate_hz{100.0};
    std::string output;
    std::string video;
    double video_speed{1.0};
    int stills{0};
    bool check_step{false};
    double step_tolerance{kStepTolerance};
  };
  auto args = std::make_shared<Args>();
  AddGenomeArguments(command, &args->genome, &args->entry);
  args->robot.Register(command);
  command->get_option("--periods")->default_str("5")->description("scored gait periods to replay");
  command->add_option("--rate", args->rate_hz, "marker samples per second (Hz)")->capture_default_str()->check(CLI::PositiveNumber);
  command->add_option("-o,--output", args->output, "trace.csv: time_s,<marker>_x,_y,_z,... in metres")->required();
  command->add_option("--video", args->video, "also render the gait to this .avi (MJPG; side and top view)");
  command->add_option("--stills", args->stills,
                      "with --video, also write this many of its frames, evenly spaced, as PNGs named after it "
                      "(gait.avi -> gait_1.png, ...)")
      ->capture_default_str();
  command->add_option("--video-speed", args->video_speed, "video playback speed (2 = twice real time)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_flag("--check-step", args->check_step,
                    "also score the gait at half the simulation step (the controller's step kept), print the "
                    "change and exit 1 when it exceeds --step-tolerance");
  command->add_option("--step-tolerance", args->step_tolerance,
                      "the largest relative change --check-step accepts (0.03 = 3%)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);

  return [args, command]() {
    CheckWritable(args->output);
    if (!args->video.empty()) CheckWritable(args->video);
    if (command->count("--step-tolerance") > 0 && !args->check_step) {
      throw UsageError("--step-tolerance needs --check-step");
    }
    GaitVideoOptions video;
    video.speed = args->video_speed;
    if (args->stills < 0) throw UsageError("--stills must be 0 or more");
    if (args->stills > 0 && args->video.empty()) throw UsageError("--stills needs --video");
    video.stills = args->stills;
    if (args->robot.IsSoft()) {
      std::string material;
      const SoftRobotModel model = args->robot.LoadSoftModel(&material);
      const SoftGenomeRecord genome = ReadSoftGenomeFile(args->genome, model, args->entry - 1);
      if (!genome.robot_sha256.empty() && genome.robot_sha256 != model.source_sha256) {
        std::cerr << "softlab: warning: " << args->genome << ": the robot file changed since this controller was evolved\n";
      }
      SoftGaitOptions options = args->robot.ToSoftGaitOptions(genome.evaluation);
      args->robot.AttachReducedBody(model, &options, args->genome);
      const SoftGaitTrace trace = TraceSoftGait(model, genome.controller, genome.genes, options, args->rate_hz);
      if (trace.result.failed) throw SimulationError(args->genome + ": the replay blew up: " + trace.result.failure);
      std::vector<std::string> names;
      for (const SoftMarker& marker : model.markers) names.push_back(marker.name);
      WriteFileAtomic(args->output, MarkerTraceCsv(names, trace.samples.time_s, trace.samples.markers));
      if (!args->video.empty()) WriteSoftGaitVideo(model, trace.samples, video, args->video);
      std::cout << "replay: " << trace.samples.time_s.size() << " samples of " << model.markers.size()
                << " markers over " << FormatNumber(trace.result.simulated_s) << " s at a "
                << FormatNumber(trace.result.dt_s * 1e3) << " ms step; in " << options.steps << " controller steps of "
                << FormatNumber(trace.result.control_dt_s * 1e3) << " ms the centre of mass travelled "
                << Millimetres(trace.result.com_travel_m)
                << " mm and the leading edge " << Millimetres(trace.result.travel_m) << " mm -> " << args->output
                << (args->video.empty() ? "" : ", " + args->video) << "\n";
      if (trace.result.solver.steps > 0) std::cout << "replay: softlab-fem: " << trace.result.solver.Summary() << "\n";
      WarnOnOtherStep(args->genome, SoftStep(model, genome.evaluation.sim), trace.result.dt_s);
      if (!args->check_step) return 0;
      SoftGaitOptions halved = options;
      halved.sim.dt_s = trace.result.dt_s / 2;
      halved.control_dt_s = trace.result.control_dt_s;
      const SoftGaitResult again = EvaluateSoftGait(model, genome.controller, genome.genes, halved);
      return ReportStepCheck(args->genome, trace.result.fitness_m, again.fitness_m, again.failed, again.failure,
                             trace.result.dt_s, "mm", args->step_tolerance);
    }
    const Loaded loaded = Load(args->robot, args->genome, args->entry, command, 5);
    const GaitTrace trace = TraceGait(loaded.model, loaded.genome.gait, loaded.options, args->rate_hz);
    if (trace.result.failed) throw SimulationError(args->genome + ": the replay blew up: " + trace.result.failure);
    WriteFileAtomic(args->output, TraceCsv(loaded.model, trace));
    if (!args->video.empty()) WriteGaitVideo(loaded.model, trace, video, args->video);
    std::cout << "replay: " << trace.time_s.size() << " samples of " << loaded.model.markers.size()
              << " markers over " << FormatNumber(trace.result.simulated_s) << " s, "
              << FormatNumber(trace.result.distance_per_period_m) << " m per period over "
              << loaded.options.periods << " periods -> " << args->output
              << (args->video.empty() ? "" : ", " + args->video) << "\n";
    if (!trace.result.solver.empty()) std::cout << "replay: softlab-rigid: " << trace.result.solver << "\n";
    WarnOnOtherStep(args->genome, loaded.genome.evaluation.dt_s, loaded.options.dt_s);
    if (!args->check_step) return 0;
    GaitOptions halved = loaded.options;
    halved.dt_s /= 2;
    const GaitResult again = EvaluateGait(loaded.model, loaded.genome.gait, halved);
    return ReportStepCheck(args->genome, trace.result.distance_per_period_m, again.distance_per_period_m,
                           again.failed, again.failure, loaded.options.dt_s, "mm per period", args->step_tolerance);
  };
}

CommandRunner AddPeriodSweepCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "period-sweep", "Figure 5: distance per gait cycle as the whole period is scaled (each actuator switching at "
                      "the same fractions)");
  struct Args {
    RobotFlags robot;
    std::string genome;
    int entry{1};
    std::string scales{"0.5:1.5:0.05"};
    std::string output;
    std::string plot;
    int threads{0};
  };
  auto args = std::make_shared<Args>();
  AddGenomeArguments(command, &args->genome, &args->entry);
  args->robot.Register(command);
  command->add_option("--scales", args->scales, "period scale factors, start:stop:step or a comma list")
      ->capture_default_str();
  command->add_option("-o,--output", args->output, "sweep.csv: scale,period_s,distance_per_cycle_m,...")->required();
  command->add_option("--plot", args->plot, "also plot distance per cycle against period to this PNG");
  command->add_option("--threads", args->threads, "worker threads, 0 = all cores")->capture_default_str();

  return [args, command]() {
    CheckWritable(args->output);
    if (!args->plot.empty()) CheckWritable(args->plot);
    if (args->robot.IsSoft()) {
      throw InputError("period-sweep scales the period of an open-loop gait; the soft robot '" + args->robot.robot +
                       "' is driven by spiking controllers, which have none");
    }
    const Loaded loaded = Load(args->robot, args->genome, args->entry, command, 0);
    const std::vector<double> scales = args->scales.find(':') != std::string::npos
                                           ? ParseColonRange(args->scales, Dimension::kDimensionless, "--scales")
                                           : ParseQuantityList(args->scales, Dimension::kDimensionless, "--scales");
    const std::vector<GaitResult> results =
        SweepPeriod(loaded.model, loaded.genome.gait, loaded.options, scales, args->threads);
    CsvTable table;
    table.header = {"scale", "period_s", "distance_per_cycle_m", "lateral_per_cycle_m", "failed", "failure"};
    PlotSeries series{"simulated", {}, {}, true};
    int failed = 0;
    for (size_t i = 0; i < scales.size(); ++i) {
      const GaitResult& r = results[i];
      const double period = loaded.genome.gait.period_s * scales[i];
      failed += r.failed ? 1 : 0;
      table.rows.push_back({FormatNumber(scales[i]), FormatNumber(period),
                            r.failed ? "" : FormatNumber(r.distance_per_period_m),
                            r.failed ? "" : FormatNumber(r.lateral_m / loaded.options.periods), r.failed ? "1" : "0",
                            r.failure});
      series.x.push_back(period);
      series.y.push_back(r.failed ? NAN : r.distance_per_period_m * 1e3);
    }
    WriteFileAtomic(args->output, table.ToString());
    if (!args->plot.empty()) {
      Plot plot;
      plot.title = "Distance per gait cycle against period (" + loaded.model.name + ")";
      plot.x_label = "gait period (s)";
      plot.y_label = "distance per cycle (mm)";
      plot.series.push_back(series);
      WritePlotPng(plot, args->plot);
    }
    std::cout << "period-sweep: " << scales.size() << " periods (" << failed << " blew up) -> " << args->output
              << (args->plot.empty() ? "" : ", " + args->plot) << "\n";
    return failed == static_cast<int>(scales.size()) ? 1 : 0;
  };
}

}  // namespace softlab
