#include "softlab/core/units.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <vector>

#include "softlab/core/error.h"

namespace softlab {
namespace {

struct Unit {
  const char* suffix;
  double to_si;
};

const std::vector<Unit>& Units(Dimension dimension) {
  static const std::vector<Unit> kNone = {};
  static const std::vector<Unit> kLength = {{"m", 1.0}, {"cm", 1e-2}, {"mm", 1e-3}, {"um", 1e-6}};
  static const std::vector<Unit> kMass = {{"kg", 1.0}, {"g", 1e-3}, {"mg", 1e-6}};
  static const std::vector<Unit> kTime = {{"s", 1.0}, {"ms", 1e-3}, {"us", 1e-6}, {"min", 60.0}};
  static const std::vector<Unit> kPressure = {
      {"Pa", 1.0}, {"kPa", 1e3}, {"MPa", 1e6}, {"GPa", 1e9}};
  static const std::vector<Unit> kDensity = {
      {"kg/m3", 1.0}, {"g/cm3", 1e3}, {"g/ml", 1e3}};
  switch (dimension) {
    case Dimension::kDimensionless: return kNone;
    case Dimension::kLength: return kLength;
    case Dimension::kMass: return kMass;
    case Dimension::kTime: return kTime;
    case Dimension::kPressure: return kPressure;
    case Dimension::kDensity: return kDensity;
  }
  return kNone;
}

// Splits "12.5kPa" into the number and the suffix; false when no number leads.
bool SplitNumber(const std::string& text, double* value, std::string* suffix) {
  const char* begin = text.c_str();
  char* end = nullptr;
  *value = std::strtod(begin, &end);
  if (end == begin) return false;
  *suffix = std::string(end);
  // Allow one space between number and unit: "10 g".
  if (!suffix->empty() && (*suffix)[0] == ' ') suffix->erase(0, 1);
  return true;
}

}  // namespace

const char* DimensionName(Dimension dimension) {
  switch (dimension) {
    case Dimension::kDimensionless: return "dimensionless number";
    case Dimension::kLength: return "length";
    case Dimension::kMass: return "mass";
    case Dimension::kTime: return "time";
    case Dimension::kPressure: return "pressure";
    case Dimension::kDensity: return "density";
  }
  return "quantity";
}

std::string UnitList(Dimension dimension) {
  std::string out;
  for (const Unit& unit : Units(dimension)) {
    if (!out.empty()) out += ", ";
    out += unit.suffix;
  }
  return out.empty() ? "no unit" : out;
}

double ParseQuantity(const std::string& text, Dimension dimension, const std::string& what) {
  double value = 0.0;
  std::string suffix;
  if (!SplitNumber(text, &value, &suffix)) {
    throw InputError(what + ": '" + text + "' is not a number (expected a " +
                     DimensionName(dimension) + ", units: " + UnitList(dimension) + ")");
  }
  if (!std::isfinite(value)) {
    throw InputError(what + ": '" + text + "' is not finite");
  }
  if (suffix.empty()) return value;
  for (const Unit& unit : Units(dimension)) {
    if (suffix == unit.suffix) return value * unit.to_si;
  }
  throw InputError(what + ": unknown unit '" + suffix + "' in '" + text + "' (expected a " +
                   DimensionName(dimension) + ", units: " + UnitList(dimension) + ")");
}

double UnitToSi(const std::string& unit, Dimension dimension, const std::string& what) {
  for (const Unit& known : Units(dimension)) {
    if (unit == known.suffix) return known.to_si;
  }
  throw InputError(what + ": unknown unit '" + unit + "' (expected " + UnitList(dimension) + ")");
}

SpecimenSize ParseSpecimen(const std::string& text, const std::string& what) {
  // Split on 'x'; a unit on the last part only applies to all three.
  std::vector<std::string> parts;
  std::string part;
  std::stringstream stream(text);
  while (std::getline(stream, part, 'x')) parts.push_back(part);
  if (parts.size() != 3 || text.empty() || text.back() == 'x') {
    throw InputError(what + ": '" + text +
                     "' is not thickness x width x length (for example 0.5x5x20cm)");
  }
  double sizes[3];
  std::string shared_suffix;
  double ignored = 0.0;
  SplitNumber(parts[2], &ignored, &shared_suffix);
  for (int i = 0; i < 3; ++i) {
    double value = 0.0;
    std::string suffix;
    if (SplitNumber(parts[i], &value, &suffix) && suffix.empty() && i < 2) {
      parts[i] += shared_suffix;
    }
    sizes[i] = ParseQuantity(parts[i], Dimension::kLength, what);
    if (!(sizes[i] > 0.0)) {
      throw InputError(what + ": size '" + parts[i] + "' in '" + text + "' must be positive");
    }
  }
  return SpecimenSize{sizes[0], sizes[1], sizes[2]};
}

std::string SpecimenLabel(const SpecimenSize& size) {
  std::ostringstream out;
  out << size.thickness_m * 100 << "x" << size.width_m * 100 << "x" << size.length_m * 100
      << "cm";
  return out.str();
}

}  // namespace softlab
