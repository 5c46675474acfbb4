#include "softlab/calib/synthetic_tests.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "softlab/calib/simulation_fit.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/core/random.h"
#include "softlab/sim/stretch.h"

namespace softlab {

bool SyntheticMaterial::IsValid(std::string* error) const {
  std::ostringstream why;
  if (!(youngs_modulus_pa > 0) || !(density_kg_m3 > 0) || !(damping_s >= 0)) {
    why << "E and density must be positive and damping zero or positive";
  } else if (!(poisson_ratio > -1 && poisson_ratio < 0.5)) {
    why << "Poisson ratio must be in (-1, 0.5) (got " << poisson_ratio << ")";
  } else if (!(max_strain > 0) || !(strain_step > 0 && strain_step <= max_strain)) {
    why << "the tensile strains must be positive, the step no larger than the range";
  } else if (!(stress_noise >= 0) || !(length_noise_m >= 0)) {
    why << "noise must be zero or positive";
  } else if (resolution < 1 || !(dt_s > 0) || !(duration_s > 0) || !(sample_s >= dt_s)) {
    why << "the hanging test needs a resolution, a positive step and duration, and samples no closer than the step";
  }
  if (error != nullptr) *error = why.str();
  return why.str().empty();
}

namespace {

void Check(const SyntheticMaterial& m) {
  std::string error;
  if (!m.IsValid(&error)) throw InputError("synthetic material: " + error);
}

std::string Header(const SyntheticMaterial& m, const std::string& noise, char delimiter) {
  std::ostringstream out;
  out << "Source" << delimiter << "synthetic - made by softlab synthesize from a known material - not a measurement\n"
      << "Material" << delimiter << m.name << "\n"
      << "True Young's modulus (kPa)" << delimiter << FormatNumber(m.youngs_modulus_pa / 1e3) << "\n"
      << "True damping time (s)" << delimiter << FormatNumber(m.damping_s) << "\n"
      << "Noise" << delimiter << noise << "\n"
      << "Seed" << delimiter << m.seed << "\n";
  return out.str();
}

}  // namespace

std::string SyntheticTensileCsv(const SyntheticMaterial& m) {
  Check(m);
  Random random(m.seed);
  std::string text = Header(m, "Gaussian " + FormatNumber(100 * m.stress_noise) + "% of stress", ';');
  text += "Specimen Thickness (mm);3\nSpecimen Width (mm);6\n";
  text += "Engineering Strain;Engineering Stress (MPa)\n";
  const double mu = m.youngs_modulus_pa / 3.0;  // incompressible Neo-Hookean: E = 3 mu
  const int points = static_cast<int>(std::floor(m.max_strain / m.strain_step + 1e-9));
  for (int i = 0; i <= points; ++i) {
    const double strain = i * m.strain_step, stretch = 1.0 + strain;
    const double stress = mu * (stretch - 1.0 / (stretch * stretch)) * (1.0 + m.stress_noise * random.Normal());
    char row[64];
    std::snprintf(row, sizeof(row), "%.4f;%.6f\n", strain, stress / 1e6);  // 1 Pa
    text += row;
  }
  return text;
}

std::string SyntheticHangingCsv(const SyntheticMaterial& m, const SpecimenSize& specimen, double load_kg, int index) {
  Check(m);
  if (!(load_kg > 0)) throw InputError("synthetic hanging test: the load must be positive");
  StretchOptions setup;
  setup.model = StretchModel::kFem;
  setup.specimen = specimen;
  setup.load_kg = load_kg;
  setup.density_kg_m3 = m.density_kg_m3;
  setup.youngs_modulus_pa = m.youngs_modulus_pa;
  setup.poisson_ratio = m.poisson_ratio;
  setup.damping_s = m.damping_s;
  setup.resolution = m.resolution;
  setup.dt_s = m.dt_s;
  setup.duration_s = m.duration_s;
  const StretchResult truth = RunStretch(setup);
  Random random(m.seed + 1000 * static_cast<uint64_t>(index + 1));
  std::string text = Header(m, "Gaussian " + FormatNumber(m.length_noise_m * 1e3) + " mm on length", ',');
  text += "Specimen Thickness (mm)," + FormatNumber(specimen.thickness_m * 1e3) + "\n";
  text += "Specimen Width (mm)," + FormatNumber(specimen.width_m * 1e3) + "\n";
  text += "Specimen Length (mm)," + FormatNumber(specimen.length_m * 1e3) + "\n";
  text += "Load (g)," + FormatNumber(load_kg * 1e3) + "\n";
  text += "time_s,length_mm\n";
  const int samples = static_cast<int>(std::floor(m.duration_s / m.sample_s + 1e-9));
  for (int i = 1; i <= samples; ++i) {
    const double t = i * m.sample_s;
    const double length = InterpolateLength(truth.curve, t) + m.length_noise_m * random.Normal();
    char row[64];
    std::snprintf(row, sizeof(row), "%.4f,%.4f\n", t, length * 1e3);  // 0.1 um
    text += row;
  }
  return text;
}

}  // namespace softlab
