#include "softlab/evolve/run_comparison.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

std::vector<double> ReadBestPerGeneration(const std::string& path) {
  std::istringstream lines(ReadFileBytes(path));
  std::string line;
  int number = 1;
  if (!std::getline(lines, line) || line.rfind("generation,best,", 0) != 0) {
    throw InputError(Located(path, number, "not a softlab log.csv (the header must start generation,best,)"));
  }
  std::vector<double> best;
  while (std::getline(lines, line)) {
    ++number;
    if (line.empty()) continue;
    std::istringstream cells(line);
    std::string generation, value;
    std::getline(cells, generation, ',');
    std::getline(cells, value, ',');
    char* end = nullptr;
    const long g = std::strtol(generation.c_str(), &end, 10);
    if (generation.empty() || *end != '\0' || g != static_cast<long>(best.size()) + 1) {
      throw InputError(Located(path, number, "generation '" + generation + "' where " +
                                                 std::to_string(best.size() + 1) + " belongs"));
    }
    const double b = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !std::isfinite(b)) {
      throw InputError(Located(path, number, "best '" + value + "' is not a finite number"));
    }
    best.push_back(b);
  }
  if (best.empty()) throw InputError(path + ": no generations");
  return best;
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) throw InputError("quantile of no values");
  std::sort(values.begin(), values.end());
  const double h = (values.size() - 1) * q;
  const size_t low = static_cast<size_t>(std::floor(h));
  const size_t high = std::min(low + 1, values.size() - 1);
  return values[low] + (h - low) * (values[high] - values[low]);
}

std::vector<GenerationSpread> CompareRuns(const std::vector<std::vector<double>>& best_per_run) {
  size_t generations = 0;
  for (const auto& run : best_per_run) generations = std::max(generations, run.size());
  std::vector<GenerationSpread> spread;
  for (size_t g = 0; g < generations; ++g) {
    std::vector<double> values;
    for (const auto& run : best_per_run) {
      if (g < run.size()) values.push_back(run[g]);
    }
    GenerationSpread s;
    s.generation = static_cast<int>(g) + 1;
    s.runs = static_cast<int>(values.size());
    s.median = Quantile(values, 0.5);
    s.q1 = Quantile(values, 0.25);
    s.q3 = Quantile(values, 0.75);
    s.min = *std::min_element(values.begin(), values.end());
    s.max = *std::max_element(values.begin(), values.end());
    spread.push_back(s);
  }
  return spread;
}

}  // namespace softlab
