#include "softlab/core/io.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/temp_folder.h"
#include "softlab/core/error.h"

namespace softlab {
namespace {

std::string TempFolder() { return testing::MakeTempFolder("io_test"); }

std::string Read(const std::string& path) { return testing::ReadText(path); }

TEST(IoTest, WriteFileAtomicWritesExactBytesAndLeavesNoTemporary) {
  const std::string folder = TempFolder();
  const std::string path = JoinPath(folder, "out.csv");
  WriteFileAtomic(path, std::string("a,b\n1,2\n\0x", 10));
  EXPECT_EQ(Read(path), std::string("a,b\n1,2\n\0x", 10));
  WriteFileAtomic(path, "replaced\n");
  EXPECT_EQ(Read(path), "replaced\n");
  EXPECT_EQ(std::system(("test -z \"$(ls " + folder + " | grep tmp)\"").c_str()), 0);
  std::system(("rm -rf " + folder).c_str());
}

TEST(IoTest, UnwritableTargetsGiveClearErrors) {
  try {
    WriteFileAtomic("/nonexistent-folder/curve.csv", "x");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(),
                 "cannot write '/nonexistent-folder/curve.csv': folder '/nonexistent-folder' does "
                 "not exist");
  }
  const std::string folder = TempFolder();
  try {
    CheckWritable(folder);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("it is a folder"), std::string::npos);
  }
  std::system(("rm -rf " + folder).c_str());
}

TEST(IoTest, FormatNumberRoundTripsAndIsShort) {
  EXPECT_EQ(FormatNumber(0.005), "0.005");
  EXPECT_EQ(FormatNumber(0.0), "0");
  EXPECT_EQ(FormatNumber(69000.0), "69000");
  for (double value : {0.1 + 0.2, 1.0 / 3.0, 2.0e-300, -123.456789012345678}) {
    EXPECT_EQ(std::strtod(FormatNumber(value).c_str(), nullptr), value);
  }
}

TEST(IoTest, CsvTableJoinsHeaderAndRows) {
  CsvTable table{{"time_s", "length_m"}, {{"0", "0.2"}, {"0.005", "0.2002"}}};
  EXPECT_EQ(table.ToString(), "time_s,length_m\n0,0.2\n0.005,0.2002\n");
}

TEST(IoTest, MakeDirectoriesCreatesParents) {
  const std::string folder = TempFolder();
  const std::string nested = JoinPath(folder, "a/b/c");
  MakeDirectories(nested);
  EXPECT_EQ(access(nested.c_str(), W_OK), 0);
  MakeDirectories(nested);  // idempotent
  std::system(("rm -rf " + folder).c_str());
}

}  // namespace
}  // namespace softlab
