// softlab calibrate: material from real test data, with uncertainties, into
// material.json. This version fits tensile curves (hyperelastic models).

#include <cmath>
#include <iostream>

#include "commands.h"
#include "list_flags.h"
#include "softlab/calib/material_file.h"
#include "softlab/calib/tensile_fit.h"
#include "softlab/calib/test_data.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/sha256.h"
#include "softlab/core/units.h"
#include "softlab/reports/plot.h"

namespace softlab {

CommandRunner AddCalibrateCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "calibrate", "Fit a material to test data (CSV) with Ceres, with uncertainties, into material.json");
  struct Args {
    std::vector<std::string> inputs;
    std::string output, kind{"auto"}, model{"neo-hookean"}, measure{"engineering"}, columns, plot, name;
    std::string density{"1070"}, sim{"none"};
    double max_strain{1.0};
    double poisson{0.45};
    bool relative{false};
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
  command->add_option("--sim", args->sim, "simulator bridge to fit: none (fem and pbd bridges: see README)")
      ->capture_default_str();
  command->add_option("--plot", args->plot, "PNG of data and fit");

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
    if (args->kind != "auto" && args->kind != "tensile") {
      throw InputError("calibrate: --kind " + args->kind + " is not available in this version (tensile fits only)");
    }
    if (args->sim != "none") {
      throw InputError("calibrate: --sim " + args->sim + " is not available in this version (tensile fits only)");
    }
    CheckWritable(args->output);
    if (!args->plot.empty()) CheckWritable(args->plot);

    // Read every file; all must be tensile tests.
    TestReadOptions read;
    if (!args->columns.empty()) read.columns = SplitList(args->columns, "--columns");
    std::vector<double> stretch, stress;
    Material material;
    for (const std::string& path : args->inputs) {
      const MaterialTest test = ReadMaterialTest(path, read);
      if (!test.is_tensile()) {
        throw InputError(path + ": not a tensile test (needs a stress column and a strain or stretch column)" +
                         std::string(test.is_creep() ? "; creep fits are not available in this version" : ""));
      }
      const std::vector<double> s = StretchOf(test), p = NominalStressOf(test);
      stretch.insert(stretch.end(), s.begin(), s.end());
      stress.insert(stress.end(), p.begin(), p.end());
      material.sources.push_back({path, Sha256OfFile(path)});
      if (material.name.empty() && test.metadata.count("Material")) material.name = test.metadata.at("Material");
    }
    const FitSummary fit = FitTensile(stretch, stress, options);

    if (!args->name.empty()) material.name = args->name;
    if (material.name.empty()) material.name = args->inputs.front();
    material.density_kg_m3 = density;
    material.youngs_modulus_pa = fit.youngs_modulus_pa;
    material.youngs_modulus_sigma_pa = fit.youngs_modulus_sigma_pa;
    material.poisson_ratio = args->poisson;
    material.model = HyperelasticModelName(model);
    material.measure = StrainMeasureName(options.measure);
    material.max_strain = options.max_strain;
    material.parameter_names = fit.names;
    material.parameters = fit.values;
    material.parameter_sigmas = fit.sigmas;
    material.correlation = fit.correlation;
    material.rmse = fit.rmse;
    material.r2 = fit.r2;
    material.points = fit.points;
    material.termination = fit.termination;
    WriteFileAtomic(args->output, MaterialJson(material));

    if (!args->plot.empty()) {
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
    std::cout << fit.BriefReport() << "wrote " << args->output << "\n";
    if (!fit.converged) std::cout << "warning: the fit did not converge: " << fit.termination << "\n";
    return 0;
  };
}

}  // namespace softlab
