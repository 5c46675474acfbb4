#include "softlab/reports/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgcodecs.hpp>

#include "softlab/core/error.h"

namespace softlab {
namespace {

TEST(PlotTest, RendersDecodablePngOfRequestedSize) {
  Plot plot;
  plot.title = "test";
  plot.x_label = "time (s)";
  plot.y_label = "length (mm)";
  plot.series.push_back({"a", {0, 1, 2}, {200, 204, 203}});
  plot.series.push_back({"b", {0, 2}, {201, 201}, false, true});
  const std::string png = RenderPlotPng(plot);
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const cv::Mat image = cv::imdecode(std::vector<unsigned char>(png.begin(), png.end()),
                                     cv::IMREAD_COLOR);
  EXPECT_EQ(image.cols, plot.width_px);
  EXPECT_EQ(image.rows, plot.height_px);
  // Something other than white was drawn inside the frame.
  EXPECT_LT(cv::mean(image)[0], 254.0);
}

TEST(PlotTest, SkipsNonFiniteAndRefusesEmptyData) {
  Plot plot;
  plot.series.push_back({"gap", {0, 1, 2}, {1, NAN, 3}, true});
  EXPECT_NO_THROW(RenderPlotPng(plot));
  Plot empty;
  empty.series.push_back({"none", {0}, {NAN}});
  EXPECT_THROW(RenderPlotPng(empty), InputError);
}

TEST(PlotTest, NiceTicksAreRoundAndCoverRange) {
  const std::vector<double> ticks = NiceTicks(0.0, 3.0, 6);
  ASSERT_FALSE(ticks.empty());
  EXPECT_DOUBLE_EQ(ticks.front(), 0.0);
  EXPECT_DOUBLE_EQ(ticks.back(), 3.0);
  EXPECT_DOUBLE_EQ(ticks[1] - ticks[0], 0.5);
  EXPECT_EQ(NiceTicks(199.7, 204.6, 6).front(), 200.0);
}

}  // namespace
}  // namespace softlab
