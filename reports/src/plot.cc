#include "softlab/reports/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "raster.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

using raster::Bgr;
using raster::Image;

// Okabe-Ito first, then darker shades so up to twelve series stay distinct.
const Bgr kPalette[] = {{178, 114, 0},   {0, 94, 213},   {115, 158, 0},  {167, 121, 204},
                        {233, 180, 86},  {66, 228, 240}, {0, 159, 230},  {0, 0, 0},
                        {120, 120, 120}, {40, 40, 160},  {100, 60, 20},  {60, 120, 60}};

struct Spot {  // a point in pixels, not yet rounded
  double x, y;
};
raster::Point Pixel(Spot p) { return {static_cast<int>(std::lrint(p.x)), static_cast<int>(std::lrint(p.y))}; }

std::string TickLabel(double value, double step) {
  char buffer[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buffer, sizeof(buffer), "%.*f", std::min(decimals, 9), value);
  return std::string(buffer) == "-0" ? "0" : buffer;
}

void DrawDashed(Image* canvas, Spot a, Spot b, const Bgr& color) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  const double dash = 8.0;
  auto along = [&](double s) { return Pixel({a.x + (b.x - a.x) * (s / length), a.y + (b.y - a.y) * (s / length)}); };
  for (double s = 0; s < length; s += 2 * dash) {
    canvas->Line(along(s), along(std::min(s + dash, length)), color, 2, true);
  }
}

}  // namespace

std::vector<double> NiceTicks(double low, double high, int target) {
  if (!(high > low)) return {low};
  const double raw = (high - low) / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double factor : {1.0, 2.0, 2.5, 5.0, 10.0}) {
    step = factor * magnitude;
    if (step >= raw) break;
  }
  std::vector<double> ticks;
  for (double t = std::ceil(low / step - 1e-9) * step; t <= high + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

std::string RenderPlotPng(const Plot& plot) {
  // Data range over the finite points, padded by 5%.
  double x_low = std::numeric_limits<double>::infinity(), x_high = -x_low;
  double y_low = x_low, y_high = -x_low;
  for (const PlotSeries& s : plot.series) {
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x_low = std::min(x_low, s.x[i]);
      x_high = std::max(x_high, s.x[i]);
      y_low = std::min(y_low, s.y[i]);
      y_high = std::max(y_high, s.y[i]);
    }
  }
  if (!std::isfinite(x_low)) throw InputError("plot '" + plot.title + "': no finite data");
  auto pad = [](double* low, double* high) {
    const double span = *high - *low;
    const double margin = span > 0 ? 0.05 * span : std::max(std::abs(*low) * 0.05, 1e-9);
    *low -= margin;
    *high += margin;
  };
  pad(&x_low, &x_high);
  pad(&y_low, &y_high);

  const raster::Backend& draw = raster::Raster();
  const std::unique_ptr<Image> canvas = draw.NewImage(plot.width_px, plot.height_px, {255, 255, 255});
  const int left = 95, right = 25, top = 50, bottom = 70;
  const raster::Rect frame{left, top, plot.width_px - left - right, plot.height_px - top - bottom};
  auto to_pixel = [&](double x, double y) {
    return Spot{frame.x + (x - x_low) / (x_high - x_low) * frame.width,
                frame.y + frame.height - (y - y_low) / (y_high - y_low) * frame.height};
  };

  // Grid, ticks and tick labels.
  const Bgr grid{225, 225, 225}, ink{40, 40, 40}, white{255, 255, 255};
  const std::vector<double> x_ticks = NiceTicks(x_low, x_high, 8);
  const std::vector<double> y_ticks = NiceTicks(y_low, y_high, 6);
  const double x_step = x_ticks.size() > 1 ? x_ticks[1] - x_ticks[0] : 1.0;
  const double y_step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : 1.0;
  for (double t : x_ticks) {
    const int x = static_cast<int>(to_pixel(t, y_low).x);
    canvas->Line({x, frame.y}, {x, frame.y + frame.height}, grid, 1, false);
    const std::string label = TickLabel(t, x_step);
    const raster::TextExtent size = draw.MeasureText(label, 0.5, 1);
    canvas->Text(label, {x - size.width / 2, frame.y + frame.height + 20}, 0.5, ink, 1);
  }
  for (double t : y_ticks) {
    const int y = static_cast<int>(to_pixel(x_low, t).y);
    canvas->Line({frame.x, y}, {frame.x + frame.width, y}, grid, 1, false);
    const std::string label = TickLabel(t, y_step);
    const raster::TextExtent size = draw.MeasureText(label, 0.5, 1);
    canvas->Text(label, {frame.x - size.width - 8, y + size.height / 2}, 0.5, ink, 1);
  }
  canvas->Box(frame, ink, false);

  // Series, clipped to the frame.
  const std::unique_ptr<Image> clip = canvas->Region(frame);
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const PlotSeries& s = plot.series[k];
    const Bgr color = kPalette[k % (sizeof(kPalette) / sizeof(kPalette[0]))];
    bool have_previous = false;
    Spot previous{0, 0};
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        have_previous = false;
        continue;
      }
      const Spot on_canvas = to_pixel(s.x[i], s.y[i]);
      const Spot p{on_canvas.x - frame.x, on_canvas.y - frame.y};
      if (have_previous && s.line) {
        if (s.dashed) {
          DrawDashed(clip.get(), previous, p, color);
        } else {
          clip->Line(Pixel(previous), Pixel(p), color, 2, true);
        }
      }
      if (s.markers) clip->Disc(Pixel(p), 4, color, true);
      previous = p;
      have_previous = true;
    }
  }

  // Title, axis labels (y label rotated), legend.
  raster::TextExtent size = draw.MeasureText(plot.title, 0.7, 2);
  canvas->Text(plot.title, {(plot.width_px - size.width) / 2, 32}, 0.7, ink, 2);
  size = draw.MeasureText(plot.x_label, 0.6, 1);
  canvas->Text(plot.x_label, {frame.x + (frame.width - size.width) / 2, plot.height_px - 22}, 0.6, ink, 1);
  size = draw.MeasureText(plot.y_label, 0.6, 1);
  const std::unique_ptr<Image> level = draw.NewImage(size.width + 8, size.height + size.baseline + 8, white);
  level->Text(plot.y_label, {4, size.height + 4}, 0.6, ink, 1);
  const std::unique_ptr<Image> label = level->TurnedLeft();
  const int label_y = std::max(0, frame.y + (frame.height - label->height()) / 2);
  if (label_y + label->height() <= canvas->height() && label->width() + 8 <= left) canvas->Paste(*label, {8, label_y});
  int legend_width = 0;
  for (const PlotSeries& s : plot.series) {
    legend_width = std::max(legend_width, draw.MeasureText(s.label, 0.5, 1).width);
  }
  const int row = 22;
  const raster::Rect legend{frame.x + frame.width - legend_width - 60, frame.y + 10, legend_width + 50,
                            row * static_cast<int>(plot.series.size()) + 8};
  if (!plot.series.empty()) {
    canvas->Box(legend, white, true);
    canvas->Box(legend, grid, false);
  }
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const Bgr color = kPalette[k % (sizeof(kPalette) / sizeof(kPalette[0]))];
    const int y = legend.y + 15 + row * static_cast<int>(k);
    if (!plot.series[k].line) {
      // markers only
    } else if (plot.series[k].dashed) {
      DrawDashed(canvas.get(), Spot{legend.x + 8.0, 1.0 * y}, Spot{legend.x + 36.0, 1.0 * y}, color);
    } else {
      canvas->Line({legend.x + 8, y}, {legend.x + 36, y}, color, 2, true);
    }
    if (plot.series[k].markers) canvas->Disc({legend.x + 22, y}, 4, color, false);
    canvas->Text(plot.series[k].label, {legend.x + 42, y + 5}, 0.5, ink, 1);
  }
  return canvas->Png();
}

void WritePlotPng(const Plot& plot, const std::string& path) {
  WriteFileAtomic(path, RenderPlotPng(plot));
}

}  // namespace softlab
