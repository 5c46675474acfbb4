// softlab compare-runs: a seed sweep's (or any set of) run folders as one
// table: the best fitness per generation across runs, median and
// interquartile range.

#include <iostream>

#include "commands.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/evolve/run_comparison.h"
#include "softlab/reports/plot.h"

namespace softlab {

CommandRunner AddCompareRunsCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "compare-runs", "Best fitness per generation across run folders: median and interquartile range (seed sweeps)");
  struct Args {
    std::vector<std::string> runs;
    std::string output, plot;
  };
  auto args = std::make_shared<Args>();
  command->add_option("runs", args->runs, "run folders (each with a log.csv)")->required();
  command->add_option("-o,--output", args->output,
                      "comparison.csv: generation,runs,median_best,q1_best,q3_best,min_best,max_best")
      ->required();
  command->add_option("--plot", args->plot, "also plot median and quartiles per generation to this PNG");

  return [args]() {
    CheckWritable(args->output);
    if (!args->plot.empty()) CheckWritable(args->plot);
    std::vector<std::vector<double>> best;
    for (const std::string& run : args->runs) best.push_back(ReadBestPerGeneration(JoinPath(run, "log.csv")));
    const std::vector<GenerationSpread> spread = CompareRuns(best);
    CsvTable table;
    table.header = {"generation", "runs", "median_best", "q1_best", "q3_best", "min_best", "max_best"};
    for (const GenerationSpread& s : spread) {
      table.rows.push_back({std::to_string(s.generation), std::to_string(s.runs), FormatNumber(s.median),
                            FormatNumber(s.q1), FormatNumber(s.q3), FormatNumber(s.min), FormatNumber(s.max)});
    }
    WriteFileAtomic(args->output, table.ToString());
    if (!args->plot.empty()) {
      Plot plot;
      plot.title = "Best fitness across " + std::to_string(args->runs.size()) + " runs";
      plot.x_label = "generation";
      plot.y_label = "best fitness (the runs' unit)";
      PlotSeries median{"median", {}, {}}, q1{"first quartile", {}, {}}, q3{"third quartile", {}, {}};
      q1.dashed = q3.dashed = true;
      for (const GenerationSpread& s : spread) {
        for (PlotSeries* p : {&median, &q1, &q3}) p->x.push_back(s.generation);
        median.y.push_back(s.median);
        q1.y.push_back(s.q1);
        q3.y.push_back(s.q3);
      }
      plot.series = {median, q1, q3};
      WritePlotPng(plot, args->plot);
    }
    const GenerationSpread& last = spread.back();
    std::cout << "compare-runs: " << args->runs.size() << " runs, generation " << last.generation << " (" << last.runs
              << " runs): median best " << FormatNumber(last.median) << ", IQR " << FormatNumber(last.q1) << " to "
              << FormatNumber(last.q3) << " -> " << args->output << "\n";
    return 0;
  };
}

}  // namespace softlab
