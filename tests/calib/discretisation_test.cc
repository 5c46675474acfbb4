// The discretisation estimate's arithmetic (calib/discretisation.h): the
// order and the limit of sequences with a known answer, the regimes, and
// chord refits on a problem whose optimum is known.

#include "softlab/calib/discretisation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace softlab {
namespace {

constexpr double kOrderTolerance = 1e-6;
constexpr double kLimitTolerance = 1e-9;

// v(h) = limit + c h^p at the calibrate levels: resolution r, 1.5 r, 2 r.
std::array<double, 3> Sequence(double limit, double c, double p, const std::array<double, 3>& h) {
  return {limit + c * std::pow(h[0], p), limit + c * std::pow(h[1], p), limit + c * std::pow(h[2], p)};
}

TEST(DiscretisationTest, RecoversTheOrderAndTheLimitOfAPowerLaw) {
  const std::array<double, 3> h = {1.0, 2.0 / 3.0, 0.5};
  for (double p : {1.0, 1.5, 2.0}) {
    const double formal = p == 1.0 ? 1.0 : 2.0;
    const ConvergenceEstimate e = EstimateConvergence(h, Sequence(10.0, -0.7, p, h), formal, 1e-12);
    EXPECT_NEAR(e.order, p, kOrderTolerance);
    EXPECT_EQ(e.regime, ConvergenceRegime::kAsymptotic);
    EXPECT_NEAR(e.error, 0.7, kLimitTolerance) << "limit minus the coarsest value";
    EXPECT_NEAR(e.systematic, 1.25 * 0.7, kLimitTolerance);
  }
}

TEST(DiscretisationTest, AnOrderAboveTheFormalOneExtrapolatesWithTheFormal) {
  const std::array<double, 3> h = {1.0, 0.5, 0.25};
  const ConvergenceEstimate e = EstimateConvergence(h, Sequence(3.0, 1.0, 2.5, h), 2.0, 1e-12);
  EXPECT_NEAR(e.order, 2.5, kOrderTolerance);
  EXPECT_EQ(e.regime, ConvergenceRegime::kAsymptotic);
  // With order 2 from the finer two: limit = v2 + (v2 - v1) / 3, farther than the truth.
  const std::array<double, 3> v = Sequence(3.0, 1.0, 2.5, h);
  EXPECT_NEAR(e.error, v[2] + (v[2] - v[1]) / 3.0 - v[0], kLimitTolerance);
  EXPECT_GT(std::abs(e.error), 1.0);
}

TEST(DiscretisationTest, ALowOrderExtrapolatesAsObservedAndAVeryLowOneWithFactorThree) {
  const std::array<double, 3> h = {1.0, 0.5, 0.25};
  // Order 0.3: used as observed (off-order, factor 1.25): the limit is exact.
  const ConvergenceEstimate slow = EstimateConvergence(h, Sequence(0.0, 1.0, 0.3, h), 2.0, 1e-12);
  EXPECT_NEAR(slow.order, 0.3, kOrderTolerance);
  EXPECT_EQ(slow.regime, ConvergenceRegime::kOffOrder);
  EXPECT_NEAR(slow.error, -1.0, kLimitTolerance);
  EXPECT_NEAR(slow.systematic, 1.25, kLimitTolerance);
  // Order 0.2: raised to 0.25, which extrapolates less far: factor 3.
  const std::array<double, 3> v = Sequence(0.0, 1.0, 0.2, h);
  const ConvergenceEstimate crawl = EstimateConvergence(h, v, 2.0, 1e-12);
  EXPECT_NEAR(crawl.order, 0.2, kOrderTolerance);
  EXPECT_EQ(crawl.regime, ConvergenceRegime::kOffOrder);
  const double b = std::pow(0.5, 0.25), c = std::pow(0.25, 0.25);
  EXPECT_NEAR(crawl.error, v[2] + (v[2] - v[1]) * c / (b - c) - v[0], kLimitTolerance);
  EXPECT_GT(crawl.error, -1.0) << "raising the order shortens the extrapolation";
  EXPECT_NEAR(crawl.systematic, 3.0 * std::abs(crawl.error), kLimitTolerance);
}

TEST(DiscretisationTest, OscillatingConvergedAndVanishingSequences) {
  const std::array<double, 3> h = {1.0, 0.5, 0.25};
  const ConvergenceEstimate flip = EstimateConvergence(h, {1.0, 1.2, 1.1}, 2.0, 1e-6);
  EXPECT_EQ(flip.regime, ConvergenceRegime::kOscillating);
  EXPECT_TRUE(std::isnan(flip.order));
  EXPECT_TRUE(std::isnan(flip.error)) << "no limit";
  EXPECT_NEAR(flip.systematic, 3.0 * 0.2, 1e-12);
  const ConvergenceEstimate still = EstimateConvergence(h, {1.0, 1.0 + 1e-7, 1.0 - 1e-7}, 2.0, 1e-6);
  EXPECT_EQ(still.regime, ConvergenceRegime::kConverged);
  EXPECT_DOUBLE_EQ(still.error, 0.0) << "nothing resolved";
  EXPECT_NEAR(still.systematic, 3e-7, 1e-12);
  const ConvergenceEstimate vanish = EstimateConvergence(h, {1.0, 1.1, 1.1 + 1e-8}, 2.0, 1e-6);
  EXPECT_EQ(vanish.regime, ConvergenceRegime::kOffOrder);
  EXPECT_NEAR(vanish.error, 0.1 + 1e-8, 1e-12) << "the finest value is the limit";
  EXPECT_NEAR(vanish.systematic, 3.0 * (0.1 + 1e-8), 1e-12);
}

// Changes that grow (or do not shrink) have no order and no limit; the
// systematic part is 3 x the distance to the limit at order 0.25, more than
// 3 x the largest change.
TEST(DiscretisationTest, ADivergingSequenceHasNoOrderAndNoLimit) {
  const std::array<double, 3> h = {1.0, 0.5, 0.25};
  for (const std::array<double, 3>& v : {std::array<double, 3>{1.0, 2.0, 3.0}, std::array<double, 3>{1.0, 1.5, 2.5}}) {
    const ConvergenceEstimate e = EstimateConvergence(h, v, 1.0, 1e-6);
    EXPECT_EQ(e.regime, ConvergenceRegime::kDiverging);
    EXPECT_EQ(std::string(ConvergenceRegimeName(e.regime)), "diverging");
    EXPECT_TRUE(std::isnan(e.order));
    EXPECT_TRUE(std::isnan(e.error));
    const double b = std::pow(0.5, 0.25), c = std::pow(0.25, 0.25);
    EXPECT_NEAR(e.systematic, 3.0 * (v[2] + (v[2] - v[1]) * c / (b - c) - v[0]), kLimitTolerance);
    EXPECT_GT(e.systematic, 3.0 * (v[2] - v[0]));
  }
  // The mesh's sizes: changes of order 0.02, just above the order search's
  // floor (0.01), still shrink (off-order); equal changes over the finer
  // level's smaller step in h do not.
  const std::array<double, 3> mesh = {1.0, 2.0 / 3.0, 0.5};
  EXPECT_EQ(EstimateConvergence(mesh, Sequence(0.0, 1.0, 0.02, mesh), 2.0, 1e-12).regime, ConvergenceRegime::kOffOrder);
  EXPECT_EQ(EstimateConvergence(mesh, {1.0, 2.0, 3.0}, 2.0, 1e-12).regime, ConvergenceRegime::kDiverging);
}

// Residuals linear in the parameters, r_L = A p - b_L: the chord step with
// the exact Jacobian lands on each level's optimum at once, and the second
// step confirms it.
TEST(DiscretisationTest, ChordRefitsReachEachLevelsOptimum) {
  Eigen::MatrixXd a(4, 2);
  a << 1, 0, 0, 1, 1, 1, 1, -1;
  const std::vector<Eigen::Vector4d> b = {{1, 2, 3, 0}, {2, 2, 4, 1}};
  const LevelResiduals evaluate = [&](const std::vector<int>& levels, const std::vector<std::vector<double>>& points,
                                      std::vector<std::vector<double>>* residuals) {
    for (size_t j = 0; j < levels.size(); ++j) {
      const Eigen::Vector2d p(points[j][0], points[j][1]);
      const Eigen::Vector4d r = a * p - b[levels[j]];
      (*residuals)[j].assign(r.data(), r.data() + 4);
    }
    return true;
  };
  const std::vector<RefinedFit> fits = ChordRefits(a, {0.0, 0.0}, {0.1, 0.1}, {-10, -10}, {10, 10}, 2, evaluate);
  ASSERT_EQ(fits.size(), 2u);
  for (int l = 0; l < 2; ++l) {
    const Eigen::Vector2d optimum = a.colPivHouseholderQr().solve(b[l]);
    EXPECT_NEAR(fits[l].values[0], optimum[0], 1e-12);
    EXPECT_NEAR(fits[l].values[1], optimum[1], 1e-12);
    EXPECT_TRUE(fits[l].converged);
    EXPECT_EQ(fits[l].iterations, 2);
  }
  // Bounds hold.
  const std::vector<RefinedFit> bounded = ChordRefits(a, {0.0, 0.0}, {0.1, 0.1}, {-10, -10}, {0.5, 10}, 1, evaluate);
  EXPECT_LE(bounded[0].values[0], 0.5);
}

// A level whose runs blow up is unknown, and says so: its values NaN, the
// part of the estimate it belongs to NaN (regime failed), and the printed
// report names it; the other part is still estimated.
TEST(DiscretisationTest, ALevelThatBlowsUpIsUnknownAndNamed) {
  const Eigen::MatrixXd a = Eigen::MatrixXd::Identity(1, 1);
  const LevelResiduals evaluate = [&](const std::vector<int>& levels, const std::vector<std::vector<double>>& points,
                                      std::vector<std::vector<double>>* residuals) {
    for (size_t j = 0; j < levels.size(); ++j) {
      if (levels[j] == 1) continue;  // blows up
      (*residuals)[j] = {points[j][0] - (10.0 + 0.5 * levels[j])};
    }
  };
  std::vector<RefinedFit> levels = ChordRefits(a, {10.0}, {0.01}, {0.0}, {100.0}, 4, evaluate);
  EXPECT_TRUE(levels[1].failed);
  EXPECT_EQ(levels[1].failure, "blows up");
  EXPECT_TRUE(std::isnan(levels[1].values[0]));
  EXPECT_FALSE(levels[1].converged);
  EXPECT_FALSE(levels[0].failed);
  EXPECT_EQ(levels[0].failure, "");
  for (RefinedFit& level : levels) level.refined = "step";
  levels[0].refined = levels[1].refined = "mesh";
  const DiscretisationError d = CombineRefinements({10.0}, {0.01}, levels, {1.0, 0.75, 0.5}, {1.0, 0.5, 0.25}, 2, 1);
  ASSERT_TRUE(d.estimated);
  EXPECT_EQ(d.mesh[0].regime, ConvergenceRegime::kFailed);
  EXPECT_TRUE(std::isnan(d.systematic[0]));
  EXPECT_NE(d.step[0].regime, ConvergenceRegime::kFailed);
  const std::string report = DiscretisationReport(d, {"x"}, {10.0}, {0.01});
  EXPECT_NE(report.find("mesh unknown (a refit failed)"), std::string::npos) << report;
  EXPECT_NE(report.find("(blows up)"), std::string::npos) << report;
  EXPECT_EQ(DiscretisationJson(d, {"x"})["levels"][1]["failure"], "blows up");
  EXPECT_TRUE(DiscretisationJson(d, {"x"})["levels"][0]["failure"].is_null());
}

TEST(DiscretisationTest, CombineAddsMeshAndStepInQuadrature) {
  std::vector<RefinedFit> levels(4);
  // Mesh: 10 + h^2 at h = 1, 2/3, 1/2; step: 11.1 - 0.1 dt at 1, 1/2, 1/4.
  levels[0].values = {10.0 + 4.0 / 9.0};
  levels[1].values = {10.25};
  levels[2].values = {11.05};
  levels[3].values = {11.075};
  const DiscretisationError d =
      CombineRefinements({11.0}, {0.01}, levels, {1.0, 2.0 / 3.0, 0.5}, {1.0, 0.5, 0.25}, 2.0, 1.0);
  ASSERT_TRUE(d.estimated);
  EXPECT_NEAR(d.mesh[0].error, -1.0, 1e-9);
  EXPECT_NEAR(d.step[0].error, 0.1, 1e-9);
  EXPECT_NEAR(d.systematic[0], std::hypot(1.25 * 1.0, 1.25 * 0.1), 1e-9);
  EXPECT_NEAR(d.total[0], std::hypot(0.01, d.systematic[0]), 1e-12);
  EXPECT_NEAR(d.extrapolated[0], 11.0 - 1.0 + 0.1, 1e-9);
  // A part with no limit (the step's changes flip sign): nothing extrapolated.
  levels = d.levels;
  levels[3].values = {11.04};
  const DiscretisationError flip =
      CombineRefinements({11.0}, {0.01}, levels, {1.0, 2.0 / 3.0, 0.5}, {1.0, 0.5, 0.25}, 2.0, 1.0);
  EXPECT_EQ(flip.step[0].regime, ConvergenceRegime::kOscillating);
  EXPECT_NEAR(flip.systematic[0], std::hypot(1.25 * 1.0, 3.0 * 0.05), 1e-9);
  EXPECT_TRUE(std::isnan(flip.extrapolated[0]));
  EXPECT_TRUE(DiscretisationJson(flip, {"x"})["parameters"]["x"]["extrapolated"].is_null());
  EXPECT_EQ(DiscretisationReport(flip, {"x"}, {11.0}, {0.01}).find("extrapolated"), std::string::npos);
}

}  // namespace
}  // namespace softlab
