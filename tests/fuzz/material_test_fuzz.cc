// Fuzz target of the calibration CSV reader, with a header and, as for a file
// without one, with --columns; then what `softlab calibrate` asks of a test
// next (stretch, nominal stress, increasing time). A test that reads has one
// finite value per kept row in every column it has.

#include <cmath>

#include "fuzz_target.h"
#include "softlab/calib/test_data.h"

using namespace softlab;

namespace {

bool Finite(const std::vector<double>& values, size_t rows) {
  if (values.empty()) return true;
  if (values.size() != rows) return false;
  for (double v : values) {
    if (!std::isfinite(v)) return false;
  }
  return true;
}

void CheckTest(const MaterialTest& test) {
  const size_t rows = test.line.size();
  fuzz::Check(rows > 0, "a test without rows read");
  for (const std::vector<double>* column :
       {&test.time_s, &test.engineering_strain, &test.engineering_stress_pa, &test.true_strain, &test.true_stress_pa,
        &test.stretch, &test.length_m_series, &test.elongation_m}) {
    fuzz::Check(Finite(*column, rows), "a column with a non-finite value or the wrong length read");
  }
  if (test.is_tensile()) {
    fuzz::Check(StretchOf(test).size() == rows, "StretchOf gave the wrong length");
    fuzz::Check(NominalStressOf(test).size() == rows, "NominalStressOf gave the wrong length");
  }
  if (!test.time_s.empty()) RequireIncreasingTime(test);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text = fuzz::Bytes(data, size);
  const bool with_header = fuzz::Run("input.csv", [&] { CheckTest(ParseMaterialTest(text, "input.csv")); });
  TestReadOptions columns;
  columns.columns = {"stretch", "stress_MPa"};
  const bool with_columns = fuzz::Run("input.csv", [&] { CheckTest(ParseMaterialTest(text, "input.csv", columns)); });
  fuzz::last_input_read = with_header || with_columns;
  return 0;
}
