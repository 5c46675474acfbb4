// softlab calibrate: material from real test data, with uncertainties, into
// material.json: tensile curves (hyperelastic models), creep curves (E and
// damping through the FEM stretch simulation), ring-down curves (damping
// ratio and frequency), and the pbd simulator bridge.

#include <cmath>
#include <iostream>

#include "commands.h"
#include "list_flags.h"
#include "softlab/calib/material_file.h"
#include "softlab/calib/ringdown_fit.h"
#include "softlab/calib/simulation_fit.h"
#include "softlab/calib/tensile_fit.h"
#include "softlab/calib/test_data.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/sha256.h"
#include "softlab/core/units.h"
#include "softlab/reports/plot.h"

namespace softlab {
namespace {

// Specimen and load of a test: the flag if given, else the file's metadata, else the paper's.
StretchOptions SetupFor(const MaterialTest& test, StretchOptions setup, const std::string& specimen,
                        const std::string& load) {
  if (!specimen.empty()) {
    setup.specimen = ParseSpecimen(specimen, "--specimen");
  } else if (test.thickness_m > 0 && test.width_m > 0 && test.length_m > 0) {
    setup.specimen = {test.thickness_m, test.width_m, test.length_m};
  }
  if (!load.empty()) {
    setup.load_kg = ParseQuantity(load, Dimension::kMass, "--load");
  } else {
    for (const auto& [name, value] : test.metadata) {
      if (name == "Load (g)") setup.load_kg = ParseQuantity(value + "g", Dimension::kMass, test.path + ": Load (g)");
      if (name == "Load (kg)") setup.load_kg = ParseQuantity(value + "kg", Dimension::kMass, test.path + ": Load (kg)");
    }
  }
  return setup;
}

CreepCurve CreepCurveOf(const MaterialTest& test, const StretchOptions& setup, const std::string& specimen,
                        const std::string& load) {
  if (!test.is_creep()) {
    throw InputError(test.path + ": not a creep test (needs a time column and a length or elongation column)");
  }
  RequireIncreasingTime(test);
  CreepCurve curve;
  curve.label = test.path;
  curve.setup = SetupFor(test, setup, specimen, load);
  curve.time_s = test.time_s;
  if (!test.length_m_series.empty()) {
    curve.length_m = test.length_m_series;
  } else {
    for (double e : test.elongation_m) curve.length_m.push_back(curve.setup.specimen.length_m + e);
  }
  return curve;
}

// The FEM sheet's curve with the fitted E (2 s, every 20 ms): the pbd bridge's
// target when the data are tensile.
CreepCurve FemTargetCurve(StretchOptions setup, const Material& material, const std::string& specimen,
                          const std::string& load) {
  if (!specimen.empty()) setup.specimen = ParseSpecimen(specimen, "--specimen");
  if (!load.empty()) setup.load_kg = ParseQuantity(load, Dimension::kMass, "--load");
  setup.model = StretchModel::kFem;
  setup.youngs_modulus_pa = material.youngs_modulus_pa;
  setup.duration_s = 2.0;
  const StretchResult fem = RunStretch(setup);
  CreepCurve curve;
  curve.label = "fem target";
  curve.setup = setup;
  for (double t = 0.02; t <= setup.duration_s + 1e-9; t += 0.02) {
    curve.time_s.push_back(t);
    curve.length_m.push_back(InterpolateLength(fem.curve, t));
  }
  return curve;
}

// Measured curves (markers) and, for creep fits, the fitted simulation of each.
Plot CurvesPlot(const Material& material, const std::vector<CreepCurve>& curves, bool simulate) {
  Plot plot;
  plot.title = material.name + ": " + material.model + " fit";
  plot.x_label = "time (s)";
  plot.y_label = "length (mm)";
  for (const CreepCurve& c : curves) {
    PlotSeries data{c.label.substr(c.label.find_last_of('/') + 1), c.time_s, {}, true};  // the file's name
    data.line = false;
    for (double l : c.length_m) data.y.push_back(l * 1e3);
    plot.series.push_back(data);
    if (!simulate) continue;
    StretchOptions fitted = c.setup;
    fitted.youngs_modulus_pa = material.youngs_modulus_pa;
    fitted.damping_s = material.damping_s;
    fitted.duration_s = c.time_s.back();
    const StretchResult result = RunStretch(fitted);
    PlotSeries fit{"fit, " + SpecimenLabel(c.setup.specimen), result.curve.time_s, {}};
    for (double l : result.curve.length_m) fit.y.push_back(l * 1e3);
    plot.series.push_back(fit);
  }
  return plot;
}

}  // namespace

CommandRunner AddCalibrateCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "calibrate", "Fit a material to test data (CSV: tensile, creep or ring-down) with Ceres, with uncertainties, into material.json");
  struct Args {
    std::vector<std::string> inputs;
    std::string output, kind{"auto"}, model{"neo-hookean"}, measure{"engineering"}, columns, plot, name;
    std::string density{"1070"}, sim{"none"};
    std::string specimen, load, dt{"5ms"};
    int resolution{4}, iterations{16}, threads{0};
    double max_strain{1.0};
    double poisson{0.45};
    bool relative{false};
    bool no_discretisation{false};
  };
  auto args = std::make_shared<Args>();
  command->add_option("data", args->inputs, "test data CSV files (fitted together)")->required();
  command->add_option("-o,--output", args->output, "material.json (softlab.material/1)")->required();
  command->add_option("--kind", args->kind, "auto, tensile, creep or ringdown")->capture_default_str();
  command->add_option("--model", args->model, "neo-hookean, mooney-rivlin, yeoh, ogden or linear")->capture_default_str();
  command->add_option("--measure", args->measure, "stress and strain the fit uses: engineering or true")
      ->capture_default_str();
  command->add_option("--max-strain", args->max_strain, "fit points up to this strain, in --measure (dimensionless)")
      ->capture_default_str();
  command->add_flag("--relative", args->relative, "relative residuals (stress error / measured stress)");
  command->add_option("--columns", args->columns,
                      "names of the columns of a file without header, e.g. stretch,stress_MPa");
  command->add_option("--density", args->density, "material density (kg/m3, g/cm3)")->capture_default_str();
  command->add_option("--poisson", args->poisson, "Poisson ratio for the simulators, in (-1, 0.5)")
      ->capture_default_str();
  command->add_option("--name", args->name, "material name (default: from the data's metadata or file name)");
  command->add_option("--sim", args->sim,
                      "creep: the FEM body of the fit (fem, softlab-fem); also fit the position-based model to "
                      "the curves (pbd), or not (none)")
      ->capture_default_str();
  command->add_option("--plot", args->plot, "PNG of data and fit");
  command->add_option("--specimen", args->specimen,
                      "creep and pbd: sheet thickness x width x length (default: the file's metadata, else 0.5x5x20cm)");
  command->add_option("--load", args->load, "creep and pbd: hanging mass (default: the file's metadata, else 10g)");
  command->add_option("--resolution", args->resolution, "creep and pbd: mesh cells across the width")
      ->capture_default_str();
  command->add_option("--dt", args->dt, "creep and pbd: simulation time step (s, ms)")->capture_default_str();
  command->add_option("--iterations", args->iterations, "pbd: position-solver iterations per step")
      ->capture_default_str();
  command->add_flag("--no-discretisation", args->no_discretisation,
                    "creep and pbd: skip the discretisation estimate (the fit repeated at 1.5x and 2x the "
                    "resolution and at half and a quarter of the step); the systematic parts are then unknown");
  command->add_option("--threads", args->threads, "simulations in parallel, 0 = all cores")->capture_default_str();

  return [args]() {
    const HyperelasticModel model = ParseHyperelasticModel(args->model);
    TensileFitOptions options;
    options.model = model;
    options.measure = ParseStrainMeasure(args->measure);
    options.max_strain = args->max_strain;
    options.relative_residuals = args->relative;
    const double density = ParseQuantity(args->density, Dimension::kDensity, "--density");
    if (!(density > 0)) throw InputError("--density must be positive (got " + args->density + ")");
    if (!(args->poisson > -1 && args->poisson < 0.5)) {
      throw InputError("--poisson must be in (-1, 0.5) (got " + FormatNumber(args->poisson) + ")");
    }
    if (!(args->max_strain > 0)) throw InputError("--max-strain must be positive");
    if (args->kind != "auto" && args->kind != "tensile" && args->kind != "creep" && args->kind != "ringdown") {
      throw InputError("calibrate: unknown --kind '" + args->kind + "' (expected auto, tensile, creep or ringdown)");
    }
    if (args->sim != "none" && args->sim != "fem" && args->sim != "softlab-fem" && args->sim != "pbd") {
      throw InputError("calibrate: unknown --sim '" + args->sim + "' (expected none, fem, softlab-fem or pbd)");
    }
    if (args->sim == "pbd" && args->kind == "ringdown") {
      throw InputError("calibrate: --sim pbd needs a modulus: use tensile or creep data");
    }
    CheckWritable(args->output);
    if (!args->plot.empty()) CheckWritable(args->plot);

    TestReadOptions read;
    if (!args->columns.empty()) read.columns = SplitList(args->columns, "--columns");
    std::vector<MaterialTest> tests;
    Material material;
    for (const std::string& path : args->inputs) {
      tests.push_back(ReadMaterialTest(path, read));
      material.sources.push_back({path, Sha256OfFile(path)});
      if (material.name.empty() && tests.back().metadata.count("Material")) material.name = tests.back().metadata.at("Material");
    }
    const bool creep = args->kind == "creep" || (args->kind == "auto" && !tests.front().is_tensile() && tests.front().is_creep());
    const bool ringdown = args->kind == "ringdown";
    if (!args->name.empty()) material.name = args->name;
    if (material.name.empty()) material.name = args->inputs.front();
    material.density_kg_m3 = density;
    material.poisson_ratio = args->poisson;
    material.max_strain = options.max_strain;

    // The simulation setup shared by creep fits and the pbd bridge.
    StretchOptions setup;
    setup.model = args->sim == "softlab-fem" ? StretchModel::kSoftlabFem : StretchModel::kFem;
    setup.density_kg_m3 = density;
    setup.poisson_ratio = args->poisson;
    setup.resolution = args->resolution;
    setup.dt_s = ParseQuantity(args->dt, Dimension::kTime, "--dt");
    setup.pbd_iterations = args->iterations;
    std::string invalid;
    if (!setup.IsValid(&invalid)) throw InputError("calibrate: " + invalid);
    SimulationFitOptions simulation;
    simulation.threads = args->threads;
    simulation.discretisation = !args->no_discretisation;
    std::vector<CreepCurve> curves;
    std::vector<double> stretch, stress;
    FitSummary fit;
    if (ringdown) {
      if (tests.size() != 1) throw InputError("calibrate: --kind ringdown takes one file");
      const CreepCurve curve = CreepCurveOf(tests.front(), setup, args->specimen, args->load);
      const RingdownFit ring = FitRingdown(curve.time_s, curve.length_m);
      fit = ring.fit;
      material.model = "ringdown";
      material.damping_s = ring.damping_time_s;
      material.damping_sigma_s = ring.damping_time_s * std::hypot(ring.damping_ratio_sigma / ring.damping_ratio,
                                                                  ring.fit.sigmas[3] / ring.fit.values[3]);
      std::cout << "damping ratio " << FormatNumber(ring.damping_ratio) << " +/- " << FormatNumber(ring.damping_ratio_sigma)
                << ", natural frequency " << FormatNumber(ring.natural_frequency_hz) << " +/- "
                << FormatNumber(ring.natural_frequency_sigma_hz) << " Hz, damping time 2 zeta / omega_n "
                << FormatNumber(ring.damping_time_s) << " s\n";
      curves.push_back(curve);
    } else if (creep) {
      for (const MaterialTest& test : tests) curves.push_back(CreepCurveOf(test, setup, args->specimen, args->load));
      const SimulationFitSummary result = FitCreepFem(curves, simulation);
      fit = result.fit;
      material.model = setup.model == StretchModel::kSoftlabFem ? "softlab-fem-creep" : "fem-creep";
      material.damping_s = fit.values[1];
      material.damping_sigma_s = fit.sigmas[1];
      material.discretisation = result.discretisation;
      // Unknown (null) when the estimate was skipped.
      const bool estimated = result.discretisation.estimated;
      material.youngs_modulus_systematic_pa = estimated ? result.discretisation.systematic[0] : NAN;
      material.damping_systematic_s = estimated ? result.discretisation.systematic[1] : NAN;
      std::cout << result.simulations << " simulations in " << FormatNumber(std::round(result.wall_seconds * 10) / 10)
                << " s\n";
    } else {
      for (const MaterialTest& test : tests) {
        if (!test.is_tensile()) {
          throw InputError(test.path + ": not a tensile test (needs a stress column and a strain or stretch column)");
        }
        const std::vector<double> s = StretchOf(test), p = NominalStressOf(test);
        stretch.insert(stretch.end(), s.begin(), s.end());
        stress.insert(stress.end(), p.begin(), p.end());
      }
      fit = FitTensile(stretch, stress, options);
      material.model = HyperelasticModelName(model);
      material.measure = StrainMeasureName(options.measure);
    }
    material.youngs_modulus_pa = ringdown ? NAN : fit.youngs_modulus_pa;  // a ring-down does not give E
    material.youngs_modulus_sigma_pa = ringdown ? NAN : fit.youngs_modulus_sigma_pa;
    material.parameter_names = fit.names;
    material.parameters = fit.values;
    material.parameter_sigmas = fit.sigmas;
    material.correlation = fit.correlation;
    material.rmse = fit.rmse;
    material.r2 = fit.r2;
    material.points = fit.points;
    material.termination = fit.termination;

    if (args->sim == "pbd") {
      // Target: the measured curves (creep), else the FEM sheet with the fitted E.
      std::vector<CreepCurve> targets = creep ? curves : std::vector<CreepCurve>{FemTargetCurve(setup, material, args->specimen, args->load)};
      for (CreepCurve& target : targets) target.setup.model = StretchModel::kPbd;
      const SimulationFitSummary bridge = FitPbdBridge(targets, simulation);
      material.has_pbd = true;
      material.pbd_stiffness = bridge.fit.values[0];
      material.pbd_damping_coefficient = bridge.fit.values[1];
      material.pbd_iterations = setup.pbd_iterations;
      material.pbd_dt_s = setup.dt_s;
      material.pbd_resolution = setup.resolution;
      material.pbd_discretisation = bridge.discretisation;
      std::cout << "pbd bridge: stiffness " << FormatNumber(bridge.fit.values[0]) << ", damping coefficient "
                << FormatNumber(bridge.fit.values[1]) << " (RMSE " << FormatNumber(bridge.fit.rmse) << " m, "
                << bridge.simulations << " simulations)\n"
                << DiscretisationReport(bridge.discretisation, bridge.fit.names, bridge.fit.values, bridge.fit.sigmas);
      if (bridge.fit.values[0] >= 1.0 - 1e-9) {
        std::cout << "warning: the pbd stiffness reached its bound 1: the sheet is stiffer than " << setup.pbd_iterations
                  << " iterations can make it; use more --iterations or a smaller --dt\n";
      }
    }
    WriteFileAtomic(args->output, MaterialJson(material));
    if (!args->plot.empty() && (creep || ringdown)) WritePlotPng(CurvesPlot(material, curves, creep), args->plot);

    if (!args->plot.empty() && !creep) {
      const bool true_measure = options.measure == StrainMeasure::kTrue;
      Plot plot;
      plot.title = material.name + ": " + material.model + " fit";
      plot.x_label = std::string(true_measure ? "true" : "engineering") + " strain (dimensionless)";
      plot.y_label = std::string(true_measure ? "true" : "engineering") + " stress (kPa)";
      PlotSeries data{"data", {}, {}, true}, curve{"fit", {}, {}};
      double top = 0;
      for (size_t i = 0; i < stretch.size(); ++i) {
        const double strain = true_measure ? std::log(stretch[i]) : stretch[i] - 1.0;
        if (strain > options.max_strain) continue;
        data.x.push_back(strain);
        data.y.push_back((true_measure ? stress[i] * stretch[i] : stress[i]) / 1e3);
        top = std::max(top, stretch[i]);
      }
      for (int k = 0; k <= 100; ++k) {
        const double lambda = 1.0 + (top - 1.0) * k / 100.0;
        const double p = ModelNominalStress(model, fit.values, lambda);
        curve.x.push_back(true_measure ? std::log(lambda) : lambda - 1.0);
        curve.y.push_back((true_measure ? p * lambda : p) / 1e3);
      }
      data.line = false;
      plot.series = {data, curve};
      WritePlotPng(plot, args->plot);
    }
    std::cout << fit.BriefReport() << DiscretisationReport(material.discretisation, fit.names, fit.values, fit.sigmas)
              << "wrote " << args->output << "\n";
    if (!fit.converged) std::cout << "warning: the fit did not converge: " << fit.termination << "\n";
    return 0;
  };
}

}  // namespace softlab
