#include "softlab/calib/test_data.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "softlab/core/error.h"
#include "softlab/core/io.h"

namespace softlab {
namespace {

std::string Trim(const std::string& text) {
  size_t begin = 0, end = text.size();
  while (begin < end && std::isspace(static_cast<unsigned char>(text[begin]))) ++begin;
  while (end > begin && std::isspace(static_cast<unsigned char>(text[end - 1]))) --end;
  std::string out = text.substr(begin, end - begin);
  if (out.size() >= 2 && out.front() == '"' && out.back() == '"') out = out.substr(1, out.size() - 2);
  return out;
}

std::vector<std::string> Split(const std::string& line, char delimiter) {
  std::vector<std::string> cells;
  std::string cell;
  std::stringstream stream(line);
  while (std::getline(stream, cell, delimiter)) cells.push_back(Trim(cell));
  if (!line.empty() && line.back() == delimiter) cells.push_back("");
  return cells;
}

bool IsNumber(const std::string& cell, double* value) {
  if (cell.empty()) return false;
  char* end = nullptr;
  *value = std::strtod(cell.c_str(), &end);
  return end != cell.c_str() && *end == '\0';
}

// What a column holds, and the factor to SI.
enum class Quantity { kNone, kTime, kEngStrain, kEngStress, kTrueStrain, kTrueStress, kStretch, kLength, kElongation };

struct Column {
  Quantity quantity{Quantity::kNone};
  double to_si{1.0};
  std::string name;  // as in the file
};

// "True Stress (MPa)" -> base "true stress", unit "mpa"; "stress_MPa" -> "stress", "mpa".
void BaseAndUnit(const std::string& name, std::string* base, std::string* unit) {
  std::string lower = AsciiLower(Trim(name));
  unit->clear();
  const size_t open = lower.find('(');
  if (open != std::string::npos && lower.back() == ')') {
    *unit = Trim(lower.substr(open + 1, lower.size() - open - 2));
    lower = Trim(lower.substr(0, open));
  } else {
    const size_t underscore = lower.find_last_of('_');
    if (underscore != std::string::npos) {
      const std::string tail = lower.substr(underscore + 1);
      static const char* kUnits[] = {"s", "ms", "min", "m", "cm", "mm", "pa", "kpa", "mpa", "gpa", "percent", "pct"};
      for (const char* u : kUnits) {
        if (tail == u) {
          *unit = tail;
          lower = lower.substr(0, underscore);
        }
      }
    }
  }
  for (char& c : lower) if (c == '_' || c == '-') c = ' ';
  *base = lower;
}

double UnitFactor(const std::string& unit, Quantity quantity, const std::string& path, const std::string& name) {
  const bool stress = quantity == Quantity::kEngStress || quantity == Quantity::kTrueStress;
  const bool length = quantity == Quantity::kLength || quantity == Quantity::kElongation;
  const bool strain = quantity == Quantity::kEngStrain || quantity == Quantity::kTrueStrain;
  if (unit.empty()) {
    if (stress || length || quantity == Quantity::kTime) {
      throw InputError(path + ": column '" + name + "' has no unit (write it as '" + name + " (MPa)' or '" + name + "_mm')");
    }
    return 1.0;
  }
  if (quantity == Quantity::kTime) {
    if (unit == "s") return 1.0;
    if (unit == "ms") return 1e-3;
    if (unit == "min") return 60.0;
  } else if (stress) {
    if (unit == "pa") return 1.0;
    if (unit == "kpa") return 1e3;
    if (unit == "mpa" || unit == "n/mm2" || unit == "n/mm^2") return 1e6;
    if (unit == "gpa") return 1e9;
  } else if (length) {
    if (unit == "m") return 1.0;
    if (unit == "cm") return 1e-2;
    if (unit == "mm") return 1e-3;
  } else if (strain) {
    if (unit == "%" || unit == "percent" || unit == "pct") return 1e-2;
    if (unit == "-" || unit == "mm/mm" || unit == "m/m") return 1.0;
  }
  throw InputError(path + ": column '" + name + "': unknown unit '" + unit + "'");
}

Column Classify(const std::string& name, const std::string& path) {
  std::string base, unit;
  BaseAndUnit(name, &base, &unit);
  Column column;
  column.name = name;
  if (base == "time") column.quantity = Quantity::kTime;
  else if (base == "true strain" || base == "log strain" || base == "logarithmic strain") column.quantity = Quantity::kTrueStrain;
  else if (base == "true stress" || base == "cauchy stress") column.quantity = Quantity::kTrueStress;
  else if (base == "engineering strain" || base == "strain" || base == "nominal strain") column.quantity = Quantity::kEngStrain;
  else if (base == "engineering stress" || base == "stress" || base == "nominal stress") column.quantity = Quantity::kEngStress;
  else if (base == "stretch" || base == "stretch ratio" || base == "lambda") column.quantity = Quantity::kStretch;
  else if (base == "length") column.quantity = Quantity::kLength;
  else if (base == "elongation" || base == "extension" || base == "displacement") column.quantity = Quantity::kElongation;
  if (column.quantity != Quantity::kNone) column.to_si = UnitFactor(unit, column.quantity, path, name);
  return column;
}

std::vector<double>* Target(MaterialTest* test, Quantity quantity) {
  switch (quantity) {
    case Quantity::kTime: return &test->time_s;
    case Quantity::kEngStrain: return &test->engineering_strain;
    case Quantity::kEngStress: return &test->engineering_stress_pa;
    case Quantity::kTrueStrain: return &test->true_strain;
    case Quantity::kTrueStress: return &test->true_stress_pa;
    case Quantity::kStretch: return &test->stretch;
    case Quantity::kLength: return &test->length_m_series;
    case Quantity::kElongation: return &test->elongation_m;
    case Quantity::kNone: break;
  }
  return nullptr;
}

char DetectDelimiter(const std::vector<std::string>& lines) {
  // The delimiter that appears most in the first lines with content.
  size_t counts[3] = {0, 0, 0};
  const char kCandidates[3] = {';', '\t', ','};
  for (size_t i = 0; i < std::min<size_t>(lines.size(), 40); ++i) {
    for (int k = 0; k < 3; ++k) counts[k] += std::count(lines[i].begin(), lines[i].end(), kCandidates[k]);
  }
  const int best = static_cast<int>(std::max_element(counts, counts + 3) - counts);
  return counts[best] > 0 ? kCandidates[best] : ',';
}

// Specimen sizes from metadata names such as "Specimen Thickness (mm)".
void ReadSpecimenMetadata(MaterialTest* test) {
  for (const auto& [name, value] : test->metadata) {
    std::string base, unit;
    BaseAndUnit(name, &base, &unit);
    double number = 0;
    if (!IsNumber(value, &number)) continue;
    const double factor = unit == "mm" ? 1e-3 : unit == "cm" ? 1e-2 : unit == "m" ? 1.0 : 0.0;
    if (factor == 0) continue;
    if (base.find("thickness") != std::string::npos) test->thickness_m = number * factor;
    if (base.find("width") != std::string::npos) test->width_m = number * factor;
    if (base.find("length") != std::string::npos && base.find("gauge") == std::string::npos) test->length_m = number * factor;
  }
}

}  // namespace

bool MaterialTest::is_tensile() const {
  const bool stress = !engineering_stress_pa.empty() || !true_stress_pa.empty();
  const bool strain = !engineering_strain.empty() || !true_strain.empty() || !stretch.empty();
  return stress && strain;
}

bool MaterialTest::is_creep() const {
  return !time_s.empty() && (!length_m_series.empty() || !elongation_m.empty());
}

MaterialTest ReadMaterialTest(const std::string& path, const TestReadOptions& options) {
  return ParseMaterialTest(ReadFileBytes(path), path, options);
}

MaterialTest ParseMaterialTest(const std::string& text, const std::string& path, const TestReadOptions& options) {
  std::istringstream in(text);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (lines.empty() && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    lines.push_back(line);
  }
  if (lines.empty()) throw InputError(Located(path, 0, "file is empty"));
  const char delimiter = DetectDelimiter(lines);

  MaterialTest test;
  test.path = path;
  // Find the header: the first row with a recognised column name, or use --columns.
  std::vector<Column> columns;
  size_t first_data = 0;
  if (!options.columns.empty()) {
    for (const std::string& name : options.columns) {
      columns.push_back(Classify(name, path));
      if (columns.back().quantity == Quantity::kNone) {
        throw InputError(path + ": --columns: unknown column '" + name + "' (expected for example stretch, stress_MPa, strain, time_s, length_mm)");
      }
    }
  } else {
    size_t h = 0;
    for (; h < lines.size(); ++h) {
      const std::vector<std::string> cells = Split(lines[h], delimiter);
      bool recognised = false;
      for (const std::string& cell : cells) recognised = recognised || Classify(cell, path).quantity != Quantity::kNone;
      double number = 0;
      if (recognised && !IsNumber(cells.empty() ? "" : cells[0], &number)) break;
      // A metadata row: a name and a value.
      if (cells.size() >= 2 && !cells[0].empty()) test.metadata[cells[0]] = cells[1];
    }
    if (h == lines.size()) {
      throw InputError(path + ": no header row with known columns (time_s, strain, stress_MPa, stretch, length_mm, ...); "
                       "for a file without header give --columns");
    }
    for (const std::string& cell : Split(lines[h], delimiter)) columns.push_back(Classify(cell, path));
    first_data = h + 1;
    ReadSpecimenMetadata(&test);
  }

  // Data rows: every recognised, non-empty column must parse.
  std::vector<bool> column_has_values(columns.size(), false);
  std::vector<std::vector<double>> values(columns.size());
  for (size_t r = first_data; r < lines.size(); ++r) {
    const int line_number = static_cast<int>(r + 1);
    if (Trim(lines[r]).empty()) continue;
    const std::vector<std::string> cells = Split(lines[r], delimiter);
    bool any = false;
    std::vector<double> row(columns.size(), NAN);
    for (size_t c = 0; c < columns.size() && c < cells.size(); ++c) {
      if (columns[c].quantity == Quantity::kNone || cells[c].empty()) continue;
      double value = 0;
      if (!IsNumber(cells[c], &value)) {
        const bool decimal_comma = delimiter != ',' && cells[c].find(',') != std::string::npos;
        throw InputError(Located(path, line_number, "column '" + columns[c].name + "': '" + cells[c] + "' is not a number" +
                                                        (decimal_comma ? " (decimal comma: write 0.5, not 0,5)" : "")));
      }
      if (!std::isfinite(value)) {
        throw InputError(Located(path, line_number, "column '" + columns[c].name + "': '" + cells[c] + "' is not finite"));
      }
      row[c] = value * columns[c].to_si;
      any = true;
    }
    if (!any) continue;
    // Keep the row only when every column that has values elsewhere has one here.
    for (size_t c = 0; c < columns.size(); ++c) {
      values[c].push_back(row[c]);
      column_has_values[c] = column_has_values[c] || std::isfinite(row[c]);
    }
    test.line.push_back(line_number);
  }
  if (test.line.empty()) throw InputError(path + ": no data rows");

  // Columns that are empty throughout are skipped; rows missing a value of a used column are dropped.
  std::vector<char> keep(test.line.size(), 1);
  for (size_t c = 0; c < columns.size(); ++c) {
    if (!column_has_values[c] || columns[c].quantity == Quantity::kNone) continue;
    for (size_t r = 0; r < keep.size(); ++r) keep[r] = keep[r] && std::isfinite(values[c][r]);
  }
  std::vector<int> lines_kept;
  for (size_t r = 0; r < keep.size(); ++r) if (keep[r]) lines_kept.push_back(test.line[r]);
  for (size_t c = 0; c < columns.size(); ++c) {
    if (!column_has_values[c] || columns[c].quantity == Quantity::kNone) continue;
    std::vector<double>* target = Target(&test, columns[c].quantity);
    if (!target->empty()) continue;  // the first column of a kind wins
    for (size_t r = 0; r < keep.size(); ++r) if (keep[r]) target->push_back(values[c][r]);
  }
  test.line = lines_kept;
  if (test.line.empty()) throw InputError(path + ": no row has a value in every column");

  return test;
}

void RequireIncreasingTime(const MaterialTest& test) {
  if (test.time_s.empty()) throw InputError(test.path + ": no time column (time_s, 'Time (s)', ...)");
  for (size_t r = 1; r < test.time_s.size(); ++r) {
    if (!(test.time_s[r] > test.time_s[r - 1])) {
      throw InputError(Located(test.path, test.line[r], "time does not increase (" + std::to_string(test.time_s[r - 1]) +
                                                            " s, then " + std::to_string(test.time_s[r]) + " s)"));
    }
  }
}

std::vector<double> StretchOf(const MaterialTest& test) {
  if (!test.stretch.empty()) return test.stretch;
  std::vector<double> stretch;
  if (!test.engineering_strain.empty()) {
    for (double e : test.engineering_strain) stretch.push_back(1.0 + e);
  } else {
    for (double e : test.true_strain) stretch.push_back(std::exp(e));
  }
  return stretch;
}

std::vector<double> NominalStressOf(const MaterialTest& test) {
  if (!test.engineering_stress_pa.empty()) return test.engineering_stress_pa;
  std::vector<double> nominal;
  const std::vector<double> stretch = StretchOf(test);
  for (size_t i = 0; i < test.true_stress_pa.size() && i < stretch.size(); ++i) {
    nominal.push_back(test.true_stress_pa[i] / stretch[i]);
  }
  return nominal;
}

}  // namespace softlab
