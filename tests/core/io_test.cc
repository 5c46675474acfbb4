#include "softlab/core/io.h"
#include "softlab/core/sha256.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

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

// FormatNumber is "%.Pg" with P the fewest digits, at least 6, that read
// back exactly: checked against that definition, written out, on numbers of
// every kind (integers, float32 values, random bits, powers of ten, limits).
TEST(IoTest, FormatNumberIsTheFewestDigitsFromSixThatReadBack) {
  auto definition = [](double value) {
    char buffer[32];
    for (int precision = 6; precision <= 17; ++precision) {
      std::snprintf(buffer, sizeof(buffer), "%.*g", precision, value);
      if (std::strtod(buffer, nullptr) == value) break;
    }
    return std::string(buffer);
  };
  std::vector<double> values = {0.0, -0.0, 1.0, 100000.0, 1e5, 2e4, 123456.0, 1234567.0, 1e15, 1e16, 1e17, 1e21, 1e-5,
                                1e-4, 0.0001234, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308,
                                INFINITY, -INFINITY, 0.1, 0.2, 0.3, 1.0 / 3.0, 69000.0, 0.005, 1e300};
  uint64_t state = 88172645463325252ull;
  for (int i = 0; i < 30000; ++i) {
    state ^= state << 13, state ^= state >> 7, state ^= state << 17;
    double bits;
    std::memcpy(&bits, &state, sizeof(bits));
    if (std::isfinite(bits)) values.push_back(bits);
    values.push_back(static_cast<double>(static_cast<float>((state >> 11) * 0x1.0p-40)) * 1e-3);  // float32 mm to m
    values.push_back(static_cast<double>(static_cast<int64_t>(state >> 40) - (1ll << 23)));
    values.push_back(std::ldexp(1.0, static_cast<int>(state % 2000) - 1000));
  }
  for (int e = -320; e <= 308; ++e) values.push_back(std::pow(10.0, e));
  for (double value : values) ASSERT_EQ(FormatNumber(value), definition(value)) << value;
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

TEST(ErrorTest, InputErrorsAreOneLineWhateverTheyQuote) {
  EXPECT_STREQ(InputError("a.csv:3: cell 'x\ny\r' is not a number").what(), "a.csv:3: cell 'x\\x0ay\\x0d' is not a number");
  EXPECT_STREQ(InputError(std::string("b.c3d: name '\x7f\x01\0'", 17)).what(), "b.c3d: name '\\x7f\\x01\\x00'");
  EXPECT_EQ(OneLine("plain text, unchanged: 10 g"), "plain text, unchanged: 10 g");
  EXPECT_EQ(OneLine("caf\xc3\xa9"), "caf\xc3\xa9");  // UTF-8 passes
}

// FIPS 180-4 test vectors.
TEST(Sha256Test, KnownAnswers) {
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(Sha256Hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

}  // namespace
}  // namespace softlab
