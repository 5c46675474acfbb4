#include "softlab/reports/stretch_figures.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "softlab/core/io.h"
#include "softlab/reports/plot.h"
#include "softlab/sim/stretch_batch.h"

namespace softlab {
namespace {

bool IsFem(const StretchOptions& base) { return IsFiniteElement(base.model); }

std::string ValueColumn(const StretchOptions& base) {
  return IsFem(base) ? "youngs_modulus_pa" : "stiffness";
}

// Applies one stiffness value to a copy of the options.
StretchOptions WithValue(const StretchOptions& base, double value) {
  StretchOptions options = base;
  (IsFem(base) ? options.youngs_modulus_pa : options.pbd_stiffness) = value;
  return options;
}

// Plot value: kPa for fem (readable axes), the raw number for pbd.
double PlotValue(const StretchOptions& base, double value) {
  return IsFem(base) ? value / 1e3 : value;
}

std::string ValueLabel(const StretchOptions& base, double value) {
  std::ostringstream out;
  if (IsFem(base)) {
    out << "E = " << value / 1e3 << " kPa";
  } else {
    out << "stiffness " << value;
  }
  return out.str();
}

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// figN_<model>.csv and .png in out_dir, checked writable before any run.
FigureOutput FigurePaths(int figure, const StretchOptions& base, const std::string& out_dir) {
  const std::string stem = JoinPath(out_dir, "fig" + std::to_string(figure) + "_" +
                                                 StretchModelName(base.model));
  FigureOutput output{stem + ".csv", stem + ".png"};
  CheckWritable(output.csv_path);
  return output;
}

}  // namespace

std::vector<SpecimenSize> PaperSpecimens() {
  return {{0.005, 0.05, 0.20}, {0.005, 0.10, 0.20}, {0.005, 0.05, 0.30}};
}

std::vector<double> DefaultFigure6Values(StretchModel model) {
  if (IsFiniteElement(model)) return {30e3, 69e3, 200e3};
  return {0.1, 0.2, 0.5, 1.0};
}

std::vector<double> DefaultFigure7Values(StretchModel model) {
  if (IsFiniteElement(model)) return {30e3, 50e3, 69e3, 100e3, 200e3, 500e3, 1e6};
  std::vector<double> values;
  for (int i = 1; i <= 20; ++i) values.push_back(0.05 * i);
  return values;
}

FigureOutput WriteFigure6(const StretchOptions& base, const std::vector<double>& values,
                          int threads, const std::string& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  FigureOutput output = FigurePaths(6, base, out_dir);

  std::vector<StretchOptions> runs;
  for (double value : values) runs.push_back(WithValue(base, value));
  const std::vector<StretchOutcome> outcomes = RunStretchBatch(runs, threads);

  CsvTable table;
  table.header = {ValueColumn(base), "time_s", "length_m", "elongation_m", "status"};
  Plot plot;
  plot.title = "Figure 6: " + SpecimenLabel(base.specimen) + " sheet, " +
               FormatNumber(base.load_kg * 1e3) + " g load (" + StretchModelName(base.model) + ")";
  plot.x_label = "time (s)";
  plot.y_label = "length (mm)";
  for (size_t i = 0; i < outcomes.size(); ++i) {
    const StretchOutcome& outcome = outcomes[i];
    ++output.runs;
    if (!outcome.ok) {
      ++output.failed;
      table.rows.push_back({FormatNumber(values[i]), "", "", "", "diverged: " + outcome.error});
      continue;
    }
    PlotSeries series;
    series.label = ValueLabel(base, values[i]);
    const StretchCurve& curve = outcome.result.curve;
    for (size_t k = 0; k < curve.time_s.size(); ++k) {
      const double length = curve.length_m[k];
      table.rows.push_back({FormatNumber(values[i]), FormatNumber(curve.time_s[k]),
                            FormatNumber(length), FormatNumber(length - base.specimen.length_m),
                            "ok"});
      series.x.push_back(curve.time_s[k]);
      series.y.push_back(length * 1e3);
    }
    plot.series.push_back(series);
  }
  // For fem, the linear-elastic resting length of each curve, dashed.
  if (IsFem(base)) {
    for (size_t i = 0; i < outcomes.size(); ++i) {
      if (!outcomes[i].ok) continue;
      const double rest = base.specimen.length_m + outcomes[i].result.summary.analytic_elongation_m;
      PlotSeries theory;
      theory.label = "theory, " + ValueLabel(base, values[i]);
      theory.x = {0.0, base.duration_s};
      theory.y = {rest * 1e3, rest * 1e3};
      theory.dashed = true;
      plot.series.push_back(theory);
    }
  }
  WriteFileAtomic(output.csv_path, table.ToString());
  if (output.failed < output.runs) WritePlotPng(plot, output.png_path);
  output.wall_seconds = Seconds(start);
  return output;
}

FigureOutput WriteFigure7(const StretchOptions& base, const std::vector<SpecimenSize>& specimens,
                          const std::vector<int>& resolutions, const std::vector<double>& values,
                          int threads, const std::string& out_dir) {
  const auto start = std::chrono::steady_clock::now();
  FigureOutput output = FigurePaths(7, base, out_dir);

  std::vector<StretchOptions> runs;
  for (const SpecimenSize& specimen : specimens) {
    for (int resolution : resolutions) {
      for (double value : values) {
        StretchOptions options = WithValue(base, value);
        options.specimen = specimen;
        options.resolution = resolution;
        options.stop_when_settled = true;
        runs.push_back(options);
      }
    }
  }
  const std::vector<StretchOutcome> outcomes = RunStretchBatch(runs, threads);

  CsvTable table;
  table.header = {"specimen", "resolution", "nodes", ValueColumn(base), "final_length_m",
                  "elongation_m", "settled", "settle_time_s", "analytic_elongation_m", "status"};
  Plot plot;
  plot.title = "Figure 7: sheets at rest, " + FormatNumber(base.load_kg * 1e3) + " g load (" +
               StretchModelName(base.model) + ")";
  plot.x_label = IsFem(base) ? "Young's modulus (kPa)" : "link stiffness (dimensionless)";
  // fem elongations are millimetres on 20-30 cm sheets: plot them, not lengths.
  plot.y_label = IsFem(base) ? "elongation at rest (mm)" : "resting length (mm)";
  size_t index = 0;
  for (const SpecimenSize& specimen : specimens) {
    for (int resolution : resolutions) {
      PlotSeries series;
      series.markers = true;
      int nodes = 0;
      for (double value : values) {
        const StretchOutcome& outcome = outcomes[index];
        const StretchOptions& run = runs[index++];
        ++output.runs;
        const std::string label = SpecimenLabel(specimen);
        if (!outcome.ok) {
          ++output.failed;
          table.rows.push_back({label, std::to_string(resolution), "", FormatNumber(value), "", "",
                                "", "", "", "diverged: " + outcome.error});
          series.x.push_back(PlotValue(base, value));
          series.y.push_back(std::numeric_limits<double>::quiet_NaN());
          continue;
        }
        const StretchSummary& s = outcome.result.summary;
        nodes = s.nodes;
        table.rows.push_back(
            {label, std::to_string(resolution), std::to_string(s.nodes), FormatNumber(value),
             FormatNumber(s.final_length_m), FormatNumber(s.elongation_m), s.settled ? "1" : "0",
             FormatNumber(s.settle_time_s),
             IsFem(run) ? FormatNumber(s.analytic_elongation_m) : "", "ok"});
        series.x.push_back(PlotValue(base, value));
        series.y.push_back((IsFem(base) ? s.elongation_m : s.final_length_m) * 1e3);
      }
      series.label = SpecimenLabel(specimen) + ", " + std::to_string(nodes) + " nodes";
      plot.series.push_back(series);
    }
    if (IsFem(base)) {
      PlotSeries theory;
      theory.label = SpecimenLabel(specimen) + ", linear theory";
      theory.dashed = true;
      for (double value : values) {
        StretchOptions options = WithValue(base, value);
        options.specimen = specimen;
        theory.x.push_back(PlotValue(base, value));
        theory.y.push_back(LinearHangingElongation(HangingSheetOf(options)) * 1e3);
      }
      plot.series.push_back(theory);
    }
  }
  WriteFileAtomic(output.csv_path, table.ToString());
  if (output.failed < output.runs) WritePlotPng(plot, output.png_path);
  output.wall_seconds = Seconds(start);
  return output;
}

}  // namespace softlab
