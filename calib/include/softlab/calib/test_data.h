#pragma once
// Material test data from CSV: tensile curves (stress against strain or
// stretch) and hanging-weight curves (length against time), as test machines
// and databases write them. Columns are found by header name with the unit in
// the name ("Engineering Stress (MPa)", "length_mm", "time_s"); comma,
// semicolon or tab separated; metadata rows before the header are kept. Every
// value is converted to SI here. Used by `softlab calibrate`.

#include <map>
#include <string>
#include <vector>

namespace softlab {

/// One test as read. Columns the file does not have are empty vectors; all
/// present columns have one value per kept row.
struct MaterialTest {
  std::string path;
  std::map<std::string, std::string> metadata;  // rows before the header: name -> first value
  double thickness_m{0.0};                      // from metadata ("Specimen Thickness (mm)"), 0 if absent
  double width_m{0.0};
  double length_m{0.0};
  std::vector<int> line;                        // file line of each kept row
  std::vector<double> time_s;
  std::vector<double> engineering_strain;       // dimensionless
  std::vector<double> engineering_stress_pa;    // nominal stress
  std::vector<double> true_strain;              // logarithmic
  std::vector<double> true_stress_pa;           // Cauchy stress
  std::vector<double> stretch;                  // lambda = 1 + engineering strain
  std::vector<double> length_m_series;          // specimen length over time (m)
  std::vector<double> elongation_m;             // length - rest length (m)

  bool is_tensile() const;  // has a stress and a strain (or stretch) column
  bool is_creep() const;    // has time and a length or elongation column
};

struct TestReadOptions {
  /// Names for a file without a header, in column order, with units as in a
  /// header: {"stretch", "stress_MPa"} for Treloar's data.
  std::vector<std::string> columns;
};

/// Reads `path`. Throws InputError "path:line: column 'name': what" for text
/// where a number belongs, decimal commas, NaN or infinity; and "path: ..."
/// for a missing header, a column without unit, or no data rows.
MaterialTest ReadMaterialTest(const std::string& path, const TestReadOptions& options = {});

/// ReadMaterialTest on text already in memory; `origin` names it in errors.
MaterialTest ParseMaterialTest(const std::string& text, const std::string& origin,
                               const TestReadOptions& options = {});

/// For fits that use time (creep, ring-down): InputError "path:line: time does
/// not increase (...)" at the first row where it does not. Tensile fits do not
/// use time (some databases' time columns are garbled; SRMD's Ecoflex 00-30
/// file writes 40.10 s after 40.9 s).
void RequireIncreasingTime(const MaterialTest& test);

/// The stretch of each row: from `stretch`, else 1 + engineering strain, else
/// exp(true strain). Empty if the test has none of them.
std::vector<double> StretchOf(const MaterialTest& test);

/// Nominal (engineering) stress of each row: the column, or true stress /
/// stretch (incompressible). Empty if the test has neither.
std::vector<double> NominalStressOf(const MaterialTest& test);

}  // namespace softlab
