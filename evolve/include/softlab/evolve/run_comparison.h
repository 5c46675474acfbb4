#pragma once
// Comparing independent runs (seeds of one setting, or settings against
// each other): the spread of the best fitness per generation across runs,
// as median and interquartile range. Used by `softlab compare-runs`, which
// collects a seed sweep's run folders (scripts/slurm/seeds.sbatch).

#include <string>
#include <vector>

namespace softlab {

/// The best fitness of each generation (generation g at index g - 1) from a
/// run folder's log.csv. InputError "path:line: ..." for a malformed file or
/// generations out of order.
std::vector<double> ReadBestPerGeneration(const std::string& log_csv_path);

/// Any numeric column of a log.csv ("best", "mean", ...), one value per
/// generation, with the same checks; InputError if the column is missing.
std::vector<double> ReadLogColumn(const std::string& log_csv_path, const std::string& column);

/// The q-quantile of `values` (q in [0, 1]) by linear interpolation between
/// order statistics (Hyndman and Fan's type 7, R's and NumPy's default).
double Quantile(std::vector<double> values, double q);

struct GenerationSpread {
  int generation{0};
  int runs{0};  // runs that reached this generation
  double median{0}, q1{0}, q3{0}, min{0}, max{0};
};

/// Per generation, over the runs that reached it.
std::vector<GenerationSpread> CompareRuns(const std::vector<std::vector<double>>& best_per_run);

}  // namespace softlab
