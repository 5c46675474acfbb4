#pragma once
// Quantities as people type them ("10g", "69kPa", "2ms", "0.5x5x20cm") converted
// to SI. Used by every CLI flag and by file readers at the input edge; nothing
// past the edge sees a non-SI number. A plain number is already SI.

#include <array>
#include <string>

namespace softlab {

/// The physical dimension a flag expects; it decides which unit suffixes are accepted.
enum class Dimension {
  kDimensionless,  // no suffix allowed
  kLength,         // m, cm, mm, um
  kMass,           // kg, g, mg
  kTime,           // s, ms, us, min
  kPressure,       // Pa, kPa, MPa, GPa
  kDensity,        // kg/m3, g/cm3, g/ml
};

/// Name of a dimension for messages: "length", "mass", ...
const char* DimensionName(Dimension dimension);

/// The accepted unit suffixes of a dimension, for messages: "m, cm, mm, um".
std::string UnitList(Dimension dimension);

/// The SI factor of a unit name of `dimension` ("mm" -> 1e-3). Throws
/// InputError naming `what` and the accepted units otherwise.
double UnitToSi(const std::string& unit, Dimension dimension, const std::string& what);

/// Parses "<number>[unit]" into SI. Throws InputError naming `what` (for
/// example "--load") and quoting the text when the number is malformed, not
/// finite, or the unit is unknown for the dimension.
double ParseQuantity(const std::string& text, Dimension dimension, const std::string& what);

/// Sheet dimensions, SI: thickness x width x length (m).
struct SpecimenSize {
  double thickness_m{0.005};
  double width_m{0.05};
  double length_m{0.20};
};

/// Parses "0.5x5x20cm" (one unit for all three) or "5mmx5cmx0.2m" (a unit
/// each); plain numbers are metres. Throws InputError unless there are exactly
/// three positive, finite sizes.
SpecimenSize ParseSpecimen(const std::string& text, const std::string& what);

/// "0.5x5x20cm", the short label used in tables and plot legends.
std::string SpecimenLabel(const SpecimenSize& size);

}  // namespace softlab
