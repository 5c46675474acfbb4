// softlab identify: the robot's own parameters (ground friction, actuator
// force and rise time, the material's stiffness and damping as scales) fitted
// to the motion capture of the gaits it ran; writes a robot file that every
// command reads, with the fitted values, their sigmas and the logs' SHA-256,
// and report.html with each trial before and after (calib/identify.h).

#include <cmath>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "robot_flags.h"
#include "softlab/calib/identify.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/json.h"
#include "softlab/core/sha256.h"
#include "softlab/core/units.h"
#include "softlab/evolve/gait_genome.h"
#include "softlab/evolve/soft_gait.h"
#include "softlab/reports/html.h"
#include "softlab/reports/plot.h"
#include "softlab/validate/compare.h"
#include "softlab/validate/mocap_files.h"

namespace softlab {
namespace {

struct TrialLine {
  std::string measured, genome, label;
  int entry{1};
};

// trials.csv: measured,genome[,entry][,label] per line, paths relative to its
// folder; a first line starting with "measured" is a header.
std::vector<TrialLine> ReadTrialLines(const std::string& path) {
  std::vector<TrialLine> trials;
  for (const TableRow& row : ReadTableRows(path)) {
    const std::vector<std::string>& cells = row.cells;
    if (row.line == 1 && cells[0] == "measured") continue;
    if (cells.size() < 2 || cells[0].empty() || cells[1].empty()) {
      throw InputError(Located(path, row.line, "needs a measured log and a genome file"));
    }
    TrialLine trial;
    trial.measured = BesideTable(path, cells[0]);
    trial.genome = BesideTable(path, cells[1]);
    if (cells.size() > 2 && !cells[2].empty()) {
      const double entry = ParseQuantity(cells[2], Dimension::kDimensionless, Located(path, row.line, "entry"));
      trial.entry = static_cast<int>(entry);
      if (!(entry >= 1) || entry != trial.entry) throw InputError(Located(path, row.line, "entry must be 1, 2, ..."));
    }
    trial.label = cells.size() > 3 && !cells[3].empty() ? cells[3] : "trial " + std::to_string(trials.size() + 1);
    for (const std::string& file : {trial.measured, trial.genome}) {
      if (!FileExists(file)) throw InputError(Located(path, row.line, "no such file: " + file));
    }
    trials.push_back(trial);
  }
  if (trials.empty()) throw InputError(path + ": no trials");
  return trials;
}

// The "identification" block of a fitted robot file: what was fitted, how
// well, and from which logs.
Json IdentificationJson(const IdentifyResult& result, const IdentifyOptions& options,
                        const std::vector<IdentifyTrial>& trials, const std::string& robot,
                        const std::string& robot_sha256) {
  const DiscretisationError& d = result.discretisation;
  Json parameters = Json::array();
  for (size_t i = 0; i < options.parameters.size(); ++i) {
    // The systematic part is unknown (null) when the estimate was skipped.
    parameters.push_back({{"name", RobotParameterName(options.parameters[i])},
                          {"scale", result.fit.values[i]},
                          {"sigma", JsonNumberOrNull(result.fit.sigmas[i])},
                          {"systematic", d.estimated ? JsonNumberOrNull(d.systematic[i]) : Json(nullptr)},
                          {"total_sigma", d.estimated ? JsonNumberOrNull(d.total[i]) : Json(nullptr)}});
  }
  Json logs = Json::array();
  for (size_t t = 0; t < trials.size(); ++t) {
    logs.push_back({{"label", trials[t].label},
                    {"file", trials[t].log_file},
                    {"sha256", trials[t].log_sha256},
                    {"lag_s", result.lag_s[t]},
                    {"rmse_before_m", result.rmse_before_m[t]},
                    {"rmse_after_m", result.rmse_after_m[t]}});
  }
  Json correlation = Json::array();
  for (const auto& row : result.fit.correlation) {
    Json values = Json::array();
    for (double v : row) values.push_back(JsonNumberOrNull(v));
    correlation.push_back(values);
  }
  return {{"robot", robot},
          {"robot_sha256", robot_sha256},
          {"parameters", parameters},
          {"correlation", correlation},
          {"not_identifiable", result.not_identifiable},
          {"rmse_m", result.fit.rmse},
          {"logs", logs},
          {"termination", result.fit.termination},
          {"discretisation", DiscretisationJson(d, result.fit.names)},
          {"simulations", result.simulations}};
}

std::string IdentifiedDescription(const std::string& description, size_t trials) {
  return description + (description.empty() ? "" : " ") + "Identified from " + std::to_string(trials) +
         " motion-capture trials by softlab identify.";
}

// The lumped robot file with the fitted values in place and the
// identification beside them.
std::string FittedRobotJson(const std::string& robot_path, const RobotModel& model, const IdentifyResult& result,
                            const IdentifyOptions& options, const std::vector<IdentifyTrial>& trials) {
  const RobotModel fitted = ScaledRobot(model, result.scales);
  Json json = ParseJsonText(ReadFileBytes(robot_path), robot_path);
  json["ground"]["friction"] = fitted.ground.friction;
  json["material"]["name"] = fitted.material.name;
  json["material"]["density_kg_m3"] = fitted.material.density_kg_m3;
  json["material"]["youngs_modulus_pa"] = fitted.material.youngs_modulus_pa;
  json["material"]["poisson_ratio"] = fitted.material.poisson_ratio;
  json["material"]["damping_s"] = fitted.material.damping_s;
  for (size_t i = 0; i < fitted.actuators.size() && i < json["actuators"].size(); ++i) {
    json["actuators"][i]["force_n"] = fitted.actuators[i].force_n;
    json["actuators"][i]["rise_time_s"] = fitted.actuators[i].rise_time_s;
  }
  json["description"] = IdentifiedDescription(model.description, trials.size());
  json["identification"] = IdentificationJson(result, options, trials, model.name, model.source_sha256);
  return json.dump(2) + "\n";
}

// The soft robot file with the fitted values in place and the
// identification beside them; its mesh is named as `mesh_name`, a copy
// beside it.
std::string FittedSoftRobotJson(const std::string& robot_path, const SoftRobotModel& model,
                                const IdentifyResult& result, const IdentifyOptions& options,
                                const std::vector<IdentifyTrial>& trials, const std::string& mesh_name) {
  const SoftRobotModel fitted = ScaledSoftRobot(model, result.scales);
  Json json = ParseJsonText(ReadFileBytes(robot_path), robot_path);
  json["mesh"] = mesh_name;
  json["ground"]["friction"] = fitted.friction;
  json["sma"]["strain"] = fitted.sma.strain;
  json["sma"]["max_force_n"] = fitted.sma.max_force_n;
  json["sma"]["heating_s"] = fitted.sma.heating_s;
  json["sma"]["cooling_s"] = fitted.sma.cooling_s;
  const RobotMaterial& bulk = fitted.material.bulk;
  json["material"]["name"] = bulk.name;
  json["material"]["density_kg_m3"] = bulk.density_kg_m3;
  json["material"]["youngs_modulus_pa"] = bulk.youngs_modulus_pa;
  json["material"]["poisson_ratio"] = bulk.poisson_ratio;
  json["material"]["damping_s"] = bulk.damping_s;
  const std::string description = json.contains("description") ? json["description"].get<std::string>() : "";
  json["description"] = IdentifiedDescription(description, trials.size());
  json["identification"] = IdentificationJson(result, options, trials, model.name, model.source_sha256);
  return json.dump(2) + "\n";
}

std::string FileName(const std::string& path) {
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// A trial's log, read, with its SHA-256.
IdentifyTrial ReadTrialLog(const TrialLine& line) {
  IdentifyTrial trial;
  trial.label = line.label;
  trial.log_file = line.measured;
  trial.log_sha256 = Sha256Hex(ReadFileBytes(line.measured));
  trial.measured = ReadMocapLog(line.measured);
  return trial;
}

// x(t) of the markers' centroid: the log aligned, the model before and after.
std::string TrialFigure(const IdentifyTrial& trial, const MocapData& before, const MocapData& after,
                        const std::string& folder, int index) {
  CompareOptions compare;
  compare.period_s = trial.period_s();
  const Comparison b = CompareTrajectories(trial.measured, before, compare);
  const Comparison a = CompareTrajectories(trial.measured, after, compare);
  Plot plot;
  plot.title = trial.label + ": x of the markers' centroid";
  plot.x_label = "time (s)";
  plot.y_label = "x (mm)";
  PlotSeries measured{"measured (aligned)", a.time_s, {}}, model{"model as given", b.time_s, {}},
      fitted{"fitted model", a.time_s, {}};
  measured.dashed = true;
  const double origin = a.simulated_centroid.front().x();
  for (size_t i = 0; i < a.time_s.size(); ++i) {
    measured.y.push_back((a.measured_centroid[i].x() - origin) * 1e3);
    fitted.y.push_back((a.simulated_centroid[i].x() - origin) * 1e3);
  }
  for (size_t i = 0; i < b.time_s.size(); ++i) model.y.push_back((b.simulated_centroid[i].x() - origin) * 1e3);
  plot.series = {model, fitted, measured};
  const std::string path = JoinPath(folder, "trial" + std::to_string(index) + "_x_t.png");
  WritePlotPng(plot, path);
  return path;
}

}  // namespace

CommandRunner AddIdentifyCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "identify", "Fit the robot's friction, actuator force and timing, stiffness and damping to its motion capture");
  struct Args {
    std::string robot{"pneumatic"}, material, trials, output, params{"friction,force,stiffness"}, max_lag;
    std::vector<std::string> finer_robots;
    bool no_discretisation{false};
    int threads{0};
    int max_iterations{IdentifyOptions().max_iterations};
    bool single_start{false};
  };
  auto args = std::make_shared<Args>();
  command->add_option("--robot", args->robot, "a robot in data/robots/ or a robot file")->capture_default_str();
  command->add_option("--material", args->material, "material.json from softlab calibrate");
  command->add_option("--trials", args->trials, "trials.csv: measured,genome[,entry][,label] per line")->required();
  command->add_option("--params", args->params, "what to fit: friction,force,stiffness,damping,delay")
      ->capture_default_str();
  command->add_option("--max-lag", args->max_lag, "largest time offset searched per trial (s, ms; default 2 s, or one period if longer)");
  command->add_option("--max-iterations", args->max_iterations, "Ceres iterations per start")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  command->add_flag("--single-start", args->single_start,
                    "fit from the model as given only (default: also from every scale at 0.6 and 1.6)");
  command->add_flag("--no-discretisation", args->no_discretisation,
                    "skip the discretisation estimate (the fit repeated at half and a quarter of the step, and on "
                    "--finer-robots); the systematic parts are then unknown");
  command->add_option("--finer-robots", args->finer_robots,
                      "a soft robot: the same robot on two finer meshes (finer first, comma-separated), for the "
                      "mesh part of the discretisation estimate")
      ->delimiter(',')
      ->expected(2);
  command->add_option("--threads", args->threads, "simulation threads (0 = all cores)")->capture_default_str();
  command->add_option("-o,--output-dir", args->output, "folder for robot.json and report.html")->required();

  return [args]() {
    RobotFlags flags;
    flags.robot = args->robot;
    flags.material = args->material;
    const bool soft = flags.IsSoft();
    IdentifyOptions options;
    options.parameters = ParseRobotParameters(args->params, soft);
    options.threads = args->threads;
    options.max_iterations = args->max_iterations;
    options.several_starts = !args->single_start;
    options.discretisation = !args->no_discretisation;
    if (!args->finer_robots.empty() && !soft) {
      throw InputError("--finer-robots: robot '" + args->robot + "' is not a soft robot (its bodies have no mesh)");
    }
    if (!args->finer_robots.empty() && args->no_discretisation) {
      throw InputError("--finer-robots is for the discretisation estimate, which --no-discretisation skips");
    }
    if (!args->max_lag.empty()) options.max_lag_s = ParseQuantity(args->max_lag, Dimension::kTime, "--max-lag");
    const std::vector<TrialLine> lines = ReadTrialLines(args->trials);
    const std::string robot_path = ResolveRobotPath(args->robot);
    const std::string robot_out = JoinPath(args->output, "robot.json");
    auto announce = [&](size_t trials, const std::string& robot) {
      MakeDirectories(args->output);
      CheckWritable(robot_out);
      std::cout << "identify: " << trials << " trial" << (trials > 1 ? "s" : "") << ", fitting " << args->params
                << " of robot '" << robot << "'" << std::endl;
    };
    std::vector<IdentifyTrial> trials;
    IdentifyResult result;
    std::string robot_name;
    std::string material_name;
    if (soft) {
      const SoftRobotModel model = flags.LoadSoftModel(&material_name);
      robot_name = model.name;
      for (const TrialLine& line : lines) {
        IdentifyTrial trial = ReadTrialLog(line);
        const SoftGenomeRecord genome = ReadSoftGenomeFile(line.genome, model, line.entry - 1);
        if (genome.evaluation.sim.body == SoftBodyKind::kPbd) {
          throw InputError(line.genome + ": the gait runs on the position-based body, whose stiffness has no "
                           "units to identify; identify runs a soft robot's gaits on softlab-fem or fem");
        }
        if (genome.evaluation.sim.body == SoftBodyKind::kReduced) {
          throw InputError(line.genome + ": the gait runs on the reduced body, whose modes were trained for one "
                           "material; identify runs a soft robot's gaits on softlab-fem or fem");
        }
        trial.soft = {genome.controller, genome.genes, genome.evaluation};
        trials.push_back(trial);
      }
      std::vector<SoftRobotModel> finer;
      for (const std::string& path : args->finer_robots) {
        RobotFlags other = flags;
        other.robot = path;
        std::string unused;
        finer.push_back(other.LoadSoftModel(&unused));
      }
      announce(trials.size(), model.name);
      result = IdentifyRobot(model, trials, options, finer);
      if (options.discretisation && finer.empty()) {
        std::cout << "note: the discretisation estimate covers the step only: give the robot on two finer "
                     "meshes with --finer-robots for its mesh part\n";
      }
      // The fitted file names a copy of the mesh beside it, so the folder stands alone.
      const std::string mesh_name = FileName(model.mesh_path);
      WriteFileAtomic(JoinPath(args->output, mesh_name), ReadFileBytes(model.mesh_path));
      WriteFileAtomic(robot_out, FittedSoftRobotJson(robot_path, model, result, options, trials, mesh_name));
    } else {
      const RobotModel model = flags.LoadModel(&material_name);
      robot_name = model.name;
      for (const TrialLine& line : lines) {
        IdentifyTrial trial = ReadTrialLog(line);
        const GenomeRecord genome = ReadGenomeFile(line.genome, model, line.entry - 1);
        trial.gait = genome.gait;
        trial.options = genome.evaluation;
        trials.push_back(trial);
      }
      announce(trials.size(), model.name);
      result = IdentifyRobot(model, trials, options);
      WriteFileAtomic(robot_out, FittedRobotJson(robot_path, model, result, options, trials));
    }

    HtmlReport report("softlab identify: robot '" + robot_name + "' from " + std::to_string(trials.size()) +
                      " trials");
    std::vector<std::vector<std::string>> parameter_rows;
    const DiscretisationError& d = result.discretisation;
    for (size_t i = 0; i < options.parameters.size(); ++i) {
      parameter_rows.push_back({RobotParameterName(options.parameters[i]), FormatNumber(result.fit.values[i]),
                                FormatNumber(result.fit.sigmas[i]), d.estimated ? FormatNumber(d.systematic[i]) : "",
                                d.estimated ? FormatNumber(d.total[i]) : ""});
      std::cout << "  " << RobotParameterName(options.parameters[i]) << " x " << FormatNumber(result.fit.values[i])
                << " +/- " << FormatNumber(result.fit.sigmas[i]) << "\n";
    }
    std::cout << DiscretisationReport(d, result.fit.names, result.fit.values, result.fit.sigmas);
    report.Table({"parameter", "scale", "sigma (statistical)", "systematic (discretisation)", "total"},
                 parameter_rows);
    for (const std::string& warning : result.not_identifiable) {
      std::cerr << "softlab: warning: not identifiable: " << warning << "\n";
      report.Paragraph("Not identifiable: " + warning);
    }
    std::vector<std::vector<std::string>> trial_rows;
    for (size_t t = 0; t < trials.size(); ++t) {
      trial_rows.push_back({trials[t].label, FormatNumber(result.lag_s[t]), FormatNumber(result.rmse_before_m[t] * 1e3),
                            FormatNumber(result.rmse_after_m[t] * 1e3)});
    }
    report.Table({"trial", "lag (s)", "RMSE, model as given (mm)", "RMSE, fitted (mm)"}, trial_rows);
    for (size_t t = 0; t < trials.size(); ++t) {
      const std::string png = TrialFigure(trials[t], result.simulated_before[t], result.simulated_after[t],
                                          args->output, static_cast<int>(t + 1));
      report.Figure(png, trials[t].label + ": the markers' centroid, measured and simulated before and after");
    }
    WriteFileAtomic(JoinPath(args->output, "report.html"), report.ToString());
    std::cout << "identify: " << result.simulations << " simulations, " << result.iterations << " iterations, "
              << FormatNumber(std::round(result.seconds * 10) / 10) << " s; RMSE " << FormatNumber(result.fit.rmse * 1e3)
              << " mm -> " << args->output << "/robot.json\n";
    return 0;
  };
}

}  // namespace softlab
