// softlab stretch: one hanging-weight test, written as curve.csv (+ summary, plot).

#include <iostream>

#include "commands.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/reports/plot.h"
#include "softlab/reports/stretch_files.h"
#include "stretch_flags.h"

namespace softlab {

CommandRunner AddStretchCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "stretch", "Hanging-weight test of a soft sheet in Bullet: length over time");
  struct Args {
    StretchFlags flags;
    std::string output, summary, plot;
  };
  auto args = std::make_shared<Args>();
  args->flags.Register(command);
  command->add_option("-o,--output", args->output, "curve CSV: time_s,length_m,elongation_m")
      ->required();
  command->add_option("--summary", args->summary, "summary JSON (softlab.stretch-summary/1)");
  command->add_option("--plot", args->plot, "PNG plot of length over time");

  return [args]() {
    const StretchOptions options = args->flags.ToOptions();
    std::string error;
    if (!options.IsValid(&error)) throw InputError("stretch: " + error);
    // Fail on an unwritable output before the simulation, not after it.
    for (const std::string& path : {args->output, args->summary, args->plot}) {
      if (!path.empty()) CheckWritable(path);
    }
    const StretchResult result = RunStretch(options);
    WriteFileAtomic(args->output, StretchCurveCsv(result));
    if (!args->summary.empty()) {
      WriteFileAtomic(args->summary, StretchSummaryJson(options, result));
    }
    if (!args->plot.empty()) {
      Plot plot;
      plot.title = "Stretch test: " + SpecimenLabel(options.specimen) + ", " +
                   FormatNumber(options.load_kg * 1e3) + " g (" + result.summary.model + ")";
      plot.x_label = "time (s)";
      plot.y_label = "length (mm)";
      PlotSeries series{"simulated length", result.curve.time_s, {}};
      for (double length : result.curve.length_m) series.y.push_back(length * 1e3);
      plot.series.push_back(series);
      if (IsFiniteElement(options.model)) {
        const double rest = options.specimen.length_m + result.summary.analytic_elongation_m;
        plot.series.push_back({"linear theory (static)", {0.0, result.summary.simulated_s},
                               {rest * 1e3, rest * 1e3}, false, true});
      }
      WritePlotPng(plot, args->plot);
    }
    std::cout << result.summary.BriefReport() << "\n";
    return 0;
  };
}

}  // namespace softlab
