// softlab demo: the main job on bundled inputs. For now: the paper's Figures 6
// and 7 stretch experiments, with both Bullet models, as CSV and PNG.

#include <chrono>
#include <cmath>
#include <iostream>

#include "commands.h"
#include "softlab/core/io.h"
#include "softlab/reports/stretch_figures.h"

namespace softlab {

CommandRunner AddDemoCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "demo", "Run the main job on bundled inputs: Figures 6 and 7 (stretch tests)");
  struct Args {
    std::string output_dir{"demo-out"};
    int threads{0};
  };
  auto args = std::make_shared<Args>();
  command->add_option("-o,--output-dir", args->output_dir, "folder for every output")
      ->capture_default_str();
  command->add_option("--threads", args->threads, "worker threads, 0 = all cores")
      ->capture_default_str();

  return [args]() {
    MakeDirectories(args->output_dir);
    const auto start = std::chrono::steady_clock::now();
    struct Stage {
      const char* name;
      int figure;
      StretchModel model;
    };
    const Stage stages[] = {{"Figure 6, position-based (pbd)", 6, StretchModel::kPbd},
                            {"Figure 6, FEM in SI units (fem)", 6, StretchModel::kFem},
                            {"Figure 7, position-based (pbd)", 7, StretchModel::kPbd},
                            {"Figure 7, FEM in SI units (fem)", 7, StretchModel::kFem}};
    int stage_number = 0;
    for (const Stage& stage : stages) {
      std::cout << "[" << ++stage_number << "/4] " << stage.name << " ..." << std::flush;
      StretchOptions base;
      base.model = stage.model;
      FigureOutput output;
      if (stage.figure == 6) {
        output = WriteFigure6(base, DefaultFigure6Values(stage.model), args->threads,
                              args->output_dir);
      } else {
        base.duration_s = 10.0;
        output = WriteFigure7(base, PaperSpecimens(), {3, 6, 9},
                              DefaultFigure7Values(stage.model), args->threads, args->output_dir);
      }
      std::cout << " " << output.runs << " runs";
      if (output.failed > 0) std::cout << " (" << output.failed << " diverged)";
      std::cout << " in " << std::round(output.wall_seconds * 10) / 10 << " s -> "
                << output.csv_path << ", " << output.png_path << "\n";
    }
    const double total =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "demo finished in " << std::round(total) << " s; outputs in "
              << args->output_dir << "\n";
    return 0;
  };
}

}  // namespace softlab
