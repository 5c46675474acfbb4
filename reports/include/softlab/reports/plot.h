#pragma once
// Line plots as PNG, drawn with OpenCV: the one way every figure in softlab is
// made (stretch curves, sweeps, and later fits, gaits and validation). Axes are
// labelled with their units, ticks are round numbers, and every series has a
// legend entry.

#include <string>
#include <vector>

namespace softlab {

struct PlotSeries {
  std::string label;       // legend text
  std::vector<double> x;   // #points
  std::vector<double> y;   // #points
  bool markers{false};     // draw a dot at each point as well as the line
  bool dashed{false};      // dashed line (for theory or reference curves)
  bool line{true};         // join the points (false: markers only, for measured data)
};

struct Plot {
  std::string title;
  std::string x_label;     // with unit, for example "time (s)"
  std::string y_label;     // with unit, for example "length (mm)"
  std::vector<PlotSeries> series;
  int width_px{900};
  int height_px{600};
};

/// Renders the plot to PNG bytes. Non-finite points are skipped (a gap).
/// Throws InputError if there is no finite point at all.
std::string RenderPlotPng(const Plot& plot);

/// Renders and writes atomically to `path` (InputError if it cannot be written).
void WritePlotPng(const Plot& plot, const std::string& path);

/// Round tick positions covering [low, high], about `target` of them.
std::vector<double> NiceTicks(double low, double high, int target);

}  // namespace softlab
