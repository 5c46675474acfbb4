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

// A long trial: 70,000 frames pass the header's 16-bit frame numbers; the
// count is carried by TRIAL:ACTUAL_END_FIELD (two 16-bit words) and a float
// POINT:FRAMES and LONG_FRAMES, in every processor and data format.
TEST(C3dTest, TrialsLongerThan65535FramesReadBack) {
  MocapData original;
  original.rate_hz = 200;
  original.labels = {"a", "b"};
  const int frames = 70000;
  for (int f = 0; f < frames; ++f) {
    original.positions.push_back(Eigen::Vector3d(1e-6 * f, 0.01, f % 1000 == 0 ? NAN : 0.02));
    original.positions.push_back(Eigen::Vector3d(0.03, 0.02 * std::sin(1e-3 * f), 0.01));
  }
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (bool floating : {true, false}) {
      const std::string bytes = C3dBytes(original, {processor, floating, "mm"});
      const MocapData read = ParseC3d(bytes, "long.c3d");
      ASSERT_EQ(read.num_frames(), frames);
      EXPECT_EQ(read.promised_frames, -1);
      EXPECT_TRUE(read.warnings.empty());
      EXPECT_TRUE(read.gap(69000, 0));
      EXPECT_FALSE(read.gap(69001, 0));
      const double tolerance = floating ? 1e-7 : std::fabs(read.point_scale) * 1e-3;
      EXPECT_NEAR(read.at(frames - 1, 0).x(), original.at(frames - 1, 0).x(), tolerance);
      EXPECT_NEAR(read.at(frames - 1, 1).y(), original.at(frames - 1, 1).y(), tolerance);
      EXPECT_EQ(C3dBytes(read, {processor, floating, "mm"}), bytes);
    }
  }
  // A short trial is written as before: no TRIAL group.
  EXPECT_EQ(C3dBytes(Fixture(), {}).find("ACTUAL_END_FIELD"), std::string::npos);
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

// A 16-bit word of the file in the processor's byte order (DEC stores
// integers little-endian like Intel; MIPS big-endian).
void SetWord(std::string* bytes, size_t offset, int value, C3dProcessor processor) {
  const bool big = processor == C3dProcessor::kMips;
  (*bytes)[offset + (big ? 1 : 0)] = static_cast<char>(value & 0xff);
  (*bytes)[offset + (big ? 0 : 1)] = static_cast<char>((value >> 8) & 0xff);
}

int ParseWord(const std::string& bytes, size_t offset, C3dProcessor processor) {
  const bool big = processor == C3dProcessor::kMips;
  return static_cast<uint8_t>(bytes[offset + (big ? 1 : 0)]) | static_cast<uint8_t>(bytes[offset + (big ? 0 : 1)]) << 8;
}

// The int16 value of the POINT parameter `name` (POINT's records come first).
void SetParameterWord(std::string* bytes, const std::string& name, int value, C3dProcessor processor) {
  const size_t at = bytes->find(name);
  ASSERT_NE(at, std::string::npos);
  ASSERT_EQ((*bytes)[at + name.size() + 2], 2) << name << " is an int16";
  // Past the name, the offset word, the type and the dimension count (0: a scalar).
  SetWord(bytes, at + name.size() + 4, value, processor);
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
  // Truncated before its first whole frame.
  const int block = static_cast<uint8_t>(good[16]) | static_cast<uint8_t>(good[17]) << 8;
  const std::string none = good.substr(0, static_cast<size_t>(block - 1) * 512 + 47);
  EXPECT_NE(ErrorOf(none).find("50 frames of 3 points and 0 analog samples need 2400 bytes from block " +
                               std::to_string(block) + ", the file has 47: not one whole frame"),
            std::string::npos)
      << ErrorOf(none);
  // Truncated inside the header.
  EXPECT_EQ(ErrorOf(good.substr(0, 100)), "bad.c3d: offset 0: the file ends (100 bytes) before the header block");
  // A parameter section pointing past the end.
  std::string far = good;
  far[0] = static_cast<char>(200);
  EXPECT_NE(ErrorOf(far).find("before the parameter section"), std::string::npos) << ErrorOf(far);
  // Not a C3D file.
  std::string text(600, 'x');
  EXPECT_NE(ErrorOf(text).find("not a C3D file"), std::string::npos);
  // Neither data start block valid.
  std::string nowhere = good;
  SetParameterWord(&nowhere, "DATA_START", 0, C3dProcessor::kIntel);
  nowhere[16] = nowhere[17] = 0;
  EXPECT_NE(ErrorOf(nowhere).find("offset 16: the data start block is 0 in the header and 0 in POINT:DATA_START; "
                                  "one of them must be a block of the file (1 to "),
            std::string::npos)
      << ErrorOf(nowhere);
}

// Both quirks in every processor and data format, made from softlab's own
// files by editing their bytes.
TEST(C3dTest, AHeaderDataStartOfZeroIsTakenFromTheParameter) {
  const MocapData original = Fixture();
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (bool floating : {true, false}) {
      std::string bytes = C3dBytes(original, {processor, floating, "mm"});
      const MocapData reference = ParseC3d(bytes, "fixture.c3d");
      bytes[16] = bytes[17] = 0;  // the header's data start block
      const MocapData read = ParseC3d(bytes, "zero_start.c3d");
      ASSERT_EQ(read.num_frames(), 50);
      EXPECT_EQ(read.positions.size(), reference.positions.size());
      for (size_t i = 0; i < read.positions.size(); ++i) {
        EXPECT_EQ(read.positions[i].allFinite(), reference.positions[i].allFinite());
        if (read.positions[i].allFinite()) {
          EXPECT_EQ(read.positions[i], reference.positions[i]);
        }
      }
      EXPECT_TRUE(read.warnings.empty());
      // And the other way: the parameter 0, the header right.
      std::string other = C3dBytes(original, {processor, floating, "mm"});
      SetParameterWord(&other, "DATA_START", 0, processor);
      EXPECT_EQ(ParseC3d(other, "zero_parameter.c3d").num_frames(), 50);
    }
  }
}

TEST(C3dTest, FramesPromisedBeyondTheFileAreReadAsFarAsTheyGo) {
  const MocapData original = Fixture();  // 50 frames
  for (C3dProcessor processor : {C3dProcessor::kIntel, C3dProcessor::kDec, C3dProcessor::kMips}) {
    for (bool floating : {true, false}) {
      // As an Optotrak export: 1149 frames promised (header and POINT:FRAMES), 50 present.
      std::string bytes = C3dBytes(original, {processor, floating, "mm"});
      SetParameterWord(&bytes, "FRAMES", 1149, processor);
      SetWord(&bytes, 8, 1149, processor);  // the header's last frame
      const MocapData read = ParseC3d(bytes, "short.c3d");
      ASSERT_EQ(read.num_frames(), 50);
      EXPECT_EQ(read.promised_frames, 1149);
      ASSERT_EQ(read.warnings.size(), 1u);
      EXPECT_NE(read.warnings[0].find("holds 50 whole frames of the 1149"), std::string::npos) << read.warnings[0];
      for (int f = 0; f < 50; ++f) EXPECT_EQ(read.gap(f, 1), f == 7);
      // Cut in the middle of frame 31: 30 whole frames read, the cut one dropped.
      const size_t per_frame = 3 * 4 * (floating ? 4 : 2);
      const int block = ParseWord(bytes, 16, processor);
      const std::string cut = bytes.substr(0, static_cast<size_t>(block - 1) * 512 + 30 * per_frame + per_frame / 2);
      const MocapData partial = ParseC3d(cut, "cut.c3d");
      ASSERT_EQ(partial.num_frames(), 30);
      EXPECT_EQ(partial.promised_frames, 1149);
      for (int m = 0; m < 3; ++m) {
        if (!partial.gap(29, m)) {
          EXPECT_EQ(partial.at(29, m), read.at(29, m));
        }
      }
      EXPECT_EQ(ParseC3d(C3dBytes(original, {processor, floating, "mm"}), "whole.c3d").promised_frames, -1);
    }
  }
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
