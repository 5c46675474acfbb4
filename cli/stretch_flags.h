#pragma once
// The stretch-test flags shared by `softlab stretch`, `softlab sweep` and
// `softlab demo`: read as text (so units can be typed), converted to SI once.

#include <CLI/CLI.hpp>
#include <string>

#include "softlab/calib/material_file.h"
#include "softlab/sim/stretch.h"

namespace softlab {

struct StretchFlags {
  std::string model{"softlab-fem"};
  std::string specimen{"0.5x5x20cm"};
  std::string load{"10g"};
  std::string density{"1070"};
  std::string youngs{"69kPa"};
  double poisson{0.45};
  std::string damping{"0.02"};
  double solver_tolerance{1e-3};
  int solver_iterations{50};
  double stiffness{0.5};
  double damping_coefficient{0.01};
  int iterations{4};
  std::string duration{"3s"};
  std::string dt{"5ms"};
  int resolution{6};
  bool until_settled{false};
  double settle_tolerance{0.002};
  std::string settle_window{"0.5s"};
  std::string material;  // material.json; flags given explicitly take precedence


  /// Registers the flags on a command, each with its unit and default.
  void Register(CLI::App* command);
  /// The options in SI; throws InputError naming the flag on bad text.
  StretchOptions ToOptions() const;

 private:
  // Material values for every field whose flag was not given.
  void ApplyMaterial(const Material& material, StretchOptions* options) const;
  CLI::App* command_{nullptr};
};

}  // namespace softlab
