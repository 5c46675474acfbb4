#include "softlab/reports/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

// Okabe-Ito first, then darker shades so up to twelve series stay distinct.
const cv::Scalar kPalette[] = {{178, 114, 0},   {0, 94, 213},   {115, 158, 0},  {167, 121, 204},
                               {233, 180, 86},  {66, 228, 240}, {0, 159, 230},  {0, 0, 0},
                               {120, 120, 120}, {40, 40, 160},  {100, 60, 20},  {60, 120, 60}};
const int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string TickLabel(double value, double step) {
  char buffer[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buffer, sizeof(buffer), "%.*f", std::min(decimals, 9), value);
  return std::string(buffer) == "-0" ? "0" : buffer;
}

void DrawDashed(cv::Mat* canvas, cv::Point2d a, cv::Point2d b, const cv::Scalar& color) {
  const double length = cv::norm(b - a);
  const double dash = 8.0;
  for (double s = 0; s < length; s += 2 * dash) {
    const double e = std::min(s + dash, length);
    cv::line(*canvas, a + (b - a) * (s / length), a + (b - a) * (e / length), color, 2,
             cv::LINE_AA);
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

  cv::Mat canvas(plot.height_px, plot.width_px, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 95, right = 25, top = 50, bottom = 70;
  const cv::Rect frame(left, top, plot.width_px - left - right, plot.height_px - top - bottom);
  auto to_pixel = [&](double x, double y) {
    return cv::Point2d(frame.x + (x - x_low) / (x_high - x_low) * frame.width,
                       frame.y + frame.height - (y - y_low) / (y_high - y_low) * frame.height);
  };

  // Grid, ticks and tick labels.
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  const std::vector<double> x_ticks = NiceTicks(x_low, x_high, 8);
  const std::vector<double> y_ticks = NiceTicks(y_low, y_high, 6);
  const double x_step = x_ticks.size() > 1 ? x_ticks[1] - x_ticks[0] : 1.0;
  const double y_step = y_ticks.size() > 1 ? y_ticks[1] - y_ticks[0] : 1.0;
  for (double t : x_ticks) {
    const cv::Point2d p = to_pixel(t, y_low);
    cv::line(canvas, {int(p.x), frame.y}, {int(p.x), frame.y + frame.height}, grid, 1);
    const std::string label = TickLabel(t, x_step);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(label, kFont, 0.5, 1, &baseline);
    cv::putText(canvas, label, {int(p.x) - size.width / 2, frame.y + frame.height + 20}, kFont,
                0.5, ink, 1, cv::LINE_AA);
  }
  for (double t : y_ticks) {
    const cv::Point2d p = to_pixel(x_low, t);
    cv::line(canvas, {frame.x, int(p.y)}, {frame.x + frame.width, int(p.y)}, grid, 1);
    const std::string label = TickLabel(t, y_step);
    int baseline = 0;
    const cv::Size size = cv::getTextSize(label, kFont, 0.5, 1, &baseline);
    cv::putText(canvas, label, {frame.x - size.width - 8, int(p.y) + size.height / 2}, kFont, 0.5,
                ink, 1, cv::LINE_AA);
  }
  cv::rectangle(canvas, frame, ink, 1);

  // Series, clipped to the frame.
  cv::Mat clip = canvas(frame);
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const PlotSeries& s = plot.series[k];
    const cv::Scalar color = kPalette[k % (sizeof(kPalette) / sizeof(kPalette[0]))];
    const cv::Point2d origin(frame.x, frame.y);
    bool have_previous = false;
    cv::Point2d previous;
    for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        have_previous = false;
        continue;
      }
      const cv::Point2d p = to_pixel(s.x[i], s.y[i]) - origin;
      if (have_previous && s.line) {
        if (s.dashed) {
          DrawDashed(&clip, previous, p, color);
        } else {
          cv::line(clip, previous, p, color, 2, cv::LINE_AA);
        }
      }
      if (s.markers) cv::circle(clip, p, 4, color, cv::FILLED, cv::LINE_AA);
      previous = p;
      have_previous = true;
    }
  }

  // Title, axis labels (y label rotated), legend.
  int baseline = 0;
  cv::Size size = cv::getTextSize(plot.title, kFont, 0.7, 2, &baseline);
  cv::putText(canvas, plot.title, {(plot.width_px - size.width) / 2, 32}, kFont, 0.7, ink, 2,
              cv::LINE_AA);
  size = cv::getTextSize(plot.x_label, kFont, 0.6, 1, &baseline);
  cv::putText(canvas, plot.x_label, {frame.x + (frame.width - size.width) / 2, plot.height_px - 22},
              kFont, 0.6, ink, 1, cv::LINE_AA);
  size = cv::getTextSize(plot.y_label, kFont, 0.6, 1, &baseline);
  cv::Mat label(size.height + baseline + 8, size.width + 8, CV_8UC3, cv::Scalar(255, 255, 255));
  cv::putText(label, plot.y_label, {4, size.height + 4}, kFont, 0.6, ink, 1, cv::LINE_AA);
  cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int label_y = std::max(0, frame.y + (frame.height - label.rows) / 2);
  if (label_y + label.rows <= canvas.rows && label.cols + 8 <= left) {
    label.copyTo(canvas(cv::Rect(8, label_y, label.cols, label.rows)));
  }
  int legend_width = 0;
  for (const PlotSeries& s : plot.series) {
    legend_width = std::max(legend_width, cv::getTextSize(s.label, kFont, 0.5, 1, &baseline).width);
  }
  const int row = 22;
  const cv::Rect legend(frame.x + frame.width - legend_width - 60, frame.y + 10, legend_width + 50,
                        row * static_cast<int>(plot.series.size()) + 8);
  if (!plot.series.empty()) {
    cv::rectangle(canvas, legend, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::rectangle(canvas, legend, grid, 1);
  }
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const cv::Scalar color = kPalette[k % (sizeof(kPalette) / sizeof(kPalette[0]))];
    const int y = legend.y + 15 + row * static_cast<int>(k);
    if (!plot.series[k].line) {
      // markers only
    } else if (plot.series[k].dashed) {
      DrawDashed(&canvas, cv::Point2d(legend.x + 8, y), cv::Point2d(legend.x + 36, y), color);
    } else {
      cv::line(canvas, {legend.x + 8, y}, {legend.x + 36, y}, color, 2, cv::LINE_AA);
    }
    if (plot.series[k].markers) cv::circle(canvas, {legend.x + 22, y}, 4, color, cv::FILLED);
    cv::putText(canvas, plot.series[k].label, {legend.x + 42, y + 5}, kFont, 0.5, ink, 1,
                cv::LINE_AA);
  }

  std::vector<unsigned char> png;
  cv::imencode(".png", canvas, png);
  return std::string(png.begin(), png.end());
}

void WritePlotPng(const Plot& plot, const std::string& path) {
  WriteFileAtomic(path, RenderPlotPng(plot));
}

}  // namespace softlab
