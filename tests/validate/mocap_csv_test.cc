// Nexus CSV exports with every quirk, softlab's trace.csv, the CSV export.

#include <gtest/gtest.h>

#include <cmath>

#include "common/input_error.h"
#include "softlab/core/error.h"
#include "softlab/validate/mocap_files.h"

namespace softlab {
namespace {

// Two sections, BOM, CRLF, a gap, a trailing count column, millimetres.
const char* kNexus =
    "\xEF\xBB\xBF"
    "Devices\r\n"
    "1000\r\n"
    ",,Force Plate 1 - Force,,\r\n"
    "Frame,Sub Frame,Fx,Fy,Fz\r\n"
    ",,N,N,N\r\n"
    "1,0,0.1,0.2,0.3\r\n"
    "\r\n"
    "Trajectories\r\n"
    "100\r\n"
    ",,Robot:M1,,,Robot:M2,,,\r\n"
    "Frame,Sub Frame,X,Y,Z,X,Y,Z,Count\r\n"
    ",,mm,mm,mm,mm,mm,mm,\r\n"
    "1,0,10.5,20,30,40,50,60,2\r\n"
    "2,0,11.5,21,31,,,,1\r\n"
    "3,0,12.5,22,32,42,52,62,2\r\n";

TEST(NexusCsvTest, TheTrajectoriesSectionIsReadWithEveryQuirk) {
  const MocapData data = ParseNexusCsv(kNexus, "trial.csv");
  EXPECT_DOUBLE_EQ(data.rate_hz, 100.0);
  ASSERT_EQ(data.labels, (std::vector<std::string>{"Robot:M1", "Robot:M2"}));
  ASSERT_EQ(data.num_frames(), 3);
  EXPECT_DOUBLE_EQ(data.at(0, 0).x(), 0.0105);
  EXPECT_DOUBLE_EQ(data.at(2, 1).z(), 0.062);
  EXPECT_TRUE(data.gap(1, 1));
  EXPECT_FALSE(data.gap(1, 0));
  EXPECT_EQ(data.CountGaps(1), 1);
  EXPECT_EQ(data.first_frame, 1);
}

TEST(NexusCsvTest, SemicolonExportsReadTheSame) {
  std::string text = kNexus;
  for (char& c : text) c = c == ',' ? ';' : c;
  const MocapData comma = ParseNexusCsv(kNexus, "a.csv");
  const MocapData semicolon = ParseNexusCsv(text, "b.csv");
  EXPECT_EQ(comma.labels, semicolon.labels);
  for (int f = 0; f < 3; ++f) EXPECT_EQ(comma.at(f, 0), semicolon.at(f, 0));
}

TEST(NexusCsvTest, WrittenExportsReadBackWithGapsAndTheirDescriptionSkipped) {
  const MocapData original = ParseNexusCsv(kNexus, "trial.csv");
  const std::string text = NexusCsv(original, "synthetic: made by a test");
  EXPECT_EQ(text.rfind("Description\r\nsynthetic: made by a test\r\n", 0), 0u);
  const MocapData copy = ParseNexusCsv(text, "copy.csv");
  EXPECT_EQ(copy.labels, original.labels);
  EXPECT_DOUBLE_EQ(copy.rate_hz, original.rate_hz);
  EXPECT_EQ(copy.first_frame, original.first_frame);
  ASSERT_EQ(copy.num_frames(), original.num_frames());
  for (int f = 0; f < copy.num_frames(); ++f) {
    for (int m = 0; m < copy.num_markers(); ++m) {
      ASSERT_EQ(copy.gap(f, m), original.gap(f, m));
      if (!copy.gap(f, m)) {
        EXPECT_LT((copy.at(f, m) - original.at(f, m)).norm(), 1e-7);  // 4 decimals of mm
      }
    }
  }
}

TEST(NexusCsvTest, BadFilesNameTheLine) {
  try {
    ParseNexusCsv("Devices\n100\n", "devices.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("devices.csv: no Trajectories section"), std::string::npos) << e.what();
  }
  try {
    ParseNexusCsv("Trajectories\n100\n,,A:B,,\nFrame,Sub Frame,X,Y,Z\n,,mm,mm,mm\n1,0,1,x2,3\n", "cell.csv");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "cell.csv:6: cell 'x2' of marker 'A:B' is not a number");
  }
  EXPECT_THROW(ParseNexusCsv("Trajectories\nfast\n", "rate.csv"), InputError);
}

using softlab::testing::InputErrorOf;

TEST(MocapCsvTest, FrameRatesBeyondAnyCaptureSystemAreRefused) {
  // C3D keeps the rate as a float32: 1e113 Hz could not be written back.
  EXPECT_EQ(InputErrorOf([] { ParseNexusCsv("Trajectories\n1e113\n,,A:B,,\n", "fast.csv"); }),
            "fast.csv:2: the frame rate 1e+113 Hz is not within 0.001 Hz to 1e+06 Hz");
  EXPECT_EQ(InputErrorOf([] { ParseTraceCsv("time_s,M1_x,M1_y,M1_z\n0,1,2,3\n9.5367431640625e-07,1,2,3\n", "t.csv"); }),
            "t.csv:2: the frame rate 1048576 Hz is not within 0.001 Hz to 1e+06 Hz (a step of 9.5367431640625e-07 s)");
  EXPECT_EQ(FrameRateProblem(kMaxFrameRateHz), "");
  EXPECT_EQ(FrameRateProblem(kMinFrameRateHz), "");
  EXPECT_NE(FrameRateProblem(NAN), "");
}

TEST(TraceCsvTest, ReplayTracesReadWithTheirRate) {
  const MocapData data = ParseTraceCsv("time_s,M1_x,M1_y,M1_z\n0,1,2,3\n0.01,1.5,2,3\n0.02,2,2,3\n", "trace.csv");
  EXPECT_NEAR(data.rate_hz, 100.0, 1e-9);
  EXPECT_EQ(data.labels, std::vector<std::string>{"M1"});
  EXPECT_DOUBLE_EQ(data.at(1, 0).x(), 1.5);
  EXPECT_THROW(ParseTraceCsv("time_s,M1_x,M1_y,M1_z\n0,1,2,3\n0.01,1,2,3\n0.05,1,2,3\n", "uneven.csv"), InputError);
  EXPECT_THROW(ParseTraceCsv("time_s,M1_x,M1_q,M1_z\n0,1,2,3\n0.01,1,2,3\n", "header.csv"), InputError);
}

TEST(MocapCsvTest, ExportQuotesLabelsAndLeavesGapsEmpty) {
  MocapData data = ParseNexusCsv(kNexus, "trial.csv");
  data.labels[0] = "Robot:M,1";
  const std::string csv = MocapCsv(data);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "frame,time_s,\"Robot:M,1_x\",\"Robot:M,1_y\",\"Robot:M,1_z\",Robot:M2_x,Robot:M2_y,Robot:M2_z");
  EXPECT_NE(csv.find("\n2,0.01,0.0115,0.021,0.031,,,\n"), std::string::npos) << csv;
}

}  // namespace
}  // namespace softlab
