// The main job end to end: `softlab demo --budget tiny` runs every stage and
// writes a report that a real browser (Debian's chromium, when installed)
// shows with every image decoded and no console error; and the synthetic
// data behind it is what it says.

#include <gtest/gtest.h>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "common/run_command.h"
#include "common/temp_folder.h"

namespace {

constexpr double kTensileModulusTolerance = 0.02;  // E from the 1%-noise synthetic tensile curve

using softlab::testing::Outcome;

Outcome Shell(const std::string& command) { return softlab::testing::RunCommand(command); }

std::string Softlab() { return std::string(SOFTLAB_BIN); }

std::string Read(const std::string& path) { return softlab::testing::ReadText(path); }

// One tiny demo (about 25 s on 2 cores) for every demo test: under ctest the
// fixture DemoRun.Tiny has run it into SOFTLAB_DEMO_DIR (cli/demo_fixture.sh);
// run by hand without that folder, the suite runs it itself.
class DemoTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string fixture = SOFTLAB_DEMO_DIR;
    std::ifstream exit_code(fixture + ".exit");
    if (int code = 0; exit_code >> code) {
      folder_ = new std::string(fixture);
      outcome_ = new Outcome{code, Read(fixture + ".log")};
      return;
    }
    folder_ = new std::string(softlab::testing::MakeTempFolder("demo_test") + "/demo");
    outcome_ = new Outcome(Shell(Softlab() + " demo --budget tiny -o " + *folder_));
  }
  static void TearDownTestSuite() {
    delete folder_;
    delete outcome_;
  }
  static std::string* folder_;
  static Outcome* outcome_;
};

std::string* DemoTest::folder_ = nullptr;
Outcome* DemoTest::outcome_ = nullptr;

TEST_F(DemoTest, EveryStageRunsAndTheReportSaysWhatItShows) {
  ASSERT_EQ(outcome_->exit_code, 0) << outcome_->out;
  for (const char* stage : {"[1/8] Calibrate", "[2/8] Stretch", "[3/8] Mesh", "[4/8] Evolve", "[5/8] Validate",
                            "[6/8] Caterpillar", "[7/8] Identify", "[8/8] Report"}) {
    EXPECT_NE(outcome_->out.find(stage), std::string::npos) << stage;
  }
  EXPECT_NE(outcome_->out.find("report: " + *folder_ + "/index.html"), std::string::npos) << outcome_->out;
  const std::string html = Read(*folder_ + "/index.html");
  for (const char* text : {"The bundled measurements are synthetic", "1. Calibrate", "Figure 6", "Figure 7",
                           "3. Mesh", "4. Evolve", "Figure 3", "Figure 5", "0.35", "softlab calibrate ",
                           "softlab validate --trials", "6. The soft caterpillar", "hand-made wave, tail to head",
                           "softlab caterpillar-wave ", "softlab replay ", "7. Identify the robot",
                           "softlab identify ", "evolved on the identified robot", "rank correlation"}) {
    EXPECT_NE(html.find(text), std::string::npos) << text;
  }
  EXPECT_EQ(html.find("not run"), std::string::npos);
  // The caterpillar stage: the wave's result, the evolved gait's trace, video and stills.
  const nlohmann::json wave = nlohmann::json::parse(Read(*folder_ + "/6-caterpillar/wave.json"));
  EXPECT_EQ(wave["format"], "softlab.wave/1");
  EXPECT_EQ(wave["model"], "softlab-fem");
  for (const char* file : {"gait.avi", "gait_1.png", "gait_3.png", "travel.png", "trace.csv", "run/best.json"}) {
    EXPECT_TRUE(std::ifstream(*folder_ + "/6-caterpillar/" + file).good()) << file;
  }
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);  // nothing from the network
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  // The validation read both log formats.
  const nlohmann::json summary = nlohmann::json::parse(Read(*folder_ + "/5-validate/summary.json"));
  ASSERT_EQ(summary["trials"].size(), 3u);
  EXPECT_NE(summary["trials"][0]["measured_file"].get<std::string>().find(".c3d"), std::string::npos);
  EXPECT_NE(summary["trials"][1]["measured_file"].get<std::string>().find(".csv"), std::string::npos);
  // The stand-in logs start 0.5 s before the robot: validation finds that lag.
  for (const auto& trial : summary["trials"]) EXPECT_NEAR(trial["time_lag_s"].get<double>(), 0.5, 0.02);
  EXPECT_TRUE(summary.contains("rank_correlation"));
  // The closing of the loop: an identified robot file with its logs, the gaits
  // evolved on it, and those validated on the same stand-in.
  const nlohmann::json fitted = nlohmann::json::parse(Read(*folder_ + "/7-identify/fitted/robot.json"));
  EXPECT_EQ(fitted["format"], "softlab.robot/1");
  EXPECT_EQ(fitted["identification"]["logs"].size(), 2u);
  // The tiny budget's identification stops after 2 iterations: its
  // discretisation error is not estimated (null), and the report says why.
  const bool estimated = !fitted["identification"]["discretisation"].is_null();
  EXPECT_EQ(html.find("the discretisation error was not estimated") == std::string::npos, estimated);
  const nlohmann::json after = nlohmann::json::parse(Read(*folder_ + "/7-identify/validate/summary.json"));
  EXPECT_GE(after["trials"].size(), 2u);
  for (const auto& trial : after["trials"]) EXPECT_NEAR(trial["time_lag_s"].get<double>(), 0.5, 0.02);
}

TEST_F(DemoTest, TheReportOpensInABrowserWithEveryImageAndNoConsoleError) {
  ASSERT_EQ(outcome_->exit_code, 0) << outcome_->out;
  if (Shell("command -v chromium").exit_code != 0) {
    GTEST_SKIP() << "chromium is not installed (scripts/setup installs it): the browser check did not run";
  }
  const std::string url = "file://" + *folder_ + "/index.html";
  const std::string flags = "--headless --no-sandbox --disable-gpu --hide-scrollbars --virtual-time-budget=5000 "
                            "--enable-logging=stderr --v=0";
  const Outcome dom = Shell("chromium " + flags + " --dump-dom " + url);
  ASSERT_EQ(dom.exit_code, 0) << dom.out;
  const size_t body = dom.out.find("<body data-images=\"");
  ASSERT_NE(body, std::string::npos) << "the page's image check did not run";
  const std::string check = dom.out.substr(body + 19, dom.out.find('"', body + 19) - body - 19);
  EXPECT_EQ(check.rfind("ok ", 0), 0u) << check;
  EXPECT_GE(std::atoi(check.c_str() + 3), 14) << check;  // every stage's figures
  // Chromium prints the page's console messages as lines with "CONSOLE".
  std::istringstream lines(dom.out);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_EQ(line.find("CONSOLE"), std::string::npos) << line;
  }
  const std::string shot = *folder_ + "/screenshot.png";
  const Outcome screenshot = Shell("chromium " + flags + " --window-size=1100,1600 --screenshot=" + shot + " " + url);
  ASSERT_EQ(screenshot.exit_code, 0) << screenshot.out;
  const std::string png = Read(shot);
  ASSERT_GT(png.size(), 10000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}

TEST(SyntheticDataTest, TheBundledTensileCurveCalibratesToItsTruth) {
  const std::string folder = softlab::testing::MakeTempFolder("synthetic_test");
  const Outcome made = Shell(Softlab() + " synthesize materials -o " + folder);
  ASSERT_EQ(made.exit_code, 0) << made.out;
  // The bundled files are what the command makes (regenerate them with it).
  for (const char* file : {"tensile.csv", "hanging_0.5x5x20cm.csv", "hanging_0.5x10x20cm.csv", "hanging_0.5x5x30cm.csv"}) {
    const std::string bundled = Read(std::string(SOFTLAB_SOURCE_DIR) + "/data/materials/synthetic/" + file);
    EXPECT_EQ(Read(folder + "/" + file), bundled) << file;
    EXPECT_EQ(bundled.rfind("Source", 0), 0u) << file;
    EXPECT_NE(bundled.find("synthetic"), std::string::npos) << file;
  }
  const Outcome fit = Shell(Softlab() + " calibrate " + folder + "/tensile.csv -o " + folder + "/m.json");
  ASSERT_EQ(fit.exit_code, 0) << fit.out;
  const nlohmann::json m = nlohmann::json::parse(Read(folder + "/m.json"));
  EXPECT_NEAR(m["youngs_modulus_pa"].get<double>() / 150e3, 1.0, kTensileModulusTolerance);
}

TEST(SyntheticDataTest, BadRequestsAreOneLineErrors) {
  const std::string folder = softlab::testing::MakeTempFolder("synthetic_bad");
  const Outcome extension = Shell(Softlab() + " synthesize mocap nothing.json -o " + folder + "/log.trc");
  EXPECT_EQ(extension.exit_code, 2) << extension.out;
  EXPECT_NE(extension.out.find("must end in .c3d or .csv"), std::string::npos) << extension.out;
  const Outcome missing = Shell(Softlab() + " synthesize mocap " + folder + "/missing.json -o " + folder + "/log.c3d");
  EXPECT_EQ(missing.exit_code, 1) << missing.out;
  EXPECT_NE(missing.out.find("missing.json"), std::string::npos) << missing.out;
  EXPECT_FALSE(std::ifstream(folder + "/log.c3d").good());
  const Outcome budget = Shell(Softlab() + " demo --budget huge -o " + folder + "/demo");
  EXPECT_EQ(budget.exit_code, 2) << budget.out;
  EXPECT_NE(budget.out.find("--budget must be small, paper or tiny"), std::string::npos) << budget.out;
}

}  // namespace
