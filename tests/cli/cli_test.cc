// The softlab executable as a user meets it: exit codes, one-line errors, help,
// and no output file left behind by a failed run.

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

struct Outcome {
  int exit_code;
  std::string out;  // stdout and stderr together
};

Outcome Softlab(const std::string& arguments) {
  const std::string command = std::string(SOFTLAB_BIN) + " " + arguments + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  std::string out;
  std::array<char, 4096> buffer;
  size_t n = 0;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) out.append(buffer.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

bool Exists(const std::string& path) {
  struct stat info;
  return stat(path.c_str(), &info) == 0;
}

std::string TempFolder() {
  char pattern[] = "/tmp/softlab_cli_test_XXXXXX";
  return mkdtemp(pattern);
}

int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

TEST(CliTest, HelpListsCommandsAndVersionPrints) {
  const Outcome help = Softlab("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* command : {"stretch", "sweep", "demo"}) {
    EXPECT_NE(help.out.find(command), std::string::npos) << command;
  }
  const Outcome version = Softlab("--version");
  EXPECT_EQ(version.exit_code, 0);
  EXPECT_EQ(version.out.rfind("softlab ", 0), 0u) << version.out;
  const Outcome stretch_help = Softlab("stretch --help");
  EXPECT_EQ(stretch_help.exit_code, 0);
  EXPECT_NE(stretch_help.out.find("--youngs TEXT=69kPa"), std::string::npos) << stretch_help.out;
}

TEST(CliTest, UsageErrorsExitTwoWithOneLine) {
  const Outcome unknown = Softlab("stretch --no-such-flag -o x.csv");
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_EQ(unknown.out.rfind("softlab: error: ", 0), 0u) << unknown.out;
  EXPECT_EQ(CountLines(unknown.out), 1) << unknown.out;
  EXPECT_EQ(Softlab("").exit_code, 2);
  EXPECT_EQ(Softlab("stretch").exit_code, 2);  // -o is required
}

TEST(CliTest, BadInputExitsOneNamingTheProblem) {
  const std::string folder = TempFolder();
  const std::string out = folder + "/curve.csv";
  struct Case {
    std::string flags;
    std::string expected;
  };
  for (const Case& c : std::vector<Case>{
           {"--load 10kN", "--load: unknown unit 'kN' in '10kN'"},
           {"--poisson 0.5", "Poisson ratio must be in (-1, 0.5) (got 0.5)"},
           {"--specimen 0x5x20cm", "--specimen: size '0cm' in '0x5x20cm' must be positive"},
           {"--density 0", "density must be positive (got 0 kg/m^3)"},
           {"--load -1g", "load must be zero or positive (got -0.001 kg)"},
           {"--model abc", "unknown model 'abc' (expected fem or pbd)"},
       }) {
    const Outcome run = Softlab("stretch " + c.flags + " -o " + out);
    EXPECT_EQ(run.exit_code, 1) << c.flags << ": " << run.out;
    EXPECT_EQ(run.out.rfind("softlab: error: ", 0), 0u) << run.out;
    EXPECT_NE(run.out.find(c.expected), std::string::npos) << run.out;
    EXPECT_EQ(CountLines(run.out), 1) << run.out;
    EXPECT_FALSE(Exists(out)) << c.flags;
  }
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, UnwritableOutputFailsBeforeSimulating) {
  const Outcome run = Softlab("stretch --duration 30s -o /nonexistent-folder/curve.csv");
  EXPECT_EQ(run.exit_code, 1);
  EXPECT_EQ(run.out,
            "softlab: error: cannot write '/nonexistent-folder/curve.csv': folder "
            "'/nonexistent-folder' does not exist\n");
}

TEST(CliTest, StretchWritesCurveSummaryAndPlot) {
  const std::string folder = TempFolder();
  const Outcome run = Softlab("stretch --model pbd --stiffness 0.5 --duration 200ms -o " + folder +
                          "/curve.csv --summary " + folder + "/summary.json --plot " + folder +
                          "/curve.png");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_TRUE(Exists(folder + "/curve.csv"));
  EXPECT_TRUE(Exists(folder + "/summary.json"));
  EXPECT_TRUE(Exists(folder + "/curve.png"));
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, BlownUpRunWritesNothing) {
  const std::string folder = TempFolder();
  const Outcome run = Softlab("stretch --youngs 1kPa --load 20kg --dt 20ms --duration 1s -o " +
                          folder + "/curve.csv");
  EXPECT_EQ(run.exit_code, 1) << run.out;
  EXPECT_NE(run.out.find("blew up"), std::string::npos) << run.out;
  EXPECT_FALSE(Exists(folder + "/curve.csv"));
  std::system(("rm -rf " + folder).c_str());
}

TEST(CliTest, SweepWritesFigureSix) {
  const std::string folder = TempFolder();
  const Outcome run = Softlab("sweep --figure 6 --model pbd --values 0.2,1 --duration 200ms -o " +
                          folder + " --threads 2");
  EXPECT_EQ(run.exit_code, 0) << run.out;
  EXPECT_TRUE(Exists(folder + "/fig6_pbd.csv"));
  EXPECT_TRUE(Exists(folder + "/fig6_pbd.png"));
  std::system(("rm -rf " + folder).c_str());
}

}  // namespace
