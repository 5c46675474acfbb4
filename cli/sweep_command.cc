// softlab sweep: Figures 6 and 7 of the paper, CSV and PNG, runs in parallel.

#include <iostream>

#include "commands.h"
#include "list_flags.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/reports/stretch_figures.h"
#include "stretch_flags.h"

namespace softlab {
namespace {

constexpr double kFigure7MaxDuration = 10.0;  // s, figure 7's default time to settle

std::string DescribeOutput(const FigureOutput& output) {
  std::string text = output.csv_path + ", " + output.png_path + " (" +
                     std::to_string(output.runs) + " runs";
  if (output.failed > 0) text += ", " + std::to_string(output.failed) + " diverged";
  return text + ", " + FormatNumber(std::round(output.wall_seconds * 10) / 10) + " s)";
}

}  // namespace

CommandRunner AddSweepCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "sweep", "Figures 6 and 7: length over time for several stiffnesses (6); resting length "
               "against stiffness for several sheets and resolutions (7)");
  struct Args {
    StretchFlags flags;
    int figure{6};
    std::string output_dir;
    std::string values, specimens{"0.5x5x20cm,0.5x10x20cm,0.5x5x30cm"}, resolutions{"3,6,9"};
    int threads{0};
  };
  auto args = std::make_shared<Args>();
  args->flags.Register(command);
  command->add_option("--figure", args->figure, "6 or 7")->required()->check(CLI::IsMember({6, 7}));
  command->add_option("-o,--output-dir", args->output_dir, "folder for figN_<model>.csv and .png")
      ->required();
  command->add_option("--values", args->values,
                      "stiffness values, comma-separated: pbd link stiffness (dimensionless) or "
                      "fem Young's modulus (Pa, kPa, MPa); default: the figure's own");
  command->add_option("--specimens", args->specimens, "figure 7: sheets, comma-separated")
      ->capture_default_str();
  command->add_option("--resolutions", args->resolutions,
                      "figure 7: cells across the width, comma-separated")
      ->capture_default_str();
  command->footer("Figure 7 runs stop once settled; there --duration is the longest a run may "
                  "take (default 10 s).");
  command->add_option("--threads", args->threads, "worker threads, 0 = all cores")
      ->capture_default_str();

  return [args, command]() {
    StretchOptions base = args->flags.ToOptions();
    const Dimension dimension =
        IsFiniteElement(base.model) ? Dimension::kPressure : Dimension::kDimensionless;
    MakeDirectories(args->output_dir);
    FigureOutput output;
    if (args->figure == 6) {
      const std::vector<double> values = args->values.empty()
                                             ? DefaultFigure6Values(base.model)
                                             : ParseQuantityList(args->values, dimension, "--values");
      output = WriteFigure6(base, values, args->threads, args->output_dir);
    } else {
      const std::vector<double> values = args->values.empty()
                                             ? DefaultFigure7Values(base.model)
                                             : ParseQuantityList(args->values, dimension, "--values");
      // Each run stops once settled; --duration is then the longest it may take.
      if (command->count("--duration") == 0) base.duration_s = kFigure7MaxDuration;
      output = WriteFigure7(base, ParseSpecimenList(args->specimens, "--specimens"),
                            ParseIntList(args->resolutions, "--resolutions"), values,
                            args->threads, args->output_dir);
    }
    std::cout << "figure " << args->figure << ": " << DescribeOutput(output) << "\n";
    return output.failed == output.runs ? 1 : 0;
  };
}

}  // namespace softlab
