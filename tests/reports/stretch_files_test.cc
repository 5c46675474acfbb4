#include "softlab/reports/stretch_files.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

namespace softlab {
namespace {

TEST(StretchFilesTest, CurveCsvHasHeaderAndOneRowPerSample) {
  StretchOptions o;
  o.model = StretchModel::kPbd;
  o.duration_s = 0.05;
  const StretchResult result = RunStretch(o);
  const std::string csv = StretchCurveCsv(result);
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "time_s,length_m,elongation_m");
  int rows = 0;
  while (std::getline(lines, line)) ++rows;
  EXPECT_EQ(rows, 11);  // t = 0 and 10 steps of 5 ms
}

TEST(StretchFilesTest, SummaryJsonHasTheDocumentedFields) {
  StretchOptions o;
  o.duration_s = 0.1;
  const StretchResult result = RunStretch(o);
  const nlohmann::json json = nlohmann::json::parse(StretchSummaryJson(o, result));
  EXPECT_EQ(json["format"], "softlab.stretch-summary/1");
  for (const char* key : {"rest_length_m", "final_length_m", "elongation_m", "settle_time_s",
                          "overshoot_m", "nodes", "tets", "wall_seconds",
                          "analytic_elongation_m"}) {
    EXPECT_TRUE(json.contains(key)) << key;
  }
  EXPECT_DOUBLE_EQ(json["inputs"]["youngs_modulus_pa"].get<double>(), 69e3);
  EXPECT_GT(json["analytic_elongation_m"].get<double>(), 0.0);
  o.model = StretchModel::kPbd;
  const nlohmann::json pbd = nlohmann::json::parse(StretchSummaryJson(o, RunStretch(o)));
  EXPECT_TRUE(pbd["analytic_elongation_m"].is_null());
}

}  // namespace
}  // namespace softlab
