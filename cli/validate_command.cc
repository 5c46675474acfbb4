// softlab validate: a motion-capture log against a simulated trace (or a table
// of trials): metrics.json, the paper's Figures 3-5 as PNG, report.html.

#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/json.h"
#include "softlab/core/units.h"
#include "softlab/reports/html.h"
#include "softlab/reports/plot.h"
#include "softlab/validate/compare.h"
#include "softlab/validate/mocap_files.h"

namespace softlab {
namespace {

std::map<std::string, std::string> ReadMarkerMap(const std::string& path) {
  std::map<std::string, std::string> map;
  if (path.empty()) return map;
  const Json json = ParseJsonText(ReadFileBytes(path), path);
  const JsonField root(json, path);
  if (!json.is_object() || json.empty()) root.Fail("a marker map is an object {\"measured label\": \"simulated label\", ...}");
  for (auto it = json.begin(); it != json.end(); ++it) map[it.key()] = JsonField(it.value(), path, "/" + it.key()).String();
  return map;
}

// Figures 3 and 4 (x(t) and y(t), simulation solid and measurement dashed) and the error over time.
std::vector<std::pair<std::string, std::string>> WriteFigures(const Comparison& c, const std::string& folder,
                                                              const std::string& label) {
  std::vector<std::pair<std::string, std::string>> figures;
  for (int axis = 0; axis < 2; ++axis) {
    Plot plot;
    const char* name = axis == 0 ? "x" : "y";
    plot.title = label + ": " + name + " of the markers' centroid over time";
    plot.x_label = "time (s)";
    plot.y_label = std::string(name) + " (mm)";
    PlotSeries sim{"simulated", c.time_s, {}};
    PlotSeries meas{"measured (aligned)", c.time_s, {}};
    meas.dashed = true;
    for (size_t i = 0; i < c.time_s.size(); ++i) {
      sim.y.push_back((c.simulated_centroid[i][axis] - c.simulated_centroid.front()[axis]) * 1e3);
      meas.y.push_back((c.measured_centroid[i][axis] - c.simulated_centroid.front()[axis]) * 1e3);
    }
    plot.series = {sim, meas};
    const std::string path = JoinPath(folder, std::string(name) + "_t.png");
    WritePlotPng(plot, path);
    figures.emplace_back(path, std::string("Figure ") + (axis == 0 ? "3" : "4") + " (after the paper): " + plot.title);
  }
  Plot error;
  error.title = label + ": mean marker error after alignment";
  error.x_label = "time (s)";
  error.y_label = "error (mm)";
  PlotSeries series{"error", c.time_s, {}};
  for (double e : c.error_m) series.y.push_back(e * 1e3);
  error.series = {series};
  const std::string path = JoinPath(folder, "error_t.png");
  WritePlotPng(error, path);
  figures.emplace_back(path, error.title);
  return figures;
}

std::string Mm(double metres) { return std::isfinite(metres) ? FormatNumber(std::round(metres * 1e5) / 100) : "-"; }
std::string Fixed(double value, double scale = 1e3) {
  return std::isfinite(value) ? FormatNumber(std::round(value * scale) / scale) : "-";
}

struct Trial {
  std::string measured, simulated, label;
  double period_s{0};
};

std::vector<Trial> ReadTrials(const std::string& path) {
  std::vector<Trial> trials;
  const std::vector<TableRow> rows = ReadTableRows(path);
  for (const TableRow& row : rows) {
    const std::vector<std::string>& cells = row.cells;
    if (&row == &rows.front()) {
      if (cells.size() < 2 || cells[0] != "measured" || cells[1] != "simulated") {
        throw InputError(Located(path, row.line, "the header must be measured,simulated[,label][,period_s]"));
      }
      continue;
    }
    if (cells.size() < 2) throw InputError(Located(path, row.line, "needs a measured and a simulated file"));
    Trial trial;
    trial.measured = BesideTable(path, cells[0]);
    trial.simulated = BesideTable(path, cells[1]);
    trial.label = cells.size() > 2 && !cells[2].empty() ? cells[2] : "trial " + std::to_string(trials.size() + 1);
    if (cells.size() > 3 && !cells[3].empty()) {
      trial.period_s = ParseQuantity(cells[3], Dimension::kTime, Located(path, row.line, "period_s"));
    }
    trials.push_back(trial);
  }
  if (trials.empty()) throw InputError(Located(path, rows.empty() ? 1 : rows.back().line, "no trials"));
  return trials;
}

// How the lag was found and how sure it is, in one sentence.
std::string LagNote(const Comparison& c) {
  if (c.lag_method == "none") {
    return "no time lag could be searched: the trials overlap by less than half within the lag bound";
  }
  const std::string method = c.lag_method == "shape" ? "the marker-pair distances' correlation" : "rigid registration";
  std::string note = "time lag " + Fixed(c.time_lag_s) + " s found by " + method + ", contrast " +
                     Fixed(c.lag_contrast) + " against the next best lag";
  if (std::isfinite(c.lag_next_best_s)) note += " (" + Fixed(c.lag_next_best_s) + " s)";
  if (!c.lag_determined) {
    note += ": the lag is not well determined (contrast under " + Fixed(kMinLagContrast) +
            "); the metrics assume it. A longer trial, or --max-lag under the gait's period, can settle it";
  }
  return note;
}

}  // namespace

std::vector<TableRow> ReadTableRows(const std::string& path) {
  std::stringstream lines(ReadFileBytes(path));
  std::vector<TableRow> rows;
  std::string line;
  int number = 0;
  while (std::getline(lines, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    TableRow row{number, {}};
    std::stringstream cells(line);
    std::string cell;
    while (std::getline(cells, cell, ',')) row.cells.push_back(cell);
    rows.push_back(row);
  }
  return rows;
}

std::string BesideTable(const std::string& table_path, const std::string& file) {
  const std::string folder =
      table_path.find('/') == std::string::npos ? "." : table_path.substr(0, table_path.rfind('/'));
  return !file.empty() && file[0] == '/' ? file : JoinPath(folder, file);
}

CommandRunner AddValidateCommand(CLI::App* app) {
  CLI::App* command = app->add_subcommand(
      "validate", "Compare motion capture with simulation: lag, rigid registration, errors, travel ratio (Figures 3-5)");
  struct Args {
    std::string measured, simulated, trials, output, map, period, max_lag, registration{"whole"}, first_window{"1s"};
  };
  auto args = std::make_shared<Args>();
  command->add_option("--measured", args->measured, "the motion-capture log: .c3d or Vicon Nexus .csv");
  command->add_option("--simulated", args->simulated, "trace.csv from softlab replay");
  command->add_option("--trials", args->trials, "trials.csv: measured,simulated[,label][,period_s] per line");
  command->add_option("-o,--output-dir", args->output, "folder for metrics.json, PNG figures, report.html")->required();
  command->add_option("--map", args->map, "markers.json: {\"measured label\": \"simulated label\", ...}");
  command->add_option("--period", args->period, "gait period (s, ms): lag as a phase, distance per cycle");
  command->add_option("--max-lag", args->max_lag, "largest time offset searched (s, ms; default one period or 2 s)");
  command->add_option("--registration", args->registration, "whole (the whole overlap) or first (the first window)")
      ->capture_default_str();
  command->add_option("--first-window", args->first_window, "with --registration first: its length (s)")
      ->capture_default_str();

  return [args]() {
    if (args->trials.empty() == (args->measured.empty() || args->simulated.empty())) {
      throw UsageError("give --measured and --simulated, or --trials");
    }
    CompareOptions base;
    base.marker_map = ReadMarkerMap(args->map);
    if (!args->period.empty()) base.period_s = ParseQuantity(args->period, Dimension::kTime, "--period");
    if (!args->max_lag.empty()) base.max_lag_s = ParseQuantity(args->max_lag, Dimension::kTime, "--max-lag");
    if (args->registration != "whole" && args->registration != "first") {
      throw UsageError("--registration must be whole or first, not '" + args->registration + "'");
    }
    base.register_first = args->registration == "first";
    base.first_window_s = ParseQuantity(args->first_window, Dimension::kTime, "--first-window");
    std::vector<Trial> trials;
    if (!args->trials.empty()) {
      trials = ReadTrials(args->trials);
    } else {
      trials.push_back({args->measured, args->simulated, "trial", base.period_s});
    }
    MakeDirectories(args->output);
    CheckWritable(JoinPath(args->output, "report.html"));

    HtmlReport report("softlab validate");
    std::vector<std::vector<std::string>> rows;
    std::vector<double> ratios, measured_travel, simulated_travel;
    PlotSeries measured_per_cycle{"measured", {}, {}, true}, simulated_per_cycle{"simulated", {}, {}, true};
    measured_per_cycle.dashed = true;
    Json trials_json = Json::array();
    for (size_t i = 0; i < trials.size(); ++i) {
      const Trial& trial = trials[i];
      CompareOptions options = base;
      if (trial.period_s > 0) options.period_s = trial.period_s;
      const MocapData measured = ReadMocapLog(trial.measured);
      const MocapData simulated = ReadMocapLog(trial.simulated);
      const Comparison c = CompareTrajectories(measured, simulated, options);
      const std::string lag_note = LagNote(c);
      if (!c.lag_determined) std::cerr << "softlab: warning: " << trial.measured << ": " << lag_note << "\n";
      const std::string folder = trials.size() == 1 ? args->output : JoinPath(args->output, "trial" + std::to_string(i + 1));
      MakeDirectories(folder);
      Json metrics = ComparisonJson(c, options);
      metrics["measured_file"] = trial.measured;
      metrics["simulated_file"] = trial.simulated;
      metrics["label"] = trial.label;
      WriteFileAtomic(JoinPath(folder, "metrics.json"), metrics.dump(2) + "\n");
      trials_json.push_back(metrics);
      if (std::isfinite(c.distance_ratio)) ratios.push_back(c.distance_ratio);
      if (std::isfinite(c.measured_distance_m) && std::isfinite(c.simulated_distance_m)) {
        measured_travel.push_back(c.measured_distance_m);
        simulated_travel.push_back(c.simulated_distance_m);
      }
      rows.push_back({trial.label, Fixed(c.time_lag_s), Mm(c.rmse_m), Mm(c.max_error_m), Mm(c.measured_distance_m),
                      Mm(c.simulated_distance_m), Fixed(c.distance_ratio), std::to_string(c.gaps)});
      if (options.period_s > 0) {
        measured_per_cycle.x.push_back(options.period_s);
        measured_per_cycle.y.push_back(c.measured_per_cycle_m * 1e3);
        simulated_per_cycle.x.push_back(options.period_s);
        simulated_per_cycle.y.push_back(c.simulated_per_cycle_m * 1e3);
      }
      report.Heading(trial.label);
      report.Paragraph("measured " + trial.measured + " against simulated " + trial.simulated + ": lag " +
                       Fixed(c.time_lag_s) + " s, RMSE " + Mm(c.rmse_m) + " mm, distance ratio " + Fixed(c.distance_ratio));
      report.Paragraph((c.lag_determined ? "" : "Warning: ") + lag_note);
      for (const auto& [png, caption] : WriteFigures(c, folder, trial.label)) report.Figure(png, caption);
    }
    const std::vector<std::string> header{"trial", "lag (s)", "RMSE (mm)", "max error (mm)", "measured travel (mm)",
                                          "simulated travel (mm)", "distance ratio", "gaps"};
    HtmlReport summary("softlab validate: " + std::to_string(trials.size()) + " trial" + (trials.size() > 1 ? "s" : ""));
    summary.Table(header, rows);
    Json stats = nullptr;
    if (!ratios.empty()) {
      double sum = 0, low = ratios[0], high = ratios[0];
      for (double r : ratios) {
        sum += r;
        low = std::min(low, r);
        high = std::max(high, r);
      }
      stats = {{"mean", sum / ratios.size()}, {"min", low}, {"max", high}, {"trials", ratios.size()}};
      summary.Paragraph("Distance ratio (measured / simulated travel) over " + std::to_string(ratios.size()) +
                        " trials: mean " + Fixed(sum / ratios.size()) + ", range " + Fixed(low) + " to " + Fixed(high) +
                        " (the paper: mean 0.35, range 0.11 to 0.74 over 50 tests).");
    }
    // Does the simulator rank the gaits as the robot does?
    const double rank = RankCorrelation(simulated_travel, measured_travel);
    if (std::isfinite(rank)) {
      summary.Paragraph("Rank correlation (Spearman) of simulated against measured travel over " +
                        std::to_string(measured_travel.size()) + " trials: " + Fixed(rank) +
                        " (1: the simulator orders the gaits as the robot does).");
    }
    // Figure 5 when the trials differ in period.
    const bool periods_differ =
        std::adjacent_find(measured_per_cycle.x.begin(), measured_per_cycle.x.end(), std::not_equal_to<double>()) !=
        measured_per_cycle.x.end();
    if (periods_differ) {
      Plot plot;
      plot.title = "Distance per cycle against gait period (Figure 5 after the paper)";
      plot.x_label = "gait period (s)";
      plot.y_label = "distance per cycle (mm)";
      simulated_per_cycle.line = measured_per_cycle.line = false;
      plot.series = {simulated_per_cycle, measured_per_cycle};
      const std::string path = JoinPath(args->output, "per_cycle.png");
      WritePlotPng(plot, path);
      summary.Figure(path, plot.title);
    }
    if (trials.size() > 1) {
      CsvTable table;
      table.header = {"label", "time_lag_s", "rmse_m", "max_error_m", "measured_distance_m", "simulated_distance_m",
                      "distance_ratio", "period_s", "gaps", "lag_method", "lag_contrast", "lag_determined"};
      for (const Json& m : trials_json) {
        auto cell = [&](const char* key) { return m[key].is_null() ? std::string() : m[key].is_string() ? m[key].get<std::string>() : FormatNumber(m[key].get<double>()); };
        table.rows.push_back({cell("label"), cell("time_lag_s"), cell("rmse_m"), cell("max_error_m"),
                              cell("measured_distance_m"), cell("simulated_distance_m"), cell("distance_ratio"),
                              cell("period_s"), cell("gaps"), cell("lag_method"), cell("lag_contrast"),
                              m["lag_determined"].get<bool>() ? "1" : "0"});
      }
      WriteFileAtomic(JoinPath(args->output, "trials.csv"), table.ToString());
      const Json rank_json =
          std::isfinite(rank) ? Json{{"spearman", rank}, {"trials", measured_travel.size()}} : Json(nullptr);
      const Json summary_json = {{"format", "softlab.trials/1"}, {"distance_ratio", stats},
                                 {"rank_correlation", rank_json}, {"trials", trials_json}};
      WriteFileAtomic(JoinPath(args->output, "summary.json"), summary_json.dump(2) + "\n");
    }
    summary.Append(report);
    WriteFileAtomic(JoinPath(args->output, "report.html"), summary.ToString());
    std::cout << "validate: " << trials.size() << " trial" << (trials.size() > 1 ? "s" : "") << ", distance ratio "
              << (stats.is_null() ? "-" : Fixed(stats["mean"].get<double>()))
              << (std::isfinite(rank) ? ", rank correlation " + Fixed(rank) : std::string()) << " -> " << args->output
              << "/report.html\n";
    return 0;
  };
}

}  // namespace softlab
