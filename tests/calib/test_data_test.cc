// Reading material test CSVs as labs and databases write them.

#include "softlab/calib/test_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "common/temp_folder.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

std::string Write(const std::string& name, const std::string& content) {
  static const std::string folder = testing::MakeTempFolder("test_data_test");
  const std::string path = folder + "/" + name;
  std::ofstream(path, std::ios::binary) << content;
  return path;
}

std::string ErrorOf(const std::string& name, const std::string& content, const TestReadOptions& options = {}) {
  const std::string path = Write(name, content);
  try {
    const MaterialTest test = ReadMaterialTest(path, options);
    RequireIncreasingTime(test);
  } catch (const InputError& e) {
    const std::string message = e.what();
    return message.substr(message.find(name));  // without the folder
  }
  return "no error";
}

TEST(TestDataTest, ReadsDatabaseStyleSemicolonFileWithMetadata) {
  const std::string path = Write("srmd.csv",
                                 "\xEF\xBB\xBFPARAMETER;INFO;URL;;\r\n"
                                 "Specimen Thickness (mm);3;;;\r\n"
                                 "Specimen Width (mm);6;;;\r\n"
                                 "Specimen Length (mm);33;;;\r\n"
                                 "Material;EcoFlex30;;;\r\n"
                                 ";;;;\r\n"
                                 "Time (s);True Strain;True Stress (MPa);Engineering Strain;Engineering Stress (MPa)\r\n"
                                 "0.1;0.0953;0.0011;0.1;0.001\r\n"
                                 "0.2;0.1823;0.0024;0.2;0.002\r\n");
  const MaterialTest test = ReadMaterialTest(path);
  EXPECT_TRUE(test.is_tensile());
  EXPECT_DOUBLE_EQ(test.thickness_m, 0.003);
  EXPECT_DOUBLE_EQ(test.width_m, 0.006);
  EXPECT_DOUBLE_EQ(test.length_m, 0.033);
  EXPECT_EQ(test.metadata.at("Material"), "EcoFlex30");
  ASSERT_EQ(test.engineering_stress_pa.size(), 2u);
  EXPECT_DOUBLE_EQ(test.engineering_stress_pa[1], 2000.0);
  EXPECT_DOUBLE_EQ(test.true_stress_pa[0], 1100.0);
  EXPECT_EQ(test.line, (std::vector<int>{8, 9}));
  EXPECT_NEAR(StretchOf(test)[1], 1.2, 1e-12);
}

TEST(TestDataTest, EmptyEngineeringColumnsFallBackToTrueValues) {
  const std::string path = Write("true_only.csv",
                                 "Time (s);True Strain;True Stress (MPa);Engineering Strain;Engineering Stress (MPa)\n"
                                 "0.1;0.1;0.0011;;\n0.2;0.2;0.0024;;\n");
  const MaterialTest test = ReadMaterialTest(path);
  EXPECT_TRUE(test.engineering_stress_pa.empty());
  ASSERT_EQ(StretchOf(test).size(), 2u);
  EXPECT_NEAR(StretchOf(test)[0], std::exp(0.1), 1e-12);
  EXPECT_NEAR(NominalStressOf(test)[1], 2400.0 / std::exp(0.2), 1e-9);
}

TEST(TestDataTest, CommaTabAndHeaderlessFiles) {
  const MaterialTest comma = ReadMaterialTest(Write("c.csv", "time_s,length_mm\n0,200\n0.5,204.1\n"));
  EXPECT_TRUE(comma.is_creep());
  EXPECT_DOUBLE_EQ(comma.length_m_series[1], 0.2041);
  const MaterialTest tab = ReadMaterialTest(Write("t.csv", "strain\tstress_kPa\n0.1\t5\n0.2\t9\n"));
  EXPECT_DOUBLE_EQ(tab.engineering_stress_pa[1], 9000.0);
  TestReadOptions columns;
  columns.columns = {"stretch", "stress_MPa"};
  const MaterialTest treloar = ReadMaterialTest(Write("tr.txt", "1.02\t0.0255\n1.125\t0.1344\n"), columns);
  EXPECT_DOUBLE_EQ(treloar.stretch[1], 1.125);
  EXPECT_DOUBLE_EQ(treloar.engineering_stress_pa[0], 25500.0);
}

TEST(TestDataTest, ErrorsNameFileLineAndColumn) {
  EXPECT_EQ(ErrorOf("text.csv", "strain,stress_MPa\n0.1,0.01\n0.2,abc\n"),
            "text.csv:3: column 'stress_MPa': 'abc' is not a number");
  EXPECT_EQ(ErrorOf("comma.csv", "strain;stress_MPa\n0,1;0,01\n"),
            "comma.csv:2: column 'strain': '0,1' is not a number (decimal comma: write 0.5, not 0,5)");
  EXPECT_EQ(ErrorOf("nan.csv", "strain,stress_MPa\n0.1,nan\n"), "nan.csv:2: column 'stress_MPa': 'nan' is not finite");
  EXPECT_EQ(ErrorOf("unit.csv", "strain,stress\n0.1,1\n"),
            "unit.csv: column 'stress' has no unit (write it as 'stress (MPa)' or 'stress_mm')");
  EXPECT_NE(ErrorOf("none.csv", "a,b\n1,2\n").find("no header row with known columns"), std::string::npos);
  EXPECT_EQ(ErrorOf("back.csv", "time_s,length_mm\n0,200\n1,201\n0.5,202\n"),
            "back.csv:4: time does not increase (1.000000 s, then 0.500000 s)");
  EXPECT_EQ(ErrorOf("empty.csv", ""), "empty.csv: file is empty");
  EXPECT_EQ(ErrorOf("rows.csv", "strain,stress_MPa\n"), "rows.csv: no data rows");
}

}  // namespace
}  // namespace softlab
