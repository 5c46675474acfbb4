// C3D: the c3d.org sample trial in its three processor formats, the other
// shared files as their README says, the writer round trip in every processor
// and data format, and corrupt files.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "common/shared_data.h"
#include "common/temp_folder.h"
#include "softlab/core/error.h"
#include "softlab/core/io.h"
#include "softlab/validate/mocap.h"

namespace softlab {
namespace {

TEST(C3dTest, TheSampleTrialDecodesAlikeFromIntelDecAndMips) {
  const std::string folder = testing::SharedDataDir("c3d");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/c3d is absent: C3D sample files skipped";
  const MocapData intel = ReadC3d(folder + "/Eb015pi.c3d");
  const MocapData dec = ReadC3d(folder + "/Eb015vr.c3d");
  const MocapData mips = ReadC3d(folder + "/Eb015sr.c3d");
  EXPECT_EQ(intel.processor, "intel");
  EXPECT_EQ(dec.processor, "dec");
  EXPECT_EQ(mips.processor, "mips");
  EXPECT_FALSE(intel.floating_point);
  EXPECT_TRUE(dec.floating_point);
  for (const MocapData* d : {&intel, &dec, &mips}) {
    EXPECT_EQ(d->num_markers(), 26);
    EXPECT_EQ(d->num_frames(), 450);
    EXPECT_DOUBLE_EQ(d->rate_hz, 50.0);
    EXPECT_EQ(d->labels[0], "RFT1");
  }
  // Same points within the integer file's quantisation (POINT:SCALE mm), same gaps.
  const double quantum = std::fabs(intel.point_scale) * 1e-3;  // m
  int gaps = 0;
  for (int f = 0; f < 450; ++f) {
    for (int m = 0; m < 26; ++m) {
      ASSERT_EQ(intel.gap(f, m), dec.gap(f, m)) << f << " " << m;
      ASSERT_EQ(intel.gap(f, m), mips.gap(f, m)) << f << " " << m;
      if (intel.gap(f, m)) {
        ++gaps;
        continue;
      }
      EXPECT_LE((intel.at(f, m) - dec.at(f, m)).cwiseAbs().maxCoeff(), quantum);
      EXPECT_EQ(dec.at(f, m), mips.at(f, m));  // both float files: identical
    }
  }
  EXPECT_GT(gaps, 0);
}

TEST(C3dTest, TheOtherSampleFilesReadAsDocumented) {
  const std::string folder = testing::SharedDataDir("c3d");
  if (folder.empty()) GTEST_SKIP() << "../shared/data/c3d is absent: C3D sample files skipped";
  const MocapData basketball = ReadC3d(folder + "/basketball.c3d");
  EXPECT_EQ(basketball.units[0], "m");  // POINT:UNITS missing: metres
  for (int m = 0; m < basketball.num_markers(); ++m) EXPECT_EQ(basketball.CountGaps(m), basketball.num_frames());
  const MocapData cube = ReadC3d(folder + "/MyCube.c3d");
  EXPECT_EQ(cube.num_frames(), 1);
  EXPECT_EQ(cube.num_markers(), 14);
}

MocapData Fixture() {
  MocapData data;
  data.rate_hz = 120;
  data.labels = {"head", "tail", "left"};
  data.descriptions = {"front marker", "", "side"};
  for (int f = 0; f < 50; ++f) {
    for (int m = 0; m < 3; ++m) {
      data.positions.push_back(Eigen::Vector3d(0.1 * m + 0.001 * f, -0.05 + 0.01 * std::sin(f * 0.3), 0.02 + 0.0005 * m));
      data.residuals_m.push_back(0.0);
    }
  }
  data.at(7, 1) = Eigen::Vector3d::Constant(NAN);  // a gap
  data.residuals_m[7 * 3 + 1] = NAN;
  return data;
}

TEST(C3dTest, WrittenFilesReadBackInEveryProcessorAndDataFormat) {
  const MocapData original = Fixture();
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (bool floating : {true, false}) {
      const C3dWriteOptions options{processor, floating, "mm"};
      const std::string bytes = C3dBytes(original, options);
      const MocapData read = ParseC3d(bytes, "fixture.c3d");
      ASSERT_EQ(read.num_frames(), 50);
      ASSERT_EQ(read.labels, original.labels);
      EXPECT_EQ(read.descriptions, original.descriptions);
      EXPECT_DOUBLE_EQ(read.rate_hz, 120.0);
      EXPECT_EQ(read.floating_point, floating);
      // Float data hold float32 millimetres; integer data the scale's quantum.
      const double tolerance = floating ? 1e-7 : std::fabs(read.point_scale) * 1e-3 / 2 * 1.0001;
      for (int f = 0; f < 50; ++f) {
        for (int m = 0; m < 3; ++m) {
          ASSERT_EQ(read.gap(f, m), f == 7 && m == 1);
          if (!read.gap(f, m)) {
            EXPECT_LE((read.at(f, m) - original.at(f, m)).cwiseAbs().maxCoeff(), tolerance);
          }
        }
      }
      // Bit-exact: what was read writes the same bytes again.
      EXPECT_EQ(C3dBytes(read, options), bytes);
    }
  }
}

TEST(C3dTest, NonFiniteFloatCoordinatesAreGaps) {
  std::string bytes = C3dBytes(Fixture(), C3dWriteOptions{C3dProcessor::kIntel, true, "mm"});
  // Header word 9: the data's first 512-byte block; a frame is 3 markers x 4 float32.
  const int block = static_cast<uint8_t>(bytes[16]) | static_cast<uint8_t>(bytes[17]) << 8;
  const size_t frame3 = static_cast<size_t>(block - 1) * 512 + 3 * 48;
  bytes.replace(frame3 + 4, 4, std::string("\x00\x00\xc0\x7f", 4));       // marker 0's Y: a quiet NaN
  bytes.replace(frame3 + 16 + 8, 4, std::string("\x00\x00\x80\x7f", 4));  // marker 1's Z: +infinity
  const MocapData read = ParseC3d(bytes, "nan.c3d");
  EXPECT_TRUE(read.gap(3, 0));
  EXPECT_TRUE(read.gap(3, 1));
  EXPECT_FALSE(read.gap(3, 2));
  EXPECT_FALSE(read.gap(4, 0));
}

TEST(C3dTest, AnalogOnlyFilesWithoutPointsAreAccepted) {
  MocapData analog;
  analog.rate_hz = 1000;
  analog.frames_without_points = 25;
  const MocapData read = ParseC3d(C3dBytes(analog, {}), "analog.c3d");
  EXPECT_EQ(read.num_markers(), 0);
  EXPECT_EQ(read.num_frames(), 25);
  EXPECT_DOUBLE_EQ(read.rate_hz, 1000.0);
}

TEST(C3dTest, NoPointsUsedMeansNoLabelsWhateverTheFileLists) {
  // POINT:USED 0 beside a LABELS list of 3 (found by fuzzing): no markers,
  // and no labels, descriptions or units left over for them.
  std::string bytes = C3dBytes(Fixture(), {});
  const size_t used = bytes.find("USED");  // POINT's comes first
  ASSERT_NE(used, std::string::npos);
  ASSERT_EQ(bytes[used - 1], 1) << "the POINT group";
  bytes[used + 4 + 4] = 0;  // past the offset word, type and dimension count: the int16 value
  bytes[used + 4 + 5] = 0;
  const MocapData read = ParseC3d(bytes, "unused.c3d");
  EXPECT_EQ(read.num_markers(), 0);
  EXPECT_TRUE(read.labels.empty());
  EXPECT_TRUE(read.descriptions.empty());
  EXPECT_TRUE(read.units.empty());
}

std::string ErrorOf(const std::string& bytes) {
  try {
    ParseC3d(bytes, "bad.c3d");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(C3dTest, CorruptFilesGetAnErrorWithTheOffset) {
  const std::string good = C3dBytes(Fixture(), {});
  // Truncated in the frames: the frame count does not fit.
  EXPECT_NE(ErrorOf(good.substr(0, good.size() - 1024)).find("50 frames of 3 points and 0 analog samples need"),
            std::string::npos)
      << ErrorOf(good.substr(0, good.size() - 1024));
  // Truncated inside the header.
  EXPECT_EQ(ErrorOf(good.substr(0, 100)), "bad.c3d: offset 0: the file ends (100 bytes) before the header block");
  // A parameter section pointing past the end.
  std::string far = good;
  far[0] = static_cast<char>(200);
  EXPECT_NE(ErrorOf(far).find("before the parameter section"), std::string::npos) << ErrorOf(far);
  // Not a C3D file.
  std::string text(600, 'x');
  EXPECT_NE(ErrorOf(text).find("not a C3D file"), std::string::npos);
  // POINT:FRAMES claiming 32767 frames is refused before anything is allocated.
  std::string huge = good;
  const size_t frames = huge.find("FRAMES");
  ASSERT_NE(frames, std::string::npos);
  huge[frames + 6 + 2 + 2] = static_cast<char>(0xff);  // past the offset word, type and dimension count
  huge[frames + 6 + 2 + 3] = static_cast<char>(0x7f);
  EXPECT_NE(ErrorOf(huge).find("32767 frames of 3 points and 0 analog samples need 1572816 bytes"), std::string::npos)
      << ErrorOf(huge);
}

TEST(C3dTest, LabelsWithControlCharactersAreRefused) {
  // They could not be written to a Nexus CSV and read back.
  MocapData data = Fixture();
  data.labels[1] = "ta\x06il";
  const std::string message = ErrorOf(C3dBytes(data, {}));
  EXPECT_EQ(message.rfind("bad.c3d: offset ", 0), 0u) << message;
  EXPECT_NE(message.find(": POINT:LABELS: marker name 'ta\\x06il' holds control character 6"), std::string::npos) << message;
  data.labels[1] = "two\nlines\r";
  EXPECT_NE(ErrorOf(C3dBytes(data, {})).find("marker name 'two\\x0alines\\x0d' holds control character 10"), std::string::npos)
      << ErrorOf(C3dBytes(data, {}));
}

}  // namespace
}  // namespace softlab
