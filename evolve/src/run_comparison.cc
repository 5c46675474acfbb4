#include "softlab/evolve/run_comparison.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {

std::vector<double> ReadBestPerGeneration(const std::string& path) { return ReadLogColumn(path, "best"); }

std::vector<double> ReadLogColumn(const std::string& path, const std::string& column) {
  std::istringstream lines(ReadFileBytes(path));
  std::string line;
  int number = 1;
  if (!std::getline(lines, line) || line.rfind("generation,best,", 0) != 0) {
    throw InputError(Located(path, number, "not a softlab log.csv (the header must start generation,best,)"));
  }
  std::vector<std::string> header;
  {
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) header.push_back(cell);
  }
  const size_t at = std::find(header.begin(), header.end(), column) - header.begin();
  if (at == header.size()) throw InputError(Located(path, number, "no column '" + column + "'"));
  std::vector<double> values;
  while (std::getline(lines, line)) {
    ++number;
    if (line.empty()) continue;
    std::vector<std::string> cells;
    std::istringstream in(line);
    for (std::string cell; std::getline(in, cell, ',');) cells.push_back(cell);
    const std::string generation = cells.empty() ? "" : cells[0];
    char* end = nullptr;
    const long g = std::strtol(generation.c_str(), &end, 10);
    if (generation.empty() || *end != '\0' || g != static_cast<long>(values.size()) + 1) {
      throw InputError(Located(path, number, "generation '" + generation + "' where " +
                                                 std::to_string(values.size() + 1) + " belongs"));
    }
    const std::string value = at < cells.size() ? cells[at] : "";
    const double v = std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0' || !std::isfinite(v)) {
      throw InputError(Located(path, number, column + " '" + value + "' is not a finite number"));
    }
    values.push_back(v);
  }
  if (values.empty()) throw InputError(path + ": no generations");
  return values;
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
