#pragma once
// Stand-in material test data, for the demo and for trying the calibration
// before a lab has its own: a pull-to-failure tensile curve and the paper's
// hanging-weight curves, made from a known material with sensor noise and
// written in the CSV layout `softlab calibrate` reads, each file labelled
// synthetic with the material and noise that made it. softlab ships no real
// measurements of its own; these say so in their first lines.

#include <cstdint>
#include <string>

#include "softlab/core/units.h"

namespace softlab {

/// The material behind the curves (the truth a calibration should recover)
/// and how the synthetic instruments measure it.
struct SyntheticMaterial {
  std::string name{"synthetic silicone"};
  double youngs_modulus_pa{150e3};
  double poisson_ratio{0.45};
  double density_kg_m3{1070.0};
  double damping_s{0.03};          // stiffness-proportional damping time (s)
  // Tensile test: Neo-Hookean, engineering strain 0 to max_strain.
  double max_strain{1.0};
  double strain_step{0.02};
  double stress_noise{0.01};       // relative Gaussian noise on stress
  // Hanging-weight tests: Bullet FEM sheet, finer than a calibration runs it.
  int resolution{6};
  double dt_s{0.005};
  double duration_s{1.0};
  double sample_s{0.01};
  double length_noise_m{2e-5};     // Gaussian noise on the measured length (m)
  uint64_t seed{1};

  bool IsValid(std::string* error) const;
};

/// A tensile test: metadata rows (source, material, specimen), then
/// "Engineering Strain;Engineering Stress (MPa)" rows.
std::string SyntheticTensileCsv(const SyntheticMaterial& material);

/// A hanging-weight test of `specimen` under `load_kg`: metadata rows
/// (source, material, specimen in mm, load in g), then "time_s,length_mm"
/// rows from the first sample after t = 0. `index` picks an independent
/// noise stream per file. Throws SimulationError if the sheet blows up.
std::string SyntheticHangingCsv(const SyntheticMaterial& material, const SpecimenSize& specimen, double load_kg,
                                int index);

}  // namespace softlab
