// The FEM stretch test against linear elasticity: the conversion of E and nu to
// Bullet's Stable Neo-Hookean force, the load and self-weight terms, their
// scaling with width and length, and convergence under mesh refinement.

#include <gtest/gtest.h>

#include <cmath>

#include "softlab/core/error.h"
#include "softlab/sim/stretch.h"

namespace softlab {
namespace {

// Linear-elastic bar theory, without lateral contraction (nu = 0): the clamp
// then restrains nothing and the bar theory is exact up to finite strain.
constexpr double kLinearTolerance = 0.02;
// The same sheet against the finite-strain bar with the same energy.
constexpr double kHyperelasticTolerance = 0.005;
// nu from the lateral contraction at mid-length, far from clamp and load.
constexpr double kPoissonTolerance = 0.05;
// Silicone (nu = 0.45): the fixed clamp stops lateral contraction near the top,
// which stiffens the sheet; at the default resolution it stays this close.
constexpr double kClampedSiliconeTolerance = 0.05;
// Ratios of elongations (width doubling, length change).
constexpr double kScalingTolerance = 0.02;

StretchOptions Settling(double youngs_pa, double poisson) {
  StretchOptions o;
  o.model = StretchModel::kFem;
  o.youngs_modulus_pa = youngs_pa;
  o.poisson_ratio = poisson;
  o.stop_when_settled = true;
  return o;
}

double Elongation(const StretchOptions& o) {
  const StretchResult result = RunStretch(o);
  EXPECT_TRUE(result.summary.settled) << result.summary.BriefReport();
  return result.summary.elongation_m;
}

TEST(StretchFemTest, ElongationMatchesLinearTheoryAcrossModuli) {
  for (double youngs : {30e3, 69e3, 200e3, 1e6}) {
    const StretchOptions o = Settling(youngs, 0.0);
    const StretchResult result = RunStretch(o);
    const StretchSummary& s = result.summary;
    EXPECT_TRUE(s.settled) << s.BriefReport();
    EXPECT_NEAR(s.elongation_m / s.analytic_elongation_m, 1.0, kLinearTolerance) << s.BriefReport();
    EXPECT_NEAR(s.elongation_m / s.hyperelastic_elongation_m, 1.0, kHyperelasticTolerance)
        << s.BriefReport();
  }
}

TEST(StretchFemTest, PoissonRatioFromLateralContraction) {
  for (double nu : {0.3, 0.45}) {
    StretchOptions o = Settling(200e3, nu);
    o.load_kg = 0.05;  // more strain, clearer contraction
    const SheetModel sheet = BuildSheetModel(o);
    const BoxCells cells = SheetCells(o.specimen, o.resolution);
    const StretchResult result = RunStretch(o);
    const Eigen::MatrixX3d& x = result.final_positions;
    const int nx = cells.x + 1, ny = cells.y + 1, k = cells.z / 2;
    auto node = [&](int i, int j, int layer) { return i + nx * (j + ny * layer); };
    double width = 0.0, span = 0.0;
    for (int j = 0; j < ny; ++j) {
      width += (x(node(nx - 1, j, k), 0) - x(node(0, j, k), 0)) / ny;
      for (int i = 0; i < nx; ++i) {
        span += (x(node(i, j, k - 1), 2) - x(node(i, j, k + 1), 2)) / (nx * ny);
      }
    }
    const double rest_span = 2.0 * o.specimen.length_m / cells.z;
    const double axial = span / rest_span - 1.0;
    const double lateral = width / o.specimen.width_m - 1.0;
    EXPECT_GT(axial, 0.0);
    EXPECT_NEAR(-lateral / axial / nu, 1.0, kPoissonTolerance) << "nu " << nu;
    (void)sheet;
  }
}

TEST(StretchFemTest, ClampedSiliconeConvergesUnderRefinement) {
  // Elongation grows as the mesh is refined (linear tets are too stiff) and the
  // step to the next resolution shrinks; the default stays near the theory.
  StretchOptions o = Settling(200e3, 0.45);
  std::vector<double> elongation;
  for (int resolution : {4, 6, 8}) {
    o.resolution = resolution;
    elongation.push_back(Elongation(o));
  }
  EXPECT_LT(elongation[0], elongation[1]);
  EXPECT_LT(elongation[1], elongation[2]);
  EXPECT_LT(elongation[2] - elongation[1], elongation[1] - elongation[0]);
  const StretchOptions defaults = Settling(200e3, 0.45);
  const double theory = LinearHangingElongation(HangingSheetOf(defaults));
  EXPECT_NEAR(Elongation(defaults) / theory, 1.0, kClampedSiliconeTolerance);
  EXPECT_LT(elongation[2], theory);  // a clamped sheet is stiffer than a free bar
}

// Load term = elongation with the load minus elongation without it.
double LoadTerm(StretchOptions o) {
  const double with_load = Elongation(o);
  o.load_kg = 0.0;
  return with_load - Elongation(o);
}

TEST(StretchFemTest, DoublingWidthHalvesLoadTerm) {
  StretchOptions o = Settling(100e3, 0.0);
  o.load_kg = 0.05;
  const double narrow = LoadTerm(o);
  o.specimen.width_m *= 2.0;
  o.resolution *= 2;  // same cell size
  const double wide = LoadTerm(o);
  EXPECT_NEAR(wide / narrow, 0.5, 0.5 * kScalingTolerance);
}

TEST(StretchFemTest, LongerSheetGivesPredictedChange) {
  StretchOptions o = Settling(100e3, 0.0);
  const double short_sheet = Elongation(o);
  const double short_theory = LinearHangingElongation(HangingSheetOf(o));
  o.specimen.length_m *= 1.5;
  const double long_sheet = Elongation(o);
  const double long_theory = LinearHangingElongation(HangingSheetOf(o));
  EXPECT_NEAR((long_sheet / short_sheet) / (long_theory / short_theory), 1.0, kScalingTolerance);
}

TEST(StretchFemTest, DynamicsOvershootThenSettle) {
  StretchOptions o = Settling(69e3, 0.45);
  o.stop_when_settled = false;
  o.duration_s = 1.0;
  const StretchResult result = RunStretch(o);
  EXPECT_GT(result.summary.overshoot_m, 0.0);  // released from rest, it swings past
  EXPECT_LT(result.summary.settle_time_s, 0.5);
  for (double length : result.curve.length_m) ASSERT_TRUE(std::isfinite(length));
}

TEST(StretchFemTest, BlowUpIsReportedNotReturned) {
  StretchOptions o = Settling(1e3, 0.45);
  o.load_kg = 20.0;  // 20 kg on a 1 kPa sheet: elements invert
  o.dt_s = 0.02;
  try {
    RunStretch(o);
    FAIL() << "no error";
  } catch (const SimulationError& e) {
    EXPECT_NE(std::string(e.what()).find("blew up"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace softlab
