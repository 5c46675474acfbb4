#pragma once
// Figures 6 and 7 of Rieffel et al. as CSV and PNG: the sheet's length over time
// for a few stiffness values (Figure 6), and its resting length against
// stiffness for several sheets and mesh resolutions (Figure 7). For `pbd` the
// stiffness is Bullet's dimensionless link stiffness; for `fem` it is Young's
// modulus, with the linear-elastic theory drawn beside the simulation.

#include <string>
#include <vector>

#include "softlab/sim/stretch.h"

namespace softlab {

struct FigureOutput {
  std::string csv_path;
  std::string png_path;
  int runs{0};
  int failed{0};          // runs that blew up (listed in the CSV, not plotted)
  double wall_seconds{0.0};
};

/// Figure 6: one curve per stiffness value (pbd stiffness, or E in Pa for fem),
/// everything else from `base`. Writes fig6_<model>.csv with columns
/// <stiffness column>,time_s,length_m,elongation_m, and fig6_<model>.png.
FigureOutput WriteFigure6(const StretchOptions& base, const std::vector<double>& values,
                          int threads, const std::string& out_dir);

/// Figure 7: resting length for every specimen x resolution x value; each run
/// stops once settled (at most base.duration_s). Writes fig7_<model>.csv with
/// columns specimen,resolution,nodes,<stiffness column>,final_length_m,
/// elongation_m,settled,settle_time_s,analytic_elongation_m,status and
/// fig7_<model>.png.
FigureOutput WriteFigure7(const StretchOptions& base, const std::vector<SpecimenSize>& specimens,
                          const std::vector<int>& resolutions, const std::vector<double>& values,
                          int threads, const std::string& out_dir);

/// The paper's three sheets: 0.5x5x20, 0.5x10x20 and 0.5x5x30 cm.
std::vector<SpecimenSize> PaperSpecimens();

/// Default stiffness values of each figure for a model.
std::vector<double> DefaultFigure6Values(StretchModel model);
std::vector<double> DefaultFigure7Values(StretchModel model);

}  // namespace softlab
